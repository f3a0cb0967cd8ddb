"""Engine speed: naive reverse of a 30-element list, repeated, in; logical inferences per second (LIPS) out.

Run `python bench/engine_speed.py [REPEATS]`. One nrev of 30 elements is 496
logical inferences (the classic count: 31 nrev calls + 465 append calls); the
engine's own step counter is printed too, as a check of that count.
"""

from __future__ import annotations

import sys
import time

from step2vrml.step.engine import Bindings, Engine, clause_of
from step2vrml.step.parser import parse, parse_term

PROGRAM = """
app([], L, L).
app([H|T], L, [H|R]) :- app(T, L, R).
nrev([], []).
nrev([H|T], R) :- nrev(T, RT), app(RT, [H], R).
range(N, N, [N]) :- !.
range(I, N, [I|T]) :- I < N, I1 is I + 1, range(I1, N, T).
bench(0, _) :- !.
bench(K, L) :- nrev(L, _), K1 is K - 1, bench(K1, L).
"""

LI_PER_NREV30 = 496


def measure(repeats: int = 100, length: int = 30) -> tuple[float, float, int]:
    """(seconds, LIPS, engine steps) for `repeats` naive reverses of a `length`-element list."""
    engine = Engine([clause_of(s.term, s.span) for s in parse(PROGRAM, "<bench>").sentences])
    bindings = Bindings()
    assert engine.first(parse_term(f"range(1, {length}, L)"), bindings)
    data = bindings.lookup("L")
    goal = parse_term("nrev(L, _)")
    engine.reset_steps()
    start = time.perf_counter()
    for _ in range(repeats):
        b = Bindings({"L": data})
        if not engine.first(goal, b):
            raise SystemExit("nrev failed")
    seconds = time.perf_counter() - start
    inferences = repeats * (length + 1) * (length + 2) // 2
    return seconds, inferences / seconds, engine.steps


def main(argv: list[str]) -> int:
    repeats = int(argv[1]) if len(argv) > 1 else 100
    seconds, lips, steps = measure(repeats)
    print(f"nrev30 x {repeats}: {seconds:.3f} s, {lips:,.0f} LIPS ({steps:,} engine steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
