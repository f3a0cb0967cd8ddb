"""The studio's inputs and stale state: uploads, URLs (--allow-url), notation, the through-the-body warning, over HTTP and in headless Chromium."""

from __future__ import annotations

import json
import re

import pytest

from browserkit import LOAD_TIMEOUT_MS, chromium, missing_requirements
from conftest import MODELS
from step2vrml.author.inputs import MAX_AVATAR_BYTES
from step2vrml.author.server import running
from step2vrml.httpserve import serve_folder
from test_author import compile_, press, request, set_value

BROKEN = b"#VRML V2.0 utf8\nTransform { children [\n"
NOTATION = "hamflathand hamextfingeru hampalml hamshoulders hammoveo"  # hand-written: a flat hand moving out


@pytest.fixture(scope="module")
def server():
    with running() as srv:
        yield srv


def test_upload_valid_and_malformed(server):
    _, ok = request(server, "POST", "/api/upload", {"name": "mine.wrl", "text": (MODELS / "loa1.wrl").read_text()})
    assert ok["ok"] and len(ok["joints"]) == 17 and ok["key"].startswith(str(server.uploads))
    assert compile_(server, "turn(h, r_shoulder, front, fast).", avatar=ok["key"])["ok"]
    _, bad = request(server, "POST", "/api/upload", {"name": "broken.wrl", "text": BROKEN.decode()})
    assert not bad["ok"] and re.match(r"broken\.wrl:2:\d+: error: ", bad["diagnostics"][0]["text"])
    assert str(server.uploads) not in json.dumps(bad)  # the temp path is not shown


@pytest.mark.parametrize("payload, words", [
    ({"name": "a.txt", "text": "x"}, "not an avatar file"),
    ({"name": "big.wrl", "text": "#" * (MAX_AVATAR_BYTES + 1)}, "at most"),
    ({"name": 3}, "needs 'name'"),
])
def test_upload_refusals(server, payload, words):
    _, out = request(server, "POST", "/api/upload", payload)
    assert not out["ok"] and words in out["diagnostics"][0]["message"]


def test_url_is_off_by_default_and_fetches_when_allowed(server, tmp_path):
    _, off = request(server, "POST", "/api/avatar-url", {"url": "http://127.0.0.1:1/a.wrl"})
    assert not off["ok"] and "--allow-url" in off["diagnostics"][0]["hint"]
    (tmp_path / "loa1.wrl").write_bytes((MODELS / "loa1.wrl").read_bytes())
    (tmp_path / "broken.wrl").write_bytes(BROKEN)
    with serve_folder(tmp_path) as base, running(allow_url=True) as srv:
        _, ok = request(srv, "POST", "/api/avatar-url", {"url": base + "loa1.wrl"})
        assert ok["ok"] and len(ok["joints"]) == 17
        _, bad = request(srv, "POST", "/api/avatar-url", {"url": base + "broken.wrl"})
        assert not bad["ok"] and "broken.wrl:2:" in bad["diagnostics"][0]["text"]
        for url, words in (("file:///etc/passwd", "not an http"), (base + "none.wrl", "cannot fetch")):
            _, out = request(srv, "POST", "/api/avatar-url", {"url": url})
            assert not out["ok"] and words in out["diagnostics"][0]["message"]


def test_notation_gives_step_and_located_errors(server):
    _, out = request(server, "POST", "/api/notation", {"text": NOTATION, "avatar": "default"})
    assert out["ok"] and out["kind"] == "hamnosys" and "seq([" in out["script"]
    assert compile_(server, out["script"])["ok"]
    _, bad = request(server, "POST", "/api/notation", {"text": "hamflathand hamnothing", "avatar": "default"})
    assert not bad["ok"] and bad["diagnostics"][0]["text"].startswith("notation:1:13: error: ")


@pytest.mark.parametrize("script, parts", [
    ("turn(h, r_shoulder, left, fast).", {"right forearm", "right hand"}),
    ("turn(h, l_shoulder, right, fast).", {"left forearm", "left hand"}),
    ("turn(h, r_shoulder, front, fast).", set()),
    ("turn(h, r_shoulder, right, fast), turn(h, l_elbow, rotation(1, 0, 0, -1), fast).", set()),
])
def test_through_the_body_warning(server, script, parts):
    out = compile_(server, script)
    assert out["ok"]
    found = {m.group(1) for w in out["warnings"] if (m := re.search(r"the (\w+ \w+) passes through the torso", w["text"]))}
    assert found == parts


def test_examples_are_grouped_by_manifest_category(server):
    _, out = request(server, "GET", "/api/examples")
    headings = list(dict.fromkeys(e["heading"] for e in out["examples"]))
    assert headings[:2] == ["Body movements", "The thesis's worked examples"] and "Fingerspelling" in headings


# ------------------------------------------------------------ in Chromium

_READY = "window.step2vrmlAuthor && window.step2vrmlAuthor.ready && window.step2vrmlAuthor.player.frames > 3"
_WIDE = "document.documentElement.scrollWidth <= window.innerWidth"


@pytest.fixture(scope="module")
def browser():
    if missing_requirements():
        pytest.skip(missing_requirements())
    with chromium(1280, 900) as b:
        yield b


