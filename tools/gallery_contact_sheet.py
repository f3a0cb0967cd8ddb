"""A built gallery site in; screenshots of its index and three entry pages at phone (390 px) and desk (1280 x 768) widths, side by side in one PNG out.

    step2vrml gallery -o /tmp/site --no-thumbnails --lexicon ../shared/sign-notation/gsl-dicta-sign-hamnosys.json --gloss ΕΥΧΑΡΙΣΤΩ
    python tools/gallery_contact_sheet.py /tmp/site [-o gallery/gallery-contact-sheet.png]

Each page is served on 127.0.0.1 and shot in headless Chromium as the
first screen a viewer sees (not the whole page), the player paused a
little into the clip.
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from PIL import Image, ImageDraw, ImageFont  # noqa: E402

from browserkit import LOAD_TIMEOUT_MS, chromium, serve  # noqa: E402

PAGES = ["index.html", "entries/efcharisto/default.html", "entries/dicta-gsl_905/default.html",
         "entries/walk/default.html"]
SIZES = [(390, 844), (1280, 768)]
READY = "window.step2vrmlPlayer && window.step2vrmlPlayer.ready && window.step2vrmlPlayer.frames > 3"


def shoot(site: Path, pages: list[str]) -> dict[tuple[str, int], bytes]:
    out = {}
    with serve(site) as base:
        for width, height in SIZES:
            with chromium(width, height) as browser:
                for rel in pages:
                    page = browser.new_page()
                    page.goto(base + rel)
                    if rel.startswith("entries/"):
                        page.wait_for_function(READY, timeout=LOAD_TIMEOUT_MS)
                        page.evaluate("window.step2vrmlPlayer.pause(); window.step2vrmlPlayer.seek(0.45)")
                    out[rel, width] = page.screenshot(type="png")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("site", type=Path)
    parser.add_argument("pages", nargs="*", default=PAGES)
    parser.add_argument("-o", "--output", default=str(ROOT / "gallery" / "gallery-contact-sheet.png"))
    args = parser.parse_args(argv)
    shots = shoot(args.site, args.pages)
    scale = 0.5
    rows = [[(rel, w) for rel in args.pages] for w, _ in SIZES]  # one row per width
    tiles = {key: Image.open(io.BytesIO(png)).convert("RGB") for key, png in shots.items()}
    tiles = {k: t.resize((round(t.width * scale), round(t.height * scale))) for k, t in tiles.items()}
    widths = [sum(tiles[k].width + 10 for k in row) for row in rows]
    heights = [max(tiles[k].height for k in row) + 26 for row in rows]
    sheet = Image.new("RGB", (max(widths), sum(heights)), "white")
    draw = ImageDraw.Draw(sheet)
    try:
        font = ImageFont.truetype("DejaVuSans.ttf", 12)
    except OSError:
        font = ImageFont.load_default()
    y = 0
    for row, height in zip(rows, heights):
        x = 0
        for rel, width in row:
            tile = tiles[rel, width]
            sheet.paste(tile, (x, y + 26))
            label = rel.replace("entries/", "").replace("/default.html", "")
            draw.text((x + 2, y + 6), f"{label} @ {width} px", fill="black", font=font)
            x += tile.width + 10
        y += height
    sheet.save(args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
