"""Nothing in, bitrate figures printed out: kbps (gzip) of the animation part, angle mode vs mm mode, and the largest errors.

Three clips on the default avatar: the walk (gallery/body/walk.step), ten
signed words (`sign_text` of the first ten single-word, non-function,
non-numeral lexicon keys in sorted order) and one
fingerspelled word. Each is evaluated three times: with `--reduce
angle:0.5` (the old rule), `--reduce mm:2` (the far end of each joint's
segment within 2 mm) and nearly unreduced (`angle:1e-6`, the reference).
For each mode: gzip bytes of `emit.animation_part` of the VRML file per
second of clip, in kbit/s; and, over every joint track sampled at the
reference's key times, the largest displacement of the segment's far end
(mm, the joint's own rotation: a per-joint local measure) and the largest
angle (degrees) from the reference.

    python bench/bitrate.py
"""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np

from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import EmitOptions, animation_part, emit
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.reduce import Reduction, far_end_displacement
from step2vrml.sign import Lexicon, gsl_library, sign_text
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

ROOT = Path(__file__).resolve().parent.parent
WALK = ROOT / "gallery" / "body" / "walk.step"
MODES = ("angle:0.5", "mm:2")
REFERENCE = "angle:0.000001"


def _sampled(track, times) -> np.ndarray:
    """(n, 4) the player's slerp of a reduced track at `times`."""
    out = []
    for t in times:
        k = int(np.searchsorted(track.times, t, side="right"))
        if k >= len(track.times):
            out.append(track.rotations[-1])
            continue
        a, b = track.rotations[max(k - 1, 0)], track.rotations[k]
        dt = track.times[k] - track.times[max(k - 1, 0)]
        u = 0.0 if dt <= 0 else (t - track.times[k - 1]) / dt
        out.append(quat.slerp(a, b, min(max(u, 0.0), 1.0)))
    return np.array(out)


def _errors(reduced, reference, humanoid) -> tuple[float, float]:
    """(largest far-end displacement mm, largest angle degrees) of reduced's joint tracks from the reference's."""
    mm = deg = 0.0
    for name, ref in reference.tracks.items():
        got = reduced.tracks.get(name)
        # A dropped track leaves the joint at its initial value, the reference's first key.
        values = _sampled(got, ref.times) if got is not None else np.tile(ref.rotations[0], (len(ref.times), 1))
        deg = max(deg, math.degrees(float(np.max(quat.angles_between(values, ref.rotations)))))
        joint = humanoid.joints.get(name)
        if joint is not None and joint.segment_length and joint.rest_direction is not None:
            lever = joint.segment_length * np.asarray(joint.rest_direction, dtype=float)
            mm = max(mm, 1000.0 * float(np.max(far_end_displacement(ref.rotations, values, lever))))
    return mm, deg


def _kbps(animation, scene, humanoid) -> tuple[float, int]:
    text = emit("wrl", scene, humanoid, [animation], EmitOptions(loop=True, start="load", title="bitrate"), [])
    part = gzip.compress(animation_part(text, "wrl").encode("utf-8"), 9, mtime=0)
    return 8 * len(part) / 1000.0 / animation.duration, len(part)


def _words(lexicon) -> list[str]:
    return [k[0] for k, g in sorted(lexicon.index.items())
            if len(k) == 1 and k[0].isalpha() and not lexicon.entries[g].function_word][:10]


def _clips(humanoid, lexicon):
    walk = parse(WALK.read_text(encoding="utf-8"), str(WALK))
    yield "walk", lambda r: evaluate(walk, humanoid, library=stdlib_programs(), reduction=r)
    words = _words(lexicon)
    for label, text in (("ten signed words", " ".join(words)), ("fingerspelled word", "Ζαχαρίας")):
        program = parse(sign_text(text, humanoid, lexicon=lexicon).program, "<sign>")
        yield label, lambda r, p=program: evaluate(p, humanoid, tempo=60.0, library=gsl_library(), reduction=r)


def main() -> None:
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    lexicon = Lexicon.load()
    print("ten words:", _words(lexicon))
    print(f"{'clip':20} {'mode':10} {'s':>6} {'keys':>6} {'gzip B':>7} {'kbps':>6} {'max mm':>7} {'max deg':>8}")
    for label, run in _clips(humanoid, lexicon):
        reference = run(Reduction.parse(REFERENCE))
        rates = []
        for mode in MODES:
            anim = run(Reduction.parse(mode))
            kbps, size = _kbps(anim, scene, humanoid)
            keys = sum(len(t.times) for t in anim.tracks.values())
            mm, deg = _errors(anim, reference, humanoid)
            rates.append(kbps)
            print(f"{label:20} {mode:10} {anim.duration:6.2f} {keys:6d} {size:7d} {kbps:6.2f} {mm:7.2f} {deg:8.3f}")
        print(f"{label:20} {'ratio':10} {'':6} {'':6} {'':7} {rates[1] / rates[0]:6.2f}  (mm / angle)")


if __name__ == "__main__":
    main()
