"""Poses in, X_ITE screenshots and labelled contact sheets out: the shared part of the contact-sheet tools (tools/*_contact_sheet.py).

A pose is {joint DEF name: SFRotation (x, y, z, angle)} on the default
avatar; `shots` sets each pose in one X_ITE page (headless Chromium),
optionally moves the camera, screenshots it and puts the joints back to
rest; `sheet` lays the stills out in a grid with a label above each.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from PIL import Image, ImageDraw, ImageFont  # noqa: E402

from animkit import state_at  # noqa: E402
from browserkit import x_ite_stage  # noqa: E402
from step2vrml.emit.common import axis_angles  # noqa: E402

_SET = """(pose) => {
  const scene = document.getElementById("canvas").browser.currentScene;
  for (const [name, r] of Object.entries(pose))
    scene.getNamedNode(name).rotation = new X3D.SFRotation(r[0], r[1], r[2], r[3]);
}"""


def pose_at(humanoid, animation, t: float) -> dict[str, list[float]]:
    """The pose the player shows at `t`, as DEF name -> SFRotation."""
    pose, _, _ = state_at(animation, t)
    return {humanoid.joints[n].def_name: [float(v) for v in axis_angles(q[None, :])[0]] for n, q in pose.items()}


def shots(poses, width: int, height: int, viewpoint: str | None = "hanim_Best_view"):
    """[(label, png bytes)] for [(label, pose, camera or None)]; camera = (position, axis-angle)."""
    out = []
    with x_ite_stage(width, height) as stage:
        page = stage.x_ite_page(stage.add(ROOT / "hanim_models" / "default.wrl"))
        if viewpoint:
            page.bind(viewpoint)
        for label, pose, camera in poses:
            page.page.evaluate(_SET, pose)
            if camera is not None:
                page.look(*camera)
            page.frames(4)
            out.append((label, page.screenshot()))
            page.page.evaluate(_SET, {name: [0.0, 0.0, 1.0, 0.0] for name in pose})
    return out


def sheet(stills, cols: int, width: int, height: int, output: str | Path, tile: int | None = None) -> None:
    """The stills in a grid, `tile` px wide each (default: as shot), labelled, saved as PNG."""
    tile_w = tile or width
    tile_h = round(height * tile_w / width)
    rows = (len(stills) + cols - 1) // cols
    page = Image.new("RGB", (cols * tile_w, rows * (tile_h + 22)), "white")
    draw = ImageDraw.Draw(page)
    try:
        font = ImageFont.truetype("DejaVuSans.ttf", 14)
    except OSError:
        font = ImageFont.load_default()
    for k, (label, png) in enumerate(stills):
        x, y = (k % cols) * tile_w, (k // cols) * (tile_h + 22)
        page.paste(Image.open(io.BytesIO(png)).convert("RGB").resize((tile_w, tile_h)), (x, y + 22))
        draw.text((x + 5, y + 3), label, fill="black", font=font)
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    page.save(output)
    print(f"wrote {output}")
