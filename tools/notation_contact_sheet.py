"""Ten signs of the Dicta-Sign GSL lexicon (read from ../shared) realised on the default avatar, each screenshotted in X_ITE at its held posture, in one labelled PNG.

    python tools/notation_contact_sheet.py [-o gallery/signs/dicta-contact-sheet.png] [GLOSS ...]

The held posture is the pose the realised script holds before its hands go
back to rest (the clip's end less the rest transition and a little), seen
from the avatar's signing viewpoint (Best_view).
"""

from __future__ import annotations

import argparse

from posekit import ROOT, pose_at, sheet, shots
from step2vrml.avatar.loader import load_avatar
from step2vrml.notation import paths
from step2vrml.notation.lexicon import load_lexicon
from step2vrml.notation.realise import realise
from step2vrml.notation.report import evaluate_script

LEXICON = ROOT.parent / "shared" / "sign-notation" / "gsl-dicta-sign-hamnosys.json"
GLOSSES = ["ΕΥΧΑΡΙΣΤΩ", "ΚΑΛΗΜΕΡΑ", "ΝΕΡΟ", "ΣΧΟΛΕΙΟ", "ΟΙΚΟΓΕΝΕΙΑ", "ΦΙΛΟΣ", "ΕΓΩ", "ΕΣΥ", "ΝΑΙ", "ΟΧΙ"]
W, H = 300, 360


def held_poses(glosses: list[str]):
    humanoid = load_avatar("default")[1][0]
    lexicon = load_lexicon(LEXICON)
    for gloss in glosses:
        entry = next(e for e in lexicon.lookup(gloss) if e.sign is not None)
        animation = evaluate_script(realise(entry.sign, humanoid).script, humanoid)
        t = max(0.0, animation.duration - paths.DEFAULTS["rest"] - 0.05)
        yield f"{gloss} ({entry.id})", pose_at(humanoid, animation, t), None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("glosses", nargs="*", default=GLOSSES)
    parser.add_argument("-o", "--output", default=str(ROOT / "gallery" / "signs" / "dicta-contact-sheet.png"))
    args = parser.parse_args(argv)
    sheet(shots(list(held_poses(args.glosses)), W, H), 5, W, H, args.output)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
