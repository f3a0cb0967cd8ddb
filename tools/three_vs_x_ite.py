"""A sign's held posture rendered by three.js (from our .glb) and by X_ITE (the avatar posed with the same rotations), side by side in one PNG.

    python tools/three_vs_x_ite.py [GLOSS] [-o gallery/formats/kalimera-three-vs-x_ite.png]

Both cameras stand at (0, 1.45, 1.6) looking 8 degrees down; X3D's 45 degree
field of view spans the narrower side (the width), three.js's fov the height,
so three.js is given the matching vertical angle.
"""

from __future__ import annotations

import argparse
import io
import math
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from PIL import Image, ImageDraw  # noqa: E402

from browserkit import x_ite_stage  # noqa: E402
from step2vrml.avatar.loader import load_avatar  # noqa: E402
from step2vrml.emit import emit  # noqa: E402
from step2vrml.emit.common import axis_angles  # noqa: E402
from step2vrml.evaluate import evaluate  # noqa: E402
from step2vrml.step.library import stdlib_programs  # noqa: E402
from step2vrml.step.parser import parse  # noqa: E402
from threekit import three_stage  # noqa: E402

W, H = 480, 640
EYE, PITCH = (0.0, 1.45, 1.6), math.radians(-8)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gloss", nargs="?", default="kalimera", help="a lexicon sign (sign(h, GLOSS))")
    parser.add_argument("-o", "--output", default=str(ROOT / "gallery" / "formats" / "kalimera-three-vs-x_ite.png"))
    args = parser.parse_args(argv)
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    animation = evaluate(parse(f"sign(h, {args.gloss}).", "<held>"), humanoid, library=stdlib_programs())
    held = {name: axis_angles(track.rotations[-1:])[0] for name, track in animation.tracks.items()}
    with tempfile.TemporaryDirectory() as tmp:
        glb = Path(tmp) / "held.glb"
        glb.write_bytes(emit("glb", scene, humanoid, [animation]))
        look_at = (0.0, EYE[1] + EYE[2] * math.tan(PITCH), 0.0)
        vertical = 2 * math.degrees(math.atan(math.tan(math.radians(22.5)) * H / W))
        with three_stage(W, H) as stage:
            page = stage.three_page(stage.add(glb), eye=EYE, at=look_at, fov=vertical)
            three_png = page.screenshot(animation.duration)
        with x_ite_stage(W, H) as stage:
            page = stage.x_ite_page(stage.add(ROOT / "hanim_models" / "default.wrl"))
            for name, rotation in held.items():
                page.set_rotation(humanoid.joints[name].def_name, tuple(float(v) for v in rotation))
            page.look(EYE, (1.0, 0.0, 0.0, PITCH))
            x_ite_png = page.screenshot()
    sheet = Image.new("RGB", (2 * W + 30, H + 40), "white")
    draw = ImageDraw.Draw(sheet)
    for k, (label, png) in enumerate((("three.js 0.187 (.glb)", three_png), ("X_ITE 15.0.1 (.wrl)", x_ite_png))):
        sheet.paste(Image.open(io.BytesIO(png)).convert("RGB"), (10 + k * (W + 10), 30))
        draw.text((10 + k * (W + 10), 8), f"{label}: sign(h, {args.gloss}), held", fill="black")
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    sheet.save(args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