@pytest.fixture(scope="module")
def page(server, browser):
    p = browser.new_page()
    p.goto(server.url + "?size=200x240")
    p.wait_for_function(_READY, timeout=LOAD_TIMEOUT_MS)
    yield p
    p.close()


@pytest.mark.browser
@pytest.mark.parametrize("width", [360, 390, 1280])
def test_no_horizontal_scroll(server, browser, width):
    p = browser.new_page()
    p.set_viewport_size({"width": width, "height": 900})
    p.goto(server.url)
    p.wait_for_function("document.querySelectorAll('#examples optgroup').length > 3 && "
                        "document.getElementById('author-x3d')", timeout=LOAD_TIMEOUT_MS)  # the stage at its size
    assert p.evaluate(_WIDE), p.evaluate("[document.documentElement.scrollWidth, window.innerWidth]")
    _test(p, "turn(h, l_shoulder front, fast).")
    top, bottom = p.evaluate("(() => { const r = document.getElementById('diagnostics').getBoundingClientRect();"
                             " return [r.top, r.bottom]; })()")
    assert 0 <= top < 900 - 40 and bottom > top  # the error is on the screen, not below the fold
    assert "script.step:1:20: error:" in p.inner_text("#diagnostics") and p.evaluate(_WIDE)
    p.close()


def _test(page, script: str) -> None:
    set_value(page, "#script", script)
    press(page, "#test")
    page.wait_for_function("!document.getElementById('test').disabled && "
                           "!document.getElementById('diagnostics').hidden", timeout=LOAD_TIMEOUT_MS)


@pytest.mark.browser
def test_failed_test_stops_the_clip_and_the_downloads(page):
    version = page.evaluate("window.step2vrmlAuthor.sceneVersion")
    _test(page, "turn(h, r_shoulder, left, fast).")
    page.wait_for_function(f"window.step2vrmlAuthor.sceneVersion > {version} && window.step2vrmlAuthor.ready "
                           "&& window.step2vrmlAuthor.player.playing", timeout=LOAD_TIMEOUT_MS)
    assert "right forearm passes through the torso" in page.inner_text("#diagnostics")
    assert page.is_enabled("#download-wrl")
    press(page, "#stop")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('Stopped')", timeout=30_000)
    press(page, "#replay")
    _test(page, "turn(h, r_shoulder, left, fast)\nturn(h, r_elbow, front, fast).")
    text = page.inner_text("#diagnostics")
    assert re.search(r"script\.step:1:32: error: expected ','", text)  # the line that needs the comma
    assert page.evaluate("window.step2vrmlAuthor.player.timer === null && !window.step2vrmlAuthor.player.playing")
    assert not page.is_enabled("#download-wrl") and not page.is_enabled("#download-x3d")
    assert not page.is_enabled("#replay") and page.inner_text("#clock") == ""
    box = page.evaluate("document.getElementById('diagnostics').getBoundingClientRect().top")
    assert box < 900  # the errors are in the first screen


@pytest.mark.browser
def test_upload_plays_and_clears_the_old_state(page):
    _test(page, "turn(h, r_shoulder, left_, fast).")  # an error the next avatar must not keep
    version = page.evaluate("window.step2vrmlAuthor.sceneVersion")
    page.set_input_files("#avatar-file", files=[{"name": "mine.wrl", "mimeType": "model/vrml",
                                                 "buffer": (MODELS / "loa1.wrl").read_bytes()}])
    page.wait_for_function(f"window.step2vrmlAuthor.sceneVersion > {version} && window.step2vrmlAuthor.ready",
                           timeout=LOAD_TIMEOUT_MS)
    assert page.evaluate("document.getElementById('avatar').selectedOptions[0].textContent") == "mine.wrl"
    assert page.is_hidden("#diagnostics") and page.inner_text("#clock") == ""
    assert page.locator("#joint option").count() == 17
    version = page.evaluate("window.step2vrmlAuthor.sceneVersion")
    _test(page, "turn(h, r_shoulder, front, fast).")
    page.wait_for_function(f"window.step2vrmlAuthor.sceneVersion > {version} && window.step2vrmlAuthor.player.phase > 0",
                           timeout=LOAD_TIMEOUT_MS)
    page.set_input_files("#avatar-file", files=[{"name": "broken.wrl", "mimeType": "model/vrml", "buffer": BROKEN}])
    page.wait_for_function("!document.getElementById('avatar-diagnostics').hidden", timeout=30_000)
    assert re.search(r"broken\.wrl:2:\d+: error:", page.inner_text("#avatar-diagnostics"))
    assert page.evaluate("document.getElementById('avatar').selectedOptions[0].textContent") == "mine.wrl"
    set_value(page, "#avatar", "default")
    page.wait_for_function("window.step2vrmlAuthor.avatar === 'default' && window.step2vrmlAuthor.ready", timeout=LOAD_TIMEOUT_MS)


@pytest.mark.browser
def test_notation_box_shows_step(page):
    set_value(page, "#notation", NOTATION)
    press(page, "#notation-go")
    page.wait_for_function("document.getElementById('script').value.includes('seq([')", timeout=30_000)
    assert "HamNoSys" in page.inner_text("#diagnostics")
