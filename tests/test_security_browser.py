"""The three hostile avatars (img onerror, svg onload, iframe srcdoc) in headless Chromium: on the X3DOM page, a gallery page and the author page no script of theirs runs."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import pytest

from browserkit import LOAD_TIMEOUT_MS, X3DOM_DIST, chromium, missing_requirements, serve
from step2vrml.author.server import running
from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import EmitOptions, emit
from step2vrml.gallery.build import build_site
from step2vrml.motion.tracks import Animation

HOSTILE = Path(__file__).parent / "cases" / "hostile"
AVATARS = sorted(p.name for p in HOSTILE.iterdir() if p.suffix in (".wrl", ".x3d"))
# What the payloads would leave behind; the X3DOM scene is built when the skull's node exists.
_BUILT = "(() => { const el = document.getElementById('hanim_skull'); return !!(el && el._x3domNode); })()"
_LEFT = """() => ({pwned: window.__pwned === undefined ? null : String(window.__pwned),
  tags: Array.from(document.querySelectorAll('x3d img, x3d svg, x3d iframe, x3d math, x3d script')).map(e => e.localName),
  handlers: Array.from(document.querySelectorAll('*')).flatMap(
    e => Array.from(e.attributes).filter(a => /^on/i.test(a.name)).map(a => e.localName + '.' + a.name))})"""
CONTROL = """<!DOCTYPE html><html><body>
<img src="x" onerror="window.__pwned = 'img'">
<svg onload="window.__pwned2 = 'svg'"></svg>
<iframe srcdoc="<script>parent.__pwned3 = 'iframe'</script>"></iframe>
</body></html>"""

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(bool(missing_requirements()), reason=missing_requirements() or "")]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The X3DOM page of each hostile avatar, a gallery of one entry on all three, and a control page."""
    root = tmp_path_factory.mktemp("hostile-site")
    for name in ("x3dom.js", "x3dom.css"):
        shutil.copy(X3DOM_DIST / name, root / name)
    for name in AVATARS:
        scene, (h,) = load_avatar(str(HOSTILE / name))
        page = emit("html", scene, h, [Animation(1.0, {}, name="rest")], EmitOptions(), [])
        (root / f"{name}.html").write_text(page, encoding="utf-8")
    (root / "control.html").write_text(CONTROL, encoding="utf-8")
    src = root / "src"
    src.mkdir()
    (src / "wait.step").write_text("% title: Wait\nwait(1).\n", encoding="utf-8")
    (src / "manifest.toml").write_text(textwrap.dedent("""
        [[entry]]
        id = "wait"
        title = "Wait"
        category = "body"
        script = "wait.step"
        description = "Nothing moves."
        """), encoding="utf-8")
    report = build_site(src, root / "gallery", avatars=[str(HOSTILE / n) for n in AVATARS],
                        thumbnails_on=False, progress=False)
    assert report.failed == {}, report.failed
    return root


@pytest.fixture(scope="module")
def browser(site):
    with serve(site) as base, chromium(700, 700) as b:
        b.base = base
        yield b


def _left_behind(page) -> dict:
    page.wait_for_function(_BUILT, timeout=LOAD_TIMEOUT_MS)
    page.wait_for_function("document.readyState === 'complete'", timeout=LOAD_TIMEOUT_MS)
    return page.evaluate(_LEFT)


def test_the_payloads_do_run_in_this_chromium(browser):
    page = browser.new_page()  # without the allow-list, this is what an avatar's markup would do
    page.goto(browser.base + "control.html")
    page.wait_for_function("window.__pwned && window.__pwned2 && window.__pwned3", timeout=LOAD_TIMEOUT_MS)
    page.close()


@pytest.mark.parametrize("name", AVATARS)
def test_x3dom_page_runs_no_avatar_script(browser, name):
    page = browser.new_page()
    page.goto(f"{browser.base}{name}.html")
    assert _left_behind(page) == {"pwned": None, "tags": [], "handlers": []}
    page.close()


def test_gallery_pages_run_no_avatar_script(browser, site):
    pages = sorted((site / "gallery").rglob("*.html"))
    entries = [p for p in pages if p.name != "index.html" and "wait" in p.as_posix()]
    assert len(entries) == len(AVATARS), pages
    for path in entries:
        page = browser.new_page()
        page.goto(browser.base + path.relative_to(site).as_posix())
        assert _left_behind(page) == {"pwned": None, "tags": [], "handlers": []}, path
        page.close()


def test_author_page_runs_no_avatar_script(browser):
    with running(folders=[HOSTILE]) as srv:
        page = browser.new_page()
        page.goto(srv.url + "?size=160x200")
        page.wait_for_function("window.step2vrmlAuthor && window.step2vrmlAuthor.ready", timeout=LOAD_TIMEOUT_MS)
        for name in AVATARS:
            version = page.evaluate("window.step2vrmlAuthor.sceneVersion")
            page.evaluate("(p) => window.step2vrmlAuthor.loadAvatar(p)", str(HOSTILE / name))
            page.wait_for_function(f"window.step2vrmlAuthor.sceneVersion > {version} && window.step2vrmlAuthor.ready",
                                   timeout=LOAD_TIMEOUT_MS)
            assert _left_behind(page) == {"pwned": None, "tags": [], "handlers": []}, name
        page.close()
