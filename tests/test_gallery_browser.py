"""The built gallery in a real headless Chromium on 127.0.0.1: links resolve, pages play, speed works, the avatar is drawn, stills exist."""

from __future__ import annotations

import json
from urllib.parse import urljoin

import pytest
from lxml import html

from browserkit import LOAD_TIMEOUT_MS, chromium, missing_requirements, serve
from test_gallery import GOOD, write_gallery
from step2vrml.gallery.build import build_site

pytestmark = pytest.mark.skipif(missing_requirements() is not None, reason=str(missing_requirements()))


def page_errors_json(errors: list[str]) -> str:
    return json.dumps(errors, indent=2)


PAGES = ["entries/nod/default.html", "entries/walk/default.html", "entries/walk/second.html"]

_JS_ROTATION = """(def) => {
  const r = document.getElementById(def)._x3domNode._vf.rotation;
  return [r.x, r.y, r.z, r.w];
}"""
_JS_RUN = """async ([speed, ms]) => {
  const p = window.step2vrmlPlayer;
  p.pause(); p.seek(0); p.setSpeed(speed);
  const t0 = performance.now();
  p.play();
  await new Promise(r => setTimeout(r, ms));
  p.pause();
  const timer = document.getElementById(document.getElementById("step2vrml-player").dataset.timer);
  return {phase: p.phase, elapsed: performance.now() - t0,
          sensor: timer._x3domNode._vf.fraction_changed};
}"""
# [width, height, share] of a PNG: the share of pixels that differ from its top-left one (the background).
_JS_PNG_COVERAGE = """async (src) => {
  const img = new Image();
  await new Promise((ok, no) => { img.onload = ok; img.onerror = no; img.src = src; });
  const c = document.createElement("canvas");
  c.width = img.width; c.height = img.height;
  const g = c.getContext("2d");
  g.drawImage(img, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  let covered = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - d[0]) + Math.abs(d[i + 1] - d[1]) + Math.abs(d[i + 2] - d[2]) > 40) covered++;
  }
  return [img.width, img.height, covered / (d.length / 4)];
}"""
# The share of the player's canvas that differs from its top-left pixel (the background).
_JS_COVERAGE = f"""async () => (await ({_JS_PNG_COVERAGE})(
  document.getElementById("step2vrml-player").runtime.getScreenshot()))[2]"""

TRANSITION_FRAMES = 600  # frames after a viewpoint click by which the framed view must show


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    src = write_gallery(tmp_path_factory.mktemp("src"), GOOD)
    folder = tmp_path_factory.mktemp("site")
    report = build_site(src, folder, progress=False)
    assert report.failed == {} and report.thumbnail_notes == {}, report
    return folder


@pytest.fixture(scope="module")
def browser(site):
    with serve(site) as base, chromium(900, 1200) as b:
        b.base = base
        yield b


def open_page(browser, rel: str):
    page = browser.new_page()
    page.goto(browser.base + rel)
    page.wait_for_function("window.step2vrmlPlayer && window.step2vrmlPlayer.ready "
                           "&& window.step2vrmlPlayer.frames > 3", timeout=LOAD_TIMEOUT_MS)
    return page


def test_index_lists_every_entry_and_every_link_resolves(site, browser):
    page = browser.new_page()
    page.goto(browser.base + "index.html")
    assert set(page.eval_on_selector_all("li.card", "els => els.map(e => e.dataset.entry)")) == {"nod", "walk"}
    refs = page.eval_on_selector_all("a[href], img[src], link[href], script[src]",
                                     "els => els.map(e => e.href || e.src)")
    for rel in PAGES:  # and every link of every entry page
        doc = html.parse(str(site / rel)).getroot()
        refs += [urljoin(browser.base + rel, e.get("href") or e.get("src"))
                 for e in doc.iter("a", "img", "link", "script") if e.get("href") or e.get("src")]
    refs = {url.split("#")[0] for url in refs if url.startswith(browser.base)}
    assert len(refs) > 20
    for url in sorted(set(refs)):
        response = page.request.get(url)
        assert response.ok, f"{url}: HTTP {response.status}"
    page.close()
    assert not browser.errors, page_errors_json(browser.errors)


@pytest.mark.parametrize("rel", PAGES)
def test_entry_page_plays_without_errors(browser, rel):
    page = open_page(browser, rel)
    # every driven joint: a walk's planted ankle, say, holds still for a while and that is right
    joints = page.eval_on_selector("#step2vrml-player", "e => e.dataset.joints.split(' ')")
    first = [page.evaluate(_JS_ROTATION, joint) for joint in joints]
    page.wait_for_function("""([joints, first]) => joints.some((def, i) => {
        const r = document.getElementById(def)._x3domNode._vf.rotation;
        return [r.x, r.y, r.z, r.w].some((v, k) => v !== first[i][k]);
    })""", arg=[joints, first], timeout=LOAD_TIMEOUT_MS)  # some driven joint moves while it plays
    page.close()
    assert not browser.errors, page_errors_json(browser.errors)


