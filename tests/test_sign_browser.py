"""A signed phrase's standalone X3DOM page in headless Chromium: the caption is the Greek words, one upright piece inside the player, steady across a loop."""

from __future__ import annotations


import pytest

import browserkit
from step2vrml.cli import main

pytestmark = pytest.mark.browser
PHRASE = "Καλημέρα φίλος ευχαριστώ"

# every frame the TimeSensor reports: its fraction and the caption the page shows then
_RECORD = """() => {
  window.__seen = [];
  const timer = document.querySelector("timesensor[id$='_Timer']");
  const line = document.getElementById("step2vrml-caption").firstElementChild;
  timer.addEventListener("outputchange", (e) => {
    if (e.fieldName === "fraction_changed")
      window.__seen.push([e.value, line.hidden ? "" : line.textContent]);
  });
}"""
_WRAPPED = """() => { const s = window.__seen || [];
  for (let i = 1; i < s.length; i++) if (s[i][0] < s[i - 1][0] - 0.5 && i + 5 < s.length) return true;
  return false; }"""
_SHAPE = """() => {
  const box = document.getElementById("step2vrml-caption"), line = box.firstElementChild;
  const r = line.getBoundingClientRect(), p = document.getElementById("step2vrml-player").getBoundingClientRect();
  const hidden3d = Array.from(document.querySelectorAll("transform[id]")).filter(e => /_Caption\\d+$/.test(e.id));
  return {lang: box.getAttribute("lang"), pieces: box.children.length, transform: getComputedStyle(line).transform,
          inside: r.left >= p.left && r.right <= p.right && r.top >= p.top && r.bottom <= p.bottom && r.width > 0,
          lines: Math.round(r.height / parseFloat(getComputedStyle(line).lineHeight)),
          hidden3d: hidden3d.length > 0 && hidden3d.every(e => e.getAttribute("render") === "false")};
}"""


@pytest.fixture(scope="module")
def stage():
    browserkit.require_browser()
    with browserkit.players_stage() as s:
        yield s


def test_the_x3dom_page_shows_the_greek_words_upright_in_one_piece_without_flashing(stage, tmp_path):
    out = tmp_path / "phrase.html"
    assert main(["sign", PHRASE, "-a", "default", "--speed", "3", "-o", str(out)]) == 0
    page = stage.open(stage.add(out))
    try:
        page.wait_for_function("() => document.querySelector(\"timesensor[id$='_Timer']\")"
                               " && document.querySelector(\"timesensor[id$='_Timer']\")._x3domNode",
                               timeout=browserkit.LOAD_TIMEOUT_MS)
        page.evaluate(_RECORD)
        page.wait_for_function(_WRAPPED, timeout=browserkit.LOAD_TIMEOUT_MS)  # past one loop's end
        seen = page.evaluate("() => window.__seen")
        windows = page.evaluate("() => JSON.parse(document.getElementById('step2vrml-caption').dataset.captions)")
        duration = float(page.evaluate("() => document.querySelector(\"timesensor[id$='_Timer']\")"
                                       ".getAttribute('cycleInterval')"))
        page.wait_for_function("() => !document.getElementById('step2vrml-caption').firstElementChild.hidden")
        shape = page.evaluate(_SHAPE)
        assert not stage.errors, browserkit.page_errors_json(stage.errors)
    finally:
        page.close()
    words = PHRASE.split()
    assert [w["text"] for w in windows] == words  # the words as written: no gloss, no certainty, no English
    assert windows[0]["start"] == 0 and windows[-1]["end"] == pytest.approx(duration, abs=1e-3)
    assert all(a["end"] == b["start"] for a, b in zip(windows, windows[1:]))  # no gap to blank in
    for fraction, text in seen:  # every frame, the loop's end and start too: the caption of that moment
        t = min(fraction, 0.999999) * duration
        want = next((w["text"] for w in windows if w["start"] <= t < w["end"]), windows[-1]["text"])
        assert text == want, (fraction, text)
    assert len({text for _, text in seen}) >= 2
    assert shape == {"lang": "el", "pieces": 1, "transform": "none", "inside": True, "lines": 1, "hidden3d": True}
