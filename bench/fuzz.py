"""Fuzz bench: N seeded mutated inputs in (default 100,000, spread over the readers), the tracebacks found out.

    PYTHONPATH=. python3 bench/fuzz.py [N] [--seed S] [--kind step|vrml|x3d|manifest|srt]

The seeds are tests/fuzzkit.py's plus the repository's small test-case and
gallery files. Every input goes to one reader (STEP parser + evaluator, VRML, X3D, gallery
manifest, SRT); anything but a StepError is a traceback a user would see. It
prints them grouped by exception type and the innermost frame of our code,
with one input that shows each, then the rate. The goal is 0.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import fuzzkit  # noqa: E402
from fuzzkit import SEEDS, corpus_seeds, mutate, run_one  # noqa: E402


def _where(exc: BaseException) -> str:
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if "step2vrml" in f.filename]
    frame = frames[-1] if frames else traceback.extract_tb(exc.__traceback__)[-1]
    return f"{Path(frame.filename).name}:{frame.lineno} in {frame.name}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", nargs="?", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--kind", choices=sorted(SEEDS), action="append")
    parser.add_argument("--readers-only", action="store_true",
                        help="avatars: stop after the reader (as the test suite does), not building the humanoids")
    args = parser.parse_args()
    fuzzkit.FIND_HUMANOIDS = not args.readers_only
    kinds = args.kind or sorted(SEEDS)
    seeds = corpus_seeds()
    rng = random.Random(args.seed)
    found: Counter = Counter()
    example: dict[tuple, tuple[str, bytes]] = {}
    start = time.perf_counter()
    done = 0
    try:  # Ctrl-C (SIGINT) stops early and still reports the inputs run so far
        with tempfile.TemporaryDirectory() as tmp:
            for i in range(args.n):
                kind = kinds[i % len(kinds)]
                data = mutate(rng.choice(seeds[kind]), rng)
                exc = run_one(kind, data, Path(tmp))
                done += 1
                if exc is not None:
                    key = (kind, type(exc).__name__, _where(exc))
                    found[key] += 1
                    example.setdefault(key, (str(exc)[:120], data[:200]))
                if done % 5_000 == 0:
                    print(f"... {done} inputs, {sum(found.values())} tracebacks", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        print(f"interrupted after {done} of {args.n} inputs", flush=True)
    elapsed = time.perf_counter() - start
    for key, count in found.most_common():
        kind, name, where = key
        message, data = example[key]
        print(f"{count:7d}  {kind:8s} {name}: {message}\n         at {where}\n         input: {data!r}")
    total = sum(found.values())
    print(f"{done} inputs ({', '.join(kinds)}) in {elapsed:.1f} s: {total} tracebacks "
          f"({100 * total / max(done, 1):.3f}%), {len(found)} distinct")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
