#!/usr/bin/env python3
"""The shipped avatars in, their front and side screenshots out, rendered by X_ITE in headless Chromium.

    python tools/screenshot.py                 # hanim_models/<name>-front.png, <name>-side.png
    python tools/screenshot.py default --out /tmp/shots --closeups

Each avatar's .wrl and .x3d are both loaded (a file that fails to load, or
logs a console error, fails the run); the pictures come from the .wrl
through its Front_view and Side_view viewpoints. `--closeups` adds head and
hand pictures for checking the geometry (not committed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from browserkit import missing_requirements, x_ite_stage  # noqa: E402

MODELS = ROOT / "hanim_models"
NAMES = ("default", "second", "loa1")
VIEWS = {"front": "hanim_Front_view", "side": "hanim_Side_view"}
# name -> (position, orientation) of a close-up camera, for a 1.75 m body
CLOSEUPS = {
    "head": ((0.0, 1.64, 0.45), (0.0, 0.0, 1.0, 0.0)),
    "lefthand": ((0.55, 0.78, 0.0), (0.0, 1.0, 0.0, 1.5708)),
    "hands-front": ((0.0, 0.82, 0.9), (0.0, 0.0, 1.0, 0.0)),
    "signing": ((0.0, 1.3, 1.45), (0.0, 0.0, 1.0, 0.0)),
}


def shoot(names, out: Path, width: int, height: int, closeups: bool) -> list[str]:
    """Render every view of every avatar; returns the console/page errors seen."""
    out.mkdir(parents=True, exist_ok=True)
    with x_ite_stage(width, height) as stage:
        for name in names:
            for suffix in (".x3d", ".wrl"):
                page = stage.x_ite_page(stage.add(MODELS / f"{name}{suffix}"))
                if suffix == ".x3d":
                    page.page.close()
                    continue
                for view, viewpoint in VIEWS.items():
                    page.bind(viewpoint)
                    page.screenshot(out / f"{name}-{view}.png")
                    print(f"wrote {out / f'{name}-{view}.png'}")
                if closeups:
                    for view, (position, orientation) in CLOSEUPS.items():
                        page.look(position, orientation)
                        page.screenshot(out / f"{name}-{view}.png")
                        print(f"wrote {out / f'{name}-{view}.png'}")
                page.page.close()
        return list(stage.errors)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"avatars: {', '.join(NAMES)} (default: all)")
    parser.add_argument("--out", type=Path, default=MODELS, help="folder for the PNGs (default: hanim_models/)")
    parser.add_argument("--size", default="480x640", help="WIDTHxHEIGHT in pixels (default 480x640)")
    parser.add_argument("--closeups", action="store_true", help="also head and hand close-ups")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in NAMES]
    if unknown:
        parser.error(f"no avatar named {unknown[0]!r}; the avatars are {', '.join(NAMES)}")
    problem = missing_requirements()
    if problem:
        print(f"screenshot: {problem}", file=sys.stderr)
        return 2
    width, height = (int(v) for v in args.size.lower().split("x"))
    errors = shoot(args.names or NAMES, args.out, width, height, args.closeups)
    for error in errors:
        print(f"screenshot: browser error: {error}", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
