"""Ten signs of the Dicta-Sign GSL lexicon (read from ../shared) realised on the default avatar, each screenshotted in X_ITE at its held posture, in one labelled PNG.

    python tools/notation_contact_sheet.py [-o gallery/signs/dicta-contact-sheet.png] [GLOSS ...]

The held posture is the pose the realised script holds before its hands go
back to rest (the clip's end less the rest transition and a little): each
joint's rotation is read from the evaluated tracks and set on the avatar in
X_ITE, seen from the avatar's signing viewpoint (Best_view).
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from PIL import Image, ImageDraw, ImageFont  # noqa: E402

from animkit import state_at  # noqa: E402
from browserkit import x_ite_stage  # noqa: E402
from step2vrml.avatar.loader import load_avatar  # noqa: E402
from step2vrml.emit.common import axis_angles  # noqa: E402
from step2vrml.notation import paths  # noqa: E402
from step2vrml.notation.lexicon import load_lexicon  # noqa: E402
from step2vrml.notation.realise import realise  # noqa: E402
from step2vrml.notation.report import evaluate_script  # noqa: E402

LEXICON = ROOT.parent / "shared" / "sign-notation" / "gsl-dicta-sign-hamnosys.json"
GLOSSES = ["ΕΥΧΑΡΙΣΤΩ", "ΚΑΛΗΜΕΡΑ", "ΝΕΡΟ", "ΣΧΟΛΕΙΟ", "ΟΙΚΟΓΕΝΕΙΑ", "ΦΙΛΟΣ", "ΕΓΩ", "ΕΣΥ", "ΝΑΙ", "ΟΧΙ"]
W, H = 300, 360


def held_poses(glosses: list[str]):
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    lexicon = load_lexicon(LEXICON)
    for gloss in glosses:
        entry = next(e for e in lexicon.lookup(gloss) if e.sign is not None)
        result = realise(entry.sign, humanoid)
        animation = evaluate_script(result.script, humanoid)
        t = max(0.0, animation.duration - paths.DEFAULTS["rest"] - 0.05)
        pose, _, _ = state_at(animation, t)
        yield gloss, entry.id, {humanoid.joints[n].def_name: axis_angles(q[None, :])[0] for n, q in pose.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("glosses", nargs="*", default=GLOSSES)
    parser.add_argument("-o", "--output", default=str(ROOT / "gallery" / "signs" / "dicta-contact-sheet.png"))
    args = parser.parse_args(argv)
    shots = []
    with x_ite_stage(W, H) as stage:
        page = stage.x_ite_page(stage.add(ROOT / "hanim_models" / "default.wrl"))
        page.bind("hanim_Best_view")
        for gloss, ident, pose in held_poses(args.glosses):
            page.page.evaluate("""(pose) => {
              const scene = document.getElementById("canvas").browser.currentScene;
              for (const [name, r] of Object.entries(pose))
                scene.getNamedNode(name).rotation = new X3D.SFRotation(r[0], r[1], r[2], r[3]);
            }""", {k: [float(v) for v in r] for k, r in pose.items()})
            page.frames(4)
            shots.append((f"{gloss} ({ident})", page.screenshot()))
            page.page.evaluate("""(names) => {
              const scene = document.getElementById("canvas").browser.currentScene;
              for (const name of names) scene.getNamedNode(name).rotation = new X3D.SFRotation(0, 0, 1, 0);
            }""", list(pose))
    cols = 5
    rows = (len(shots) + cols - 1) // cols
    sheet = Image.new("RGB", (cols * W, rows * (H + 22)), "white")
    draw = ImageDraw.Draw(sheet)
    try:
        font = ImageFont.truetype("DejaVuSans.ttf", 15)
    except OSError:
        font = ImageFont.load_default()
    for k, (label, png) in enumerate(shots):
        x, y = (k % cols) * W, (k // cols) * (H + 22)
        sheet.paste(Image.open(io.BytesIO(png)).convert("RGB"), (x, y + 22))
        draw.text((x + 6, y + 3), label, fill="black", font=font)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    sheet.save(args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
