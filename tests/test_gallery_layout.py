"""The gallery on a phone and a desk, in headless Chromium over 127.0.0.1: no sideways scroll at 360, 390 and 1280 px, the controls in the first screen of a laptop, search by Greek or English word, speed kept across an avatar switch, frame steps, A-B repeat and the mirrored view."""

from __future__ import annotations

import textwrap

import pytest

from browserkit import LOAD_TIMEOUT_MS, chromium, missing_requirements, serve
from conftest import GALLERY
from step2vrml.gallery.build import build_site

pytestmark = pytest.mark.browser

MANIFEST = """
[[entry]]
title = "ΕΥΧΑΡΙΣΤΏ (thank you)"
greek = "ευχαριστώ"
english = "thank you"
handshape = "flat"
category = "signs"
script = "efcharisto.step"
certainty = "unverified"
description = "Flat hand from the chin forward."

[[entry]]
id = "walk"
title = "Walk"
category = "body"
script = "walk.step"
avatars = ["default", "second"]
description = "Walks."
"""
ENTRY = "entries/efcharisto/default.html"
READY = "window.step2vrmlPlayer && window.step2vrmlPlayer.ready && window.step2vrmlPlayer.frames > 3"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    reason = missing_requirements()
    if reason:
        pytest.fail(reason)
    src = tmp_path_factory.mktemp("src")
    (src / "manifest.toml").write_text(textwrap.dedent(MANIFEST), encoding="utf-8")
    (src / "efcharisto.step").write_text((GALLERY / "signs" / "efcharisto.step").read_text("utf-8"), "utf-8")
    (src / "walk.step").write_text((GALLERY / "body" / "walk.step").read_text("utf-8"), "utf-8")
    folder = tmp_path_factory.mktemp("site")
    assert not build_site(src, folder, thumbnails_on=False, progress=False).failed
    with serve(folder) as base:
        yield base


def _open(browser, url: str, player: bool):
    page = browser.new_page()
    page.goto(url)
    if player:
        page.wait_for_function(READY, timeout=LOAD_TIMEOUT_MS)
    return page


@pytest.mark.parametrize("width", [360, 390, 1280])
def test_nothing_scrolls_sideways(site, width):
    with chromium(width, 800) as browser:
        for rel, player in (("index.html", False), (ENTRY, True), ("entries/walk/second.html", True)):
            page = _open(browser, site + rel, player)
            scroll = page.evaluate("document.documentElement.scrollWidth")
            assert scroll <= width, f"{rel} at {width} px is {scroll} px wide"


def test_controls_are_in_the_first_screen_of_a_laptop(site):
    with chromium(1280, 768) as browser:
        page = _open(browser, site + ENTRY, True)
        boxes = page.evaluate("""() => Array.from(document.querySelectorAll(
            '#controls button, #controls input, #ab button, #viewpoints button, #mirror')).map(e => {
            const r = e.getBoundingClientRect(); return [e.id || e.textContent, r.top, r.bottom, r.right]; })""")
        assert len(boxes) >= 10
        outside = [b for b in boxes if b[1] < 0 or b[2] > 768 or b[3] > 1280]
        assert not outside, outside


@pytest.mark.parametrize("query", ["ευχαριστω", "ΕΥΧΑΡΙΣΤΩ", "ευχαριστώ", "thank", "flat"])
def test_search_finds_a_sign_by_greek_or_english(site, query):
    with chromium(900, 800) as browser:
        page = _open(browser, site + "index.html", False)
        page.fill("#search", query)
        assert page.is_visible('.card[data-entry="efcharisto"]')
        assert not page.is_visible('.card[data-entry="walk"]')
        page.fill("#search", "zzzz")
        assert page.is_visible("#no-results") and not page.is_visible('.card[data-entry="efcharisto"]')
        page.fill("#search", "")
        page.select_option("#category", "body")
        assert page.is_visible('.card[data-entry="walk"]') and not page.is_visible('.card[data-entry="efcharisto"]')


def test_speed_view_and_mirror_survive_an_avatar_switch(site):
    with chromium(1280, 900) as browser:
        page = _open(browser, site + "entries/walk/default.html", True)
        page.locator("h1").click()
        page.keyboard.press("]")
        page.keyboard.press("]")
        assert page.evaluate("window.step2vrmlPlayer.speed") == 1.5
        page.check("#mirror")
        page.locator("button.viewpoint").nth(1).click()
        view = page.evaluate("window.step2vrmlPlayer.view")
        page.click("#avatars a")
        page.wait_for_url("**/second.html*")
        page.wait_for_function(READY, timeout=LOAD_TIMEOUT_MS)
        assert page.evaluate("window.step2vrmlPlayer.speed") == 1.5
        assert page.input_value("#speed") == "1.5"
        assert page.evaluate("window.step2vrmlPlayer.view") == view
        assert page.is_checked("#mirror")
        assert "mirrored" in page.get_attribute("#step2vrml-player", "class")


def test_frame_step_moves_the_clip_by_one_frame(site):
    with chromium(900, 900) as browser:
        page = _open(browser, site + ENTRY, True)
        page.evaluate("window.step2vrmlPlayer.pause(); window.step2vrmlPlayer.seek(0.25)")
        before = page.evaluate("window.step2vrmlPlayer.fraction() * window.step2vrmlPlayer.duration")
        page.locator("h1").click()
        page.keyboard.press("ArrowRight")
        after = page.evaluate("window.step2vrmlPlayer.fraction() * window.step2vrmlPlayer.duration")
        assert after - before == pytest.approx(1 / 30, abs=1e-6)
        page.click("#frame-back")
        page.click("#frame-back")
        back = page.evaluate("window.step2vrmlPlayer.fraction() * window.step2vrmlPlayer.duration")
        assert before - back == pytest.approx(1 / 30, abs=1e-6)
        assert not page.evaluate("window.step2vrmlPlayer.playing")


def test_a_b_repeat_keeps_the_clip_inside_the_part(site):
    with chromium(900, 900) as browser:
        page = _open(browser, site + ENTRY, True)
        page.evaluate("""() => { const p = window.step2vrmlPlayer;
            p.seek(0); p.setA(0.5); p.setB(1.0); p.play(); window.__seen = [];
            const watch = () => { window.__seen.push(p.fraction() * p.duration);
                                  if (window.__seen.length < 24) requestAnimationFrame(watch); };
            requestAnimationFrame(watch); }""")
        page.wait_for_function("window.__seen.length >= 24", timeout=LOAD_TIMEOUT_MS)
        seen = page.evaluate("window.__seen.slice(2)")
        assert all(0.5 - 1e-6 <= s <= 1.0 + 1e-6 for s in seen), (min(seen), max(seen))
        assert "0.50" in page.text_content("#ab-state")
