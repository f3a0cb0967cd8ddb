"""STEP scripts in, compile-time figures printed out: cold end-to-end runs of the command, and how compile time grows with script length.

1. Cold: `python -m step2vrml SCRIPT default -o OUT` in a fresh process (so
   imports, the grammar and the avatar file are all paid for), for a walk and
   a one-second hand movement, in each output format; median of --runs runs.
2. Growth: in one process with the avatar loaded once, parse + evaluate +
   emit (VRML97) scripts of 10, 100, 1,000 and 10,000 top-level actions;
   time per action and the ratio to the 10x smaller script (10 = linear).

    python bench/compile_speed.py [--runs 5] [--max-actions 10000]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import emit
from step2vrml.evaluate import evaluate
from step2vrml.step.engine import Limits
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

SCRIPTS = {
    "walk (2 steps, 4 s)": "walk_forward(h, 0.7, 2).\n",
    "hand movement (1 s)": "par([turn(h, r_shoulder, front_up2, 0.5), turn(h, r_elbow, front, 0.5)]),\n"
                           "par([turn(h, r_wrist, left, 0.5), turn(h, r_index1, front, 0.5)]).\n",
}
FORMATS = ("wrl", "x3d", "html", "json")
# One top-level action each; alternating so every action really moves the joints.
ACTIONS = ("turn(h, r_shoulder, front_up2, 0.1).", "turn(h, r_shoulder, down, 0.1).",
           "turn(h, l_elbow, front, 0.1).", "turn(h, l_elbow, down, 0.1).")


def cold_run(script: Path, out: Path) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "step2vrml", str(script), "default", "-o", str(out)],
                   check=True, capture_output=True)
    return time.perf_counter() - start


def cold(runs: int) -> None:
    print(f"Cold end-to-end compile onto the default avatar (fresh process, median of {runs} runs)")
    print(f"  {'script':24} " + " ".join(f"{f:>8}" for f in FORMATS))
    with tempfile.TemporaryDirectory() as tmp:
        for label, text in SCRIPTS.items():
            script = Path(tmp) / "script.step"
            script.write_text(text, encoding="utf-8")
            times = []
            for fmt in FORMATS:
                out = Path(tmp) / f"out.{fmt}"
                times.append(statistics.median(cold_run(script, out) for _ in range(runs)))
            print(f"  {label:24} " + " ".join(f"{t:7.2f}s" for t in times))


def growth(max_actions: int, runs: int) -> None:
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    library = stdlib_programs()
    limits = Limits()  # 10,000 actions of 0.1 s stay within the default 3,600 s bound
    print("\nGrowth with script length (avatar loaded once; parse + evaluate + emit .wrl)")
    print(f"  {'actions':>8} {'seconds':>9} {'ms/action':>10} {'x previous':>11} {'keys':>8} {'bytes':>10}")
    evaluate(parse(ACTIONS[0], "warm-up.step"), humanoid, library=library)  # first-call costs out
    previous = None
    n = 10
    while n <= max_actions:
        text = "\n".join(ACTIONS[i % len(ACTIONS)] for i in range(n)) + "\n"
        samples = []
        for _ in range(runs if n < max_actions else 1):
            start = time.perf_counter()
            animation = evaluate(parse(text, "growth.step"), humanoid, library=library, limits=limits)
            out = emit("wrl", scene, humanoid, [animation])
            samples.append(time.perf_counter() - start)
        seconds = statistics.median(samples)
        keys = sum(len(t.times) for t in animation.tracks.values())
        ratio = f"{seconds / previous:10.1f}x" if previous else f"{'':>11}"
        print(f"  {n:8d} {seconds:9.3f} {1000 * seconds / n:10.3f} {ratio} {keys:8d} {len(out):10d}")
        previous = seconds
        n *= 10
    print("  (each step is 10x the actions: a ratio near 10 is linear growth; the avatar's own\n"
          "   ~0.2 s of copying and writing is a fixed cost that makes the small scripts' ratio lower)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--max-actions", type=int, default=10_000)
    args = parser.parse_args()
    cold(args.runs)
    growth(args.max_actions, max(1, args.runs // 2))


if __name__ == "__main__":
    main()
