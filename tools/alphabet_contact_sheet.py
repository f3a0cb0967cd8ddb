"""The 24 letters of the Greek manual alphabet as step2vrml makes them on the default avatar, each held and screenshotted in X_ITE from in front of the right hand, in one 6 x 4 PNG.

    python tools/alphabet_contact_sheet.py [-o gallery/alphabet/contact-sheet.png]

Each letter is evaluated held (`seq([letter(h, right, L, 0.6), wait(0.1)])`);
the camera looks along -Z from 0.42 m in front of the point midway between
the wrist and the middle finger's PIP joint (forward kinematics of the held
pose), 480 x 480 per still, shown at 150 x 150.
"""

from __future__ import annotations

import argparse
import re

import numpy as np

from posekit import ROOT, pose_at, sheet, shots
from animkit import state_at
from step2vrml.avatar.loader import load_avatar
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.kinematics import world_positions
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

ALPHABET = ROOT / "step2vrml" / "stdlib" / "gsl" / "alphabet.step"
W = H = 480


def letters() -> list[tuple[str, str]]:
    return re.findall(r"^letter_form\((\w+), '(\w)'", ALPHABET.read_text(encoding="utf-8"), re.M)


def held(humanoid, library):
    for name, glyph in letters():
        animation = evaluate(parse(f"seq([letter(h, right, {name}, 0.6), wait(0.1)]).", "<letter>"),
                             humanoid, library=library)
        t = animation.duration - 1e-3
        pose, _, _ = state_at(animation, t)
        points = world_positions(humanoid, pose, np.zeros(3), quat.identity(), np.zeros(3))
        target = (points[humanoid.joint("r_wrist").name] + points[humanoid.joint("r_middle2").name]) / 2
        camera = ((float(target[0]), float(target[1]), float(target[2]) + 0.42), (0.0, 0.0, 1.0, 0.0))
        yield f"{glyph} {name}", pose_at(humanoid, animation, t), camera


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(ROOT / "gallery" / "alphabet" / "contact-sheet.png"))
    args = parser.parse_args(argv)
    humanoid = load_avatar("default")[1][0]
    sheet(shots(list(held(humanoid, stdlib_programs())), W, H, viewpoint=None), 6, W, H, args.output, tile=150)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