def test_speed_control_changes_the_playback_rate(browser):
    page = open_page(browser, "entries/walk/default.html")
    slow = page.evaluate(_JS_RUN, [1.0, 800])
    fast = page.evaluate(_JS_RUN, [2.0, 800])
    rate = (fast["phase"] / fast["elapsed"]) / (slow["phase"] / slow["elapsed"])
    assert 1.6 < rate < 2.4, (slow, fast)
    # the TimeSensor's output (what the ROUTEs carry to the joints) follows the player's phase
    assert fast["sensor"] == pytest.approx(fast["phase"] % 1, abs=1e-6)
    page.evaluate("() => document.getElementById('speed').value = '0.25'")
    page.dispatch_event("#speed", "input")
    assert page.evaluate("window.step2vrmlPlayer.speed") == 0.25
    page.close()


def test_space_key_pauses_and_plays(browser):
    page = open_page(browser, "entries/nod/default.html")
    page.locator("h1").click()
    page.keyboard.press("Space")
    assert page.evaluate("window.step2vrmlPlayer.playing") is False
    phase, frames = page.evaluate("[window.step2vrmlPlayer.phase, window.step2vrmlPlayer.frames]")
    page.wait_for_function(f"window.step2vrmlPlayer.frames > {frames + 10}", timeout=LOAD_TIMEOUT_MS)
    assert page.evaluate("window.step2vrmlPlayer.phase") == phase  # ten frames later, still paused
    page.keyboard.press("Space")
    assert page.evaluate("window.step2vrmlPlayer.playing") is True
    page.close()


def test_playing_page_shows_the_avatar(browser):
    page = open_page(browser, "entries/walk/second.html")
    page.click("button[data-viewpoint$='Front_view']")
    frames = page.evaluate("window.step2vrmlPlayer.frames")
    page.wait_for_function(f"window.step2vrmlPlayer.frames > {frames + 5}", timeout=LOAD_TIMEOUT_MS)
    # The click starts a viewpoint transition: on a loaded machine the first frames may still show the
    # camera on its way (the floor filling the picture), so measure frame after frame until the framed
    # view shows (a wait_for_function on the coverage's Promise returned at once: a Promise is truthy).
    # Bounded by frames drawn, not by seconds: the transition lasts X3DOM's one second, which even at
    # 60 frames a second is far fewer than TRANSITION_FRAMES.
    for _ in range(TRANSITION_FRAMES // 2):
        if 0.03 < (share := page.evaluate(_JS_COVERAGE)) < 0.7:
            break
        frames = page.evaluate("window.step2vrmlPlayer.frames")
        page.wait_for_function(f"window.step2vrmlPlayer.frames > {frames + 2}", timeout=LOAD_TIMEOUT_MS)
    assert 0.03 < share < 0.7, f"the avatar covers {share:.1%} of the canvas"
    page.close()


def test_thumbnails_are_pngs_on_the_index(site):
    doc = html.parse(str(site / "index.html")).getroot()
    images = [img.get("src") for img in doc.iter("img")]
    assert sorted(images) == ["entries/nod/thumb.png", "entries/walk/thumb.png"]
    for src in images:
        assert (site / src).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_captions_show_as_text_in_their_window(browser):
    """say/speak captions appear under the player (an aria-live region) only while they last."""
    page = open_page(browser, "entries/nod/default.html")
    read = """(phase) => { const p = window.step2vrmlPlayer; p.pause(); p.seek(phase);
                           return document.getElementById("captions").textContent; }"""
    assert page.evaluate(read, 0.1) == "Yes."
    assert page.evaluate(read, 0.95) == ""
    assert page.get_attribute("#captions", "aria-live") == "polite"
    hidden = page.evaluate("""() => Array.from(document.querySelectorAll("[id$='_Caption1']"))
                                    .map(e => e.getAttribute("render"))""")
    assert hidden and all(h == "false" for h in hidden)  # the hard-to-read 3D text is hidden
    page.close()


def test_stills_from_the_one_studio_page_show_each_entry_posed(site, browser):
    """Stills taken by swapping scenes in one page: the thumbnail's size, the avatar drawn, each its own pose."""
    from step2vrml.gallery.thumbnails import THUMB_SIZE

    page = browser.new_page()
    page.goto(browser.base + "index.html")
    shares = {}
    for entry in ("nod", "walk"):
        width, height, shares[entry] = page.evaluate(_JS_PNG_COVERAGE, f"entries/{entry}/thumb.png")
        assert (width, height) == THUMB_SIZE
        assert 0.03 < shares[entry] < 0.7, f"{entry}: the avatar covers {shares[entry]:.1%} of its still"
    page.close()
    assert (site / "entries/nod/thumb.png").read_bytes() != (site / "entries/walk/thumb.png").read_bytes()

