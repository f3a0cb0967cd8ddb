"""Nothing in, evaluation-speed figures printed out: what the rule base costs per evaluate() in one process.

1. Cold: `python -m step2vrml gallery/body/walk.step default -o OUT` in a
   fresh process (imports, grammar, stdlib parse, avatar and the first
   evaluation all paid for); median of --runs runs.
2. Warm: in one process, with the script parsed and the avatar loaded, the
   first evaluate() of the walk and then the second (and the median of a few
   more); and the rule-base part of a later evaluation alone (combine the
   script with the stdlib, build the Engine, find the humanoid atoms), x20.
3. Signing: 10 Greek phrases through `sign_text` in one process (the first
   pays the stdlib parse); total and per phrase after the first.
4. Gallery: `step2vrml gallery gallery -o SITE --no-thumbnails --force -q`,
   every entry compiled in one process; median of --gallery-runs runs
   (about a minute each before the caches, so one run by default).

Each figure is wall-clock seconds and, in brackets, the CPU seconds of the
process doing the work (this one, or the child for 1 and 4): on a machine
shared with other jobs the CPU time is the steadier of the two.

    python bench/evaluate_speed.py [--runs 3] [--gallery-runs 1] [--skip-gallery]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from step2vrml.avatar.loader import load_avatar
from step2vrml.evaluate import evaluate
from step2vrml.sign import Lexicon, sign_text
from step2vrml.step.engine import Engine
from step2vrml.step.library import combine, humanoid_atoms, stdlib_programs
from step2vrml.step.parser import parse

ROOT = Path(__file__).resolve().parent.parent
WALK = ROOT / "gallery" / "body" / "walk.step"
PHRASES = (
    "Καλημέρα, Νίκο!", "Εγώ, η κοινωνία.", "Αύριο όχι.", "Ευχαριστώ φίλε.", "Γεια σου.",
    "Εγώ και εσύ.", "Ένα, δύο, τρία.", "Ναι, καλά.", "Δουλειά και οικογένεια.", "Νερό, όχι αύριο.",
)


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _timed(fn) -> tuple[float, float]:
    """(wall, cpu) seconds of fn(); cpu counts finished child processes too."""
    wall, cpu = time.perf_counter(), _cpu()
    fn()
    return time.perf_counter() - wall, _cpu() - cpu


def _median(times: list[tuple[float, float]]) -> str:
    return f"{statistics.median(t[0] for t in times):7.3f} s ({statistics.median(t[1] for t in times):.3f} s cpu)"


def cold(runs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "walk.wrl"
        cmd = [sys.executable, "-m", "step2vrml", str(WALK), "default", "-o", str(out)]
        times = [_timed(lambda: subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)) for _ in range(runs)]
    print(f"cold process: compile walk.step onto default       {_median(times)}  (median of {runs})")


def warm(runs: int) -> None:
    program = parse(WALK.read_text(encoding="utf-8"), str(WALK))
    humanoid = load_avatar("default")[1][0]
    library = stdlib_programs()
    first = _timed(lambda: evaluate(program, humanoid, library=library))
    second = _timed(lambda: evaluate(program, humanoid, library=library))
    more = [_timed(lambda: evaluate(program, humanoid, library=library)) for _ in range(runs)]
    print(f"in process: first evaluate() of the walk           {_median([first])}")
    print(f"in process: second evaluate() of the walk          {_median([second])}")
    print(f"in process: later evaluate()s of the walk          {_median(more)}  (median of {runs})")

    def rule_base() -> None:
        for _ in range(20):
            combined = combine(program, library)
            Engine(combined.clauses)
            humanoid_atoms(combined.clauses, combined.actions, combined.scripts)

    times = [_timed(rule_base) for _ in range(runs)]
    per = [(wall / 20, cpu / 20) for wall, cpu in times]
    print(f"in process: rule base of one later evaluate()      {_median(per)}  (median of {runs} x 20)")


def signing() -> None:
    humanoid = load_avatar("default")[1][0]
    lexicon = Lexicon.load()
    times = [_timed(lambda p=p: sign_text(p, humanoid, lexicon=lexicon)) for p in PHRASES]
    total = (sum(t[0] for t in times), sum(t[1] for t in times))
    print(f"in process: sign_text of {len(PHRASES)} phrases, in all         {_median([total])}")
    print(f"in process: sign_text, first phrase                {_median(times[:1])}")
    print(f"in process: sign_text, each later phrase           {_median(times[1:])}  (median)")


def gallery(runs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "step2vrml", "gallery", "gallery", "-o", str(Path(tmp) / "site"),
               "--no-thumbnails", "--force", "-q"]
        times = [_timed(lambda: subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)) for _ in range(runs)]
    print(f"cold process: gallery, all entries, no thumbnails  {_median(times)}  (median of {runs})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs of the cheap measurements (median)")
    parser.add_argument("--gallery-runs", type=int, default=1, help="runs of the gallery build (median)")
    parser.add_argument("--skip-gallery", action="store_true", help="leave out the gallery build")
    args = parser.parse_args()
    cold(args.runs)
    warm(args.runs)
    signing()
    if not args.skip_gallery:
        gallery(args.gallery_runs)


if __name__ == "__main__":
    main()
