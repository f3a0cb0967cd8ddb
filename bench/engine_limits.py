"""Runaway scripts in, how long each takes to reach its bound (and the bound's message) out.

    PYTHONPATH=. python3 bench/engine_limits.py

The default Limits.max_steps is chosen so that each of these stops in about
2 s on the development machine; the real scripts (gallery, test cases) take a
few thousand steps, which this prints too.
"""

from __future__ import annotations

import glob
import time

from step2vrml.avatar.loader import load_avatar
from step2vrml.diagnostics import StepError
from step2vrml.evaluate import evaluate
from step2vrml.step import engine as engine_module
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

RUNAWAYS = {
    "exponential backtracking": "b(0). b(1).\nbits(0, []).\nbits(N, [X|T]) :- N > 0, b(X), N1 is N - 1, bits(N1, T).\n"
                                "script(x(h), wait(1)) :- bits(40, L), L = [2|_].\nx(h).\n",
    "findall/between": "script(x(h), wait(1)) :- findall(X, between(1, 100000000, X), L), length(L, N), N > 0.\nx(h).\n",
    "nested repeats of wait(0)": "repeat(repeat(repeat(wait(0),2000),2000),2000).\n",
    "atom_concat doubling": "d(0, A, A).\nd(N, A, C) :- N > 0, atom_concat(A, A, B), N1 is N - 1, d(N1, B, C).\n"
                            "script(x(h), wait(1)) :- d(40, a, _).\nx(h).\n",
}


def main() -> None:
    humanoid = load_avatar("default")[1][0]
    library = stdlib_programs()
    for name, text in RUNAWAYS.items():
        start = time.perf_counter()
        try:
            evaluate(parse(text, "runaway.step"), humanoid, library=library)
            outcome = "finished?!"
        except StepError as err:
            outcome = err.diagnostics[0].message
        print(f"{name:28s} {time.perf_counter() - start:6.2f} s  {outcome[:90]}")
    engines: list = []
    original = engine_module.Engine.__init__

    def recording(self, *args, **kwargs):
        original(self, *args, **kwargs)
        engines.append(self)

    engine_module.Engine.__init__ = recording
    most, where = 0, None
    for path in sorted(glob.glob("gallery/**/*.step", recursive=True)):
        try:
            evaluate(parse(open(path, encoding="utf-8").read(), path), humanoid, library=library)
        except StepError:
            continue
        if engines and engines[-1].steps > most:
            most, where = engines[-1].steps, path
    print(f"most steps a gallery script takes: {most} ({where}); "
          f"the default budget: {engine_module.Limits.max_steps} plus 1000 per term written")


if __name__ == "__main__":
    main()
