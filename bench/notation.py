"""The two real notation sets (GSL HamNoSys, NGT SiGML, from ../shared) and the default avatar in; the realised share of each set, the time to read and realise the GSL set and how it grows, and the animation-only gzip bytes per sign printed out.

- Share: `step2vrml.notation.report` on each set (full / partial / failed,
  and the share realised with at most one dropped symbol).
- Time (wall clock, and the process's CPU time, which a loaded machine
  does not inflate): reading the 889 GSL strings (the HamNoSys reader), then realising
  their STEP scripts, for the first quarter, half and all of the set (so
  the growth shows); then evaluating a sample of scripts into animations
  (the evaluator's rule engine and key reduction: much the largest part)
  and that time extrapolated to the whole set. `--all` evaluates every
  entry instead of a sample.
- Size: each sampled sign's animation part of the .wrl (what the compiler
  adds to the avatar: `emit.animation_part`), gzipped at level 9, on average.

    python bench/notation.py [--sample N] [--all]
"""

from __future__ import annotations

import argparse
import gzip
import time
from pathlib import Path

from step2vrml.avatar.loader import load_avatar
from step2vrml.diagnostics import StepError
from step2vrml.emit import animation_part, emit
from step2vrml.notation.hamnosys import read_hamnosys
from step2vrml.notation.lexicon import load_lexicon
from step2vrml.notation.realise import realise
from step2vrml.notation.report import evaluate_script, report

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "sign-notation"
GSL = SHARED / "gsl-dicta-sign-hamnosys.json"
NGT = SHARED / "ngt-sigml"


def shares(humanoid) -> None:
    print("Realised share of each set (default avatar; read + realise, no evaluation)")
    for label, path in (("GSL (Dicta-Sign lexicon, HamNoSys)", GSL), ("NGT (SiGML)", NGT)):
        rep = report(load_lexicon(path), humanoid)
        good = sum(1 for n in rep.per_entry.values() if 0 <= n <= 1)
        print(f"  {label:36} {rep.entries:5d} entries: {rep.full} full, {rep.partial} partial, {rep.failed} failed;"
              f" {100 * (rep.full + rep.partial) / rep.entries:.1f}% realised,"
              f" {100 * good / rep.entries:.1f}% with at most one dropped symbol")
        top = ", ".join(f"{k} {v}" for k, v in rep.dropped.most_common(8))
        print(f"  {'':36} most dropped: {top}")


def timings(humanoid, sample: int, every: bool) -> list:
    import json

    data = json.loads(GSL.read_text(encoding="utf-8"))
    items = list(data.items())
    print("\nTime to read and realise the GSL set (default avatar)")
    signs = []
    for frac in (0.25, 0.5, 1.0):
        part = items[: int(len(items) * frac)]
        t0, c0 = time.perf_counter(), time.process_time()
        read = []
        for key, value in part:
            try:
                read.append(read_hamnosys(value["hamnosys"], value.get("gloss", ""), key))
            except StepError:  # a rejected entry: counted by the report, skipped here
                continue
        t1, c1 = time.perf_counter(), time.process_time()
        scripts = [realise(s, humanoid) for s in read]
        t2, c2 = time.perf_counter(), time.process_time()
        print(f"  {len(part):4d} entries: read {t1 - t0:6.2f} s, realise {t2 - t1:6.2f} s,"
              f" {1000 * (t2 - t0) / len(part):5.1f} ms per entry (CPU: read {c1 - c0:.2f} s, realise {c2 - c1:.2f} s)")
        signs = list(zip(read, scripts))
    chosen = signs if every else signs[:: max(1, len(signs) // sample)][:sample]
    t0, c0 = time.perf_counter(), time.process_time()
    animations = [(s, evaluate_script(r.script, humanoid, name="sign")) for s, r in chosen]
    per, cpu = (time.perf_counter() - t0) / len(chosen), (time.process_time() - c0) / len(chosen)
    print(f"  evaluating {len(chosen)} scripts: {per:.3f} s per sign (CPU {cpu:.3f} s)"
          + ("" if every else f"; all {len(signs)} extrapolated: {per * len(signs):.0f} s (CPU {cpu * len(signs):.0f} s)"))
    return animations


def sizes(scene, humanoid, animations) -> None:
    total, seconds = 0, 0.0
    for _, anim in animations:
        part = animation_part(emit("wrl", scene, humanoid, [anim]), "wrl").encode("utf-8")
        total += len(gzip.compress(part, 9))
        seconds += anim.duration
    n = len(animations)
    print(f"\nAnimation-only gzip bytes per sign ({n} GSL signs, .wrl): {total / n:.0f} B on average,"
          f" {seconds / n:.2f} s per sign, {total * 8 / seconds / 1000:.2f} kbps")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=40, help="signs to evaluate (default 40)")
    parser.add_argument("--all", action="store_true", help="evaluate every GSL entry")
    args = parser.parse_args()
    scene, humanoids = load_avatar("default")
    shares(humanoids[0])
    animations = timings(humanoids[0], args.sample, args.all)
    sizes(scene, humanoids[0], animations)


if __name__ == "__main__":
    main()
