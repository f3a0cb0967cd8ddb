"""Built entry pages in; a PNG still of each one's canvas (taken in one page of one headless Chromium) out, or the reason there is none.

The site folder is served on 127.0.0.1 (an ephemeral port, only while the
stills are taken) and one "studio" page (templates/gallery_stills.html.j2,
answered by the browser itself at STUDIO_PATH, never written to the site)
loads X3DOM once. For each entry page the studio fetches the page, swaps
its <Scene> content into the one canvas, holds the pose at STILL_PHASE as
the page's own `?still=` view does (gallery.js), waits until X3DOM has drawn
it once after the pose was posted and reads the canvas through X3DOM's
runtime.getScreenshot(). The page is not reloaded between stills, so X3DOM's
script, its shaders and its WebGL context are set up once per build instead
of once per still: 20 stills 23 s against 55 s opening each page in turn, on
this loaded 2-core machine; the PNG bytes are the same either way.

Without Chromium or Playwright the build goes on and each entry gets the
note NO_BROWSER instead. A page that cannot be shot costs its still only.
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
THUMB_SIZE = (240, 270)  # CSS px of a still (the index shows it at that size)
STILL_PHASE = 0.4  # fraction of the first cycle shown in the still
LOAD_TIMEOUT_MS = 60_000  # for the studio page, and for each still
# Where the studio is answered: at an entry page's depth (entries/<id>/<avatar>.html), so the
# relative URLs of a swapped-in scene resolve as they do on its own page.
STUDIO_PATH = "entries/_stills/studio.html"


def chromium_path() -> str | None:
    """The Chromium to use, or None when this machine cannot take stills."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return None
    return next((c for c in CHROMIUM_CANDIDATES if Path(c).exists()), None)


def studio_html(x3dom_urls: tuple[str, str], size: tuple[int, int]) -> str:
    """The studio page for `size` (CSS px) stills; `x3dom_urls` (js, css) as the site's pages use them."""
    from .pages import environment

    def from_entry(url: str) -> str:
        return url if "//" in url else f"../../{url}"

    return environment().get_template("gallery_stills.html.j2").render(
        x3dom_js=from_entry(x3dom_urls[0]), x3dom_css=from_entry(x3dom_urls[1]), root="../../",
        width=size[0], height=size[1])


def take_stills(site: Path, pages: list[str], size: tuple[int, int], progress=None,
                x3dom_urls: tuple[str, str] = ("x3dom/x3dom.js", "x3dom/x3dom.css")) -> dict[str, bytes | str]:
    """Page path (relative to `site`) -> PNG bytes of its canvas, or a note saying why there is none."""
    if not pages:
        return {}
    chromium = chromium_path()
    if chromium is None:
        return {page: NO_BROWSER for page in pages}
    from playwright.sync_api import sync_playwright

    results: dict[str, bytes | str] = {}
    profile = tempfile.mkdtemp(prefix="step2vrml-thumbs-")
    studio = studio_html(x3dom_urls, size)
    try:
        with serve_folder(site) as base, sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                profile, executable_path=chromium, headless=True, args=CHROMIUM_FLAGS,
                viewport={"width": 800, "height": 600}, device_scale_factor=1)
            try:
                tab = context.new_page()
                tab.route(base + STUDIO_PATH, lambda route: route.fulfill(
                    body=studio, content_type="text/html; charset=utf-8"))
                problem = _open_studio(tab, base + STUDIO_PATH)
                for rel in pages:
                    results[rel] = problem or _still(tab, base + rel)
                    if progress is not None:
                        progress()
            finally:
                context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    return results


def _open_studio(tab, url: str) -> str | None:
    """None once the studio's X3DOM runtime is up; else the note every still gets."""
    try:
        tab.goto(url, wait_until="load", timeout=LOAD_TIMEOUT_MS)
        tab.wait_for_function("window.step2vrmlStudio && window.step2vrmlStudio.ready", timeout=LOAD_TIMEOUT_MS)
        return None
    except Exception as exc:  # noqa: BLE001 - no studio costs the stills, not the build
        return _note(exc)


def _still(tab, url: str) -> bytes | str:
    """The page's scene shown in the studio, as PNG bytes (or the note why not)."""
    try:
        data_url = tab.evaluate("([url, phase, ms]) => window.step2vrmlStudio.show(url, phase, ms)",
                                [url, STILL_PHASE, LOAD_TIMEOUT_MS])
        return base64.b64decode(data_url.split(",", 1)[1])
    except Exception as exc:  # noqa: BLE001 - a page that cannot be shot costs its still, not the build
        return _note(exc)


def _note(exc: BaseException) -> str:
    return f"thumbnail skipped: {type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
