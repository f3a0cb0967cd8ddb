"""Built entry pages in; a PNG still of each one's canvas (taken in one headless Chromium) out, or the reason there is none.

The site folder is served on 127.0.0.1 (an ephemeral port, only while the
stills are taken) and each page is opened as `PAGE?still=PHASE`: the
gallery's player script (templates/static/gallery.js) then holds the pose
at that phase, so the still shows the movement, not the rest pose. One
browser serves every page of a build. Without Chromium or Playwright the
build goes on and each entry gets the note NO_BROWSER instead.
"""

from __future__ import annotations

import base64
import shutil
import tempfile
from pathlib import Path

from ..httpserve import serve_folder

NO_BROWSER = "thumbnail skipped: no headless browser"
CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]
STILL_PHASE = 0.4  # fraction of the first cycle shown in the still
LOAD_TIMEOUT_MS = 60_000
# Pages loading at once in the one browser. One is fastest here: with no GPU every
# page is drawn in software, so on 2 shared cores two or three tabs only take
# turns on the CPU and each batch waits for its slowest page (15 pages: 33-40 s
# with one tab, 58-61 s with two, 52 s with three).
PARALLEL = 1


def chromium_path() -> str | None:
    """The Chromium to use, or None when this machine cannot take stills."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return None
    return next((c for c in CHROMIUM_CANDIDATES if Path(c).exists()), None)


def take_stills(site: Path, pages: list[str], size: tuple[int, int], progress=None) -> dict[str, bytes | str]:
    """Page path (relative to `site`) -> PNG bytes of its canvas, or a note saying why there is none."""
    if not pages:
        return {}
    chromium = chromium_path()
    if chromium is None:
        return {page: NO_BROWSER for page in pages}
    from playwright.sync_api import sync_playwright

    results: dict[str, bytes | str] = {}
    profile = tempfile.mkdtemp(prefix="step2vrml-thumbs-")
    query = f"?still={STILL_PHASE}&size={size[0]}x{size[1]}"
    try:
        with serve_folder(site) as base, sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                profile, executable_path=chromium, headless=True, args=CHROMIUM_FLAGS,
                viewport={"width": 800, "height": 600}, device_scale_factor=1)
            try:
                tabs = [context.new_page() for _ in range(PARALLEL)]
                for start in range(0, len(pages), PARALLEL):
                    batch = list(zip(tabs, pages[start:start + PARALLEL]))
                    for tab, rel in batch:  # the batch's tabs load at once
                        _open(tab, f"{base}{rel}{query}")
                    for tab, rel in batch:
                        results[rel] = _still(tab)
                        if progress is not None:
                            progress()
            finally:
                context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    return results


def _open(tab, url: str) -> None:
    try:
        tab.goto(url, wait_until="commit")
    except Exception:  # noqa: BLE001 - reported by _still when the page never gets ready
        pass


def _still(tab) -> bytes | str:
    """The canvas as PNG, read through X3DOM's own runtime.getScreenshot() (a data: URL)."""
    try:
        tab.wait_for_function("window.step2vrmlPlayer && window.step2vrmlPlayer.ready "
                              "&& window.step2vrmlPlayer.frames > 3", timeout=LOAD_TIMEOUT_MS)
        url = tab.evaluate("document.getElementById('step2vrml-player').runtime.getScreenshot()")
        return base64.b64decode(url.split(",", 1)[1])
    except Exception as exc:  # noqa: BLE001 - a page that cannot be shot costs its still, not the build
        return f"thumbnail skipped: {type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
