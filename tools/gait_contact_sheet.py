#!/usr/bin/env python3
"""A gallery script (the walk, the run) in, a contact sheet of X_ITE screenshots at evenly spaced moments out.

    python tools/gait_contact_sheet.py gallery/body/walk.step gallery/body/walk-contact-sheet.png
    python tools/gait_contact_sheet.py gallery/body/run.step gallery/body/run-contact-sheet.png --frames 12

The script is compiled onto the avatar (VRML97, started on click so nothing
plays by itself); for each moment, evenly spaced while the body moves, every
interpolator of the clip is set to that fraction, and the camera looks from the humanoid's left at where the
body is then (the floor's grid shows the ground passing); the last picture
is the whole path through the world-fixed Path_view at the clip's middle.
The stills are laid out with Pillow, each labelled with its time.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from browserkit import missing_requirements, x_ite_stage  # noqa: E402

_INTERPOLATOR = re.compile(r"DEF (\S+) (?:Orientation|Position)Interpolator")
_SET = """([names, f]) => {
  const scene = document.getElementById("canvas").browser.currentScene;
  for (const n of names) scene.getNamedNode(n).set_fraction = f;
}"""


def compile_clip(script: Path, avatar: str, out: Path, strip: bool) -> tuple[str, float, float]:
    """The compiled .wrl's text, the clip's length and when the body stops moving, in seconds."""
    run = [sys.executable, "-m", "step2vrml", str(script), avatar, "--start", "click", "--no-loop"]
    run += ["--strip-animation"] if strip else []
    subprocess.run(run + ["-o", str(out)], check=True)
    json_out = out.with_suffix(".json")
    subprocess.run(run + ["-o", str(json_out), "--format", "json"], check=True)
    clip = json.loads(json_out.read_text(encoding="utf-8"))
    moving = clip.get("translation") or {"times": [0.0], "positions": [[0.0, 0.0, 0.0]]}
    times, places = moving["times"], moving["positions"]
    stops = next((times[i] for i in range(len(times) - 1, 0, -1) if places[i - 1] != places[-1]), 0.0)
    return out.read_text(encoding="utf-8"), float(clip["duration"]), float(stops)


def shoot(script: Path, avatar: str, frames: int, size: int, strip: bool = False) -> list[tuple[str, bytes]]:
    stills = []
    with tempfile.TemporaryDirectory() as tmp, x_ite_stage(size, size) as stage:
        wrl = Path(tmp) / "clip.wrl"
        text, duration, stops = compile_clip(script, avatar, wrl, strip)
        span = stops if stops > 0 else duration  # the moments the body moves (a pose_reset after is idle)
        names = _INTERPOLATOR.findall(text)
        body = re.search(r"DEF (\S+) Humanoid \{", text).group(1)
        page = stage.x_ite_page(stage.add(wrl))
        for k in range(frames):
            f = k / (frames - 1) * span / duration
            page.page.evaluate(_SET, [names, f])
            page.frames(3)
            x, _, z = page.field(body, "translation")
            page.look((x + 2.4, 0.95, z + 0.6), (0.0, 1.0, 0.0, math.atan2(2.4, 0.6)))
            stills.append((f"{f * duration:.2f} s", page.screenshot()))
        middle = 0.5 * span / duration
        page.page.evaluate(_SET, [names, middle])
        page.bind("step2vrml_Path_view")
        stills.append((f"{middle * duration:.2f} s, Path_view", page.screenshot()))
        # a texture the avatar names and does not ship (nancy's logo) is a 404, not a broken scene
        errors = [e for e in stage.errors if not (e.startswith("http 404") or "Failed to load resource" in e)]
        if errors:
            raise SystemExit(f"browser errors: {errors}")
    return stills


def sheet(stills: list[tuple[str, bytes]], out: Path, columns: int, thumb: int) -> None:
    import io

    from PIL import Image, ImageDraw

    rows = math.ceil(len(stills) / columns)
    label_h = 18
    canvas = Image.new("RGB", (columns * thumb, rows * (thumb + label_h)), "white")
    draw = ImageDraw.Draw(canvas)
    for i, (label, data) in enumerate(stills):
        img = Image.open(io.BytesIO(data)).convert("RGB").resize((thumb, thumb))
        x, y = (i % columns) * thumb, (i // columns) * (thumb + label_h)
        canvas.paste(img, (x, y))
        draw.text((x + 4, y + thumb + 3), label, fill="black")
    canvas.save(out, optimize=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("script", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--avatar", default="default")
    parser.add_argument("--frames", type=int, default=11, help="moments from start to end (default 11)")
    parser.add_argument("--size", type=int, default=360, help="pixels per still in the browser")
    parser.add_argument("--strip", action="store_true", help="compile with --strip-animation (the avatar's own "
                        "Scripts and TimeSensors out: nancy's load a file we do not have)")
    parser.add_argument("--thumb", type=int, default=220, help="pixels per still on the sheet")
    args = parser.parse_args(argv)
    problem = missing_requirements()
    if problem:
        print(f"gait_contact_sheet: {problem}", file=sys.stderr)
        return 2
    sheet(shoot(args.script, args.avatar, max(2, args.frames), args.size, args.strip), args.out, 4, args.thumb)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
