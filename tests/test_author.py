"""The authoring page: its JSON API over real HTTP (a server on an ephemeral port in a thread), the command's options, and the page in headless Chromium."""

from __future__ import annotations

import http.client
import json
import math
import os
import re
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import quote

import pytest

from browserkit import LOAD_TIMEOUT_MS, chromium, missing_requirements
from conftest import CORPUS, MODELS
from step2vrml.author import api
from step2vrml.author.avatars import BODY_JOINTS, FINGER_JOINTS
from step2vrml.author.server import MAX_BODY, running
from step2vrml.motion.directions import BASE_DIRECTIONS


HOSTILE = Path(__file__).parent / "cases" / "hostile"


@pytest.fixture(scope="module")
def server():
    with running(folders=[CORPUS, HOSTILE]) as srv:
        yield srv


def request(server, method: str, path: str, body=None, headers=None):
    """(status, decoded JSON or raw bytes) of one request to the test server."""
    host, port = server.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=60)
    data = body if isinstance(body, (bytes, type(None))) else json.dumps(body).encode()
    hdrs = {"Content-Type": "application/json"} if data is not None else {}
    hdrs.update(headers or {})
    try:
        conn.request(method, path, body=data, headers=hdrs)
        resp = conn.getresponse()
        raw = resp.read()
        kind = resp.getheader("Content-Type") or ""
        return resp.status, (json.loads(raw) if kind.startswith("application/json") else raw)
    finally:
        conn.close()


def compile_(server, script: str, avatar: str = "default", fmt: str = "x3dom") -> dict:
    status, out = request(server, "POST", "/api/compile", {"script": script, "avatar": avatar, "format": fmt})
    assert status == 200
    return out


# ------------------------------------------------------------ static routes


@pytest.mark.parametrize("path, kind, needle", [
    ("/", "text/html", b'id="script"'),
    ("/static/author.js", "text/javascript", b"step2vrmlAuthor"),
    ("/static/author.css", "text/css", b".editor"),
    ("/x3dom/x3dom.js", "text/javascript", b"x3dom"),
])
def test_page_and_static_files(server, path, kind, needle):
    host, port = server.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=30)
    conn.request("GET", path)
    resp = conn.getresponse()
    body = resp.read()
    assert resp.status == 200 and resp.getheader("Content-Type").startswith(kind)
    assert needle in body


def test_page_lists_shipped_avatars_directions_and_speeds(server):
    _, page = request(server, "GET", "/")
    text = page.decode()
    for name in ("default", "second", "loa1"):
        assert f'<option value="{name}"' in text
    for d in BASE_DIRECTIONS + ("left_front2", "front_down2"):
        assert f'<option value="{d}">' in text
    for s in ("fast", "very_fast", "slow", "very_slow", "seconds"):
        assert f'<option value="{s}">' in text


@pytest.mark.parametrize("method, path, status", [
    ("GET", "/static/../author/api.py", 404),
    ("GET", "/static/nothing.js", 404),
    ("GET", "/nowhere", 404),
    ("GET", "/api/compile", 405),
    ("POST", "/api/avatar", 405),
])
def test_bad_routes_answer_json_errors(server, method, path, status):
    code, out = request(server, method, path, body=b"{}" if method == "POST" else None)
    assert code == status and out["ok"] is False and out["diagnostics"][0]["message"]


def test_post_without_a_length_is_refused(server):
    host, port = server.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=30)
    conn.putrequest("POST", "/api/compile")
    conn.putheader("Content-Type", "application/json")
    conn.putheader("Content-Length", "-5")
    conn.endheaders()
    resp = conn.getresponse()
    assert resp.status == 411 and not json.loads(resp.read())["ok"]
    conn.close()


def test_foreign_host_header_is_refused(server):
    code, out = request(server, "GET", "/api/examples", headers={"Host": "attacker.example:80"})
    assert code == 403 and not out["ok"]


@pytest.mark.parametrize("body, headers, status", [
    (b"script=1", {"Content-Type": "application/x-www-form-urlencoded"}, 415),
    (b"{not json", None, 400),
    (b"[1, 2]", None, 400),
    (b"x" * (MAX_BODY + 1), None, 413),
])
def test_bad_post_bodies(server, body, headers, status):
    code, out = request(server, "POST", "/api/compile", body=body, headers=headers)
    assert code == status and not out["ok"]


# ------------------------------------------------------------ /api/avatar


@pytest.mark.parametrize("name, joints, fingers", [("default", 79, 30), ("second", None, 30), ("loa1", 16, 0)])
def test_avatar_joint_menu_order(server, name, joints, fingers):
    code, out = request(server, "GET", f"/api/avatar?name={name}")
    assert code == 200 and out["ok"], out
    menu = [j["menu"] for j in out["joints"]]
    names = [j["name"] for j in out["joints"]]
    assert menu == sorted(menu, key=["body", "finger", "other"].index)  # body, then fingers, then the rest
    assert [n for n, m in zip(names, menu) if m == "body"] == list(BODY_JOINTS)
    assert [n for n, m in zip(names, menu) if m == "finger"] == list(FINGER_JOINTS)[:fingers]
    assert sum(m == "finger" for m in menu) == fingers
    if joints == 16:
        assert names[-1] == "HumanoidRoot" and len(names) == 17
    for j in out["joints"]:
        assert f"DEF='{j['def']}'" in out["fragment"]
    assert [v["description"] for v in out["viewpoints"]] == [
        "Front_view", "Side_view", "Top_view", "Inclined_view", "Best_view"]


def test_avatar_reset_groups(server):
    _, out = request(server, "GET", "/api/avatar?name=default")
    reset = {j["name"]: j["reset"] for j in out["joints"]}
    assert reset["l_shoulder"] == reset["HumanoidRoot"] == reset["skullbase"] == "body"
    assert reset["r_index0"] == reset["l_thumb3"] == "finger"
    assert reset["temporomandibular"] == reset["l_eyelid_joint"] == "face"


@pytest.mark.parametrize("path", [p for p in [CORPUS / "nancy" / "nancy.wrl", *sorted((CORPUS / "hier2x3d").glob("*.x3d"))[:1]]
                                  if p.is_file()], ids=lambda p: p.name)
def test_avatar_by_server_path(server, path):
    code, out = request(server, "GET", "/api/avatar?name=" + quote(str(path)))
    assert code == 200 and out["ok"], out
    assert out["joints"] and out["joints"][0]["menu"] == "body" and "<Scene>" in out["fragment"]


@pytest.mark.parametrize("name, expect", [
    ("/no/such/avatar.wrl", "no/such/avatar.wrl"),
    ("defualt", "did you mean 'default'"),
    (str(MODELS / "README.md"), "error:"),
])
def test_bad_avatar_gives_compiler_style_errors(server, name, expect):
    code, out = request(server, "GET", "/api/avatar?name=" + quote(name))
    assert code == 200 and out["ok"] is False
    text = "\n".join(d["text"] for d in out["diagnostics"])
    assert expect in text and "error:" in text and "Traceback" not in text


# ------------------------------------------------------------ /api/direction


def _rotate(axis_angle, v):
    """Rodrigues: v turned by (x, y, z, angle)."""
    x, y, z, a = axis_angle
    k = (x, y, z)
    dot = sum(ki * vi for ki, vi in zip(k, v))
    cross = (k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0])
    return [v[i] * math.cos(a) + cross[i] * math.sin(a) + k[i] * dot * (1 - math.cos(a)) for i in range(3)]


@pytest.mark.parametrize("joint, name, target", [
    ("l_shoulder", "front", (0, 0, 1)), ("r_shoulder", "right", (-1, 0, 0)),
    ("l_elbow", "up", (0, 1, 0)), ("skullbase", "left_front", (math.sqrt(0.5), 0, math.sqrt(0.5))),
])
def test_direction_points_the_segment(server, joint, name, target):
    from step2vrml.avatar.loader import load_avatar
    from step2vrml.motion.kinematics import rest_direction

    code, out = request(server, "GET", f"/api/direction?avatar=default&joint={joint}&direction={name}")
    assert code == 200 and out["ok"], out
    rest, _ = rest_direction(load_avatar("default")[1][0], joint)
    turned = _rotate(out["rotation"], list(rest))
    assert all(abs(a - b) < 1e-4 for a, b in zip(turned, target)), (turned, target)


@pytest.mark.parametrize("query, expect", [
    ("joint=l_sholder&direction=front", "did you mean 'l_shoulder'"),
    ("joint=l_shoulder&direction=frnt", "did you mean 'front'"),
    ("joint=l_shoulder&direction=front&current=1,2", "four numbers"),
])
def test_direction_errors(server, query, expect):
    _, out = request(server, "GET", "/api/direction?avatar=default&" + query)
    assert not out["ok"] and expect in out["diagnostics"][0]["text"]


# ------------------------------------------------------------ /api/compile


def test_compile_returns_a_playable_fragment(server):
    out = compile_(server, "% raise the arm\nturn(h, l_shoulder, front, fast),\nturn(h, l_elbow, rotation(1, 0, 0, 0.6), slow).")
    assert out["ok"], out
    assert out["duration"] == pytest.approx(4.0) and out["tracks"] == 2
    assert out["timer"] == "step2vrml_script_Timer" and f"id='{out['timer']}'" in out["fragment"]
    assert "OrientationInterpolator" in out["fragment"] and out["compile_ms"] > 0


@pytest.mark.parametrize("fmt, head", [("wrl", "#VRML V2.0 utf8"), ("x3d", "<?xml"), ("x3dv", "#X3D V")])
def test_compile_downloads(server, fmt, head):
    out = compile_(server, "turn(h, r_shoulder, right_up, slow).", fmt=fmt)
    assert out["ok"] and out["file"].startswith(head) and out["filename"] == f"script.{fmt}"


def test_compiles_go_to_spares_that_hold_the_avatar_and_a_killed_one_is_skipped(server):
    from test_spares import wait_dead

    pool = server.avatars.spares
    script = "turn(h, r_shoulder, right_up, slow)."
    first = compile_(server, script, fmt="wrl")
    calls = pool.calls
    killed = pool.pids()
    for pid in killed:
        os.kill(pid, signal.SIGKILL)
    for pid in killed:
        wait_dead(pid)
    again = [compile_(server, script, fmt="wrl") for _ in range(pool.count + 1)]
    assert all(out["file"] == first["file"] for out in again) and pool.calls == calls + pool.count + 1


# (script, line, column, words in the message): syntax, checker and evaluator errors, runaway scripts
BAD_SCRIPTS = [
    ("turn(h, l_shoulder front, fast).", 1, 20, "expected"),
    ("turn(h, l_shoulder, front, fast)\nturn(h, l_elbow, up, fast).", 1, 33, "','"),  # where the ',' goes
    ("turn(h, l_sholder, front, fast).", 1, 9, "did you mean 'l_shoulder'"),
    ("turn(h, l_shoulder, frnt, fast).", 1, 21, "front"),
    ("% comment\nwave(h, 3, 4, 5).", 2, 1, "wave"),
    ("repeat(turn(h, l_elbow, front, fast), 100000).", 1, 1, "limit"),
    ("script(f(H), A) :- A = seq([f(H)]).\nf(h).", 1, None, "deeper"),
    ("do((between(1, 100000000, X), X < 0)).", 1, None, "Limits.max_steps"),  # at between or <: the step that trips
    ("wait(100000).", 1, 1, "600 s"),
]


@pytest.mark.parametrize("script, line, column, words", BAD_SCRIPTS)
def test_compile_errors_carry_line_and_column(server, script, line, column, words):
    out = compile_(server, script)
    assert out["ok"] is False
    first = out["diagnostics"][0]
    assert first["in_script"] and first["line"] == line and (column is None or first["column"] == column), first
    assert first["text"].startswith(f"script.step:{line}:") and "^" in first["text"]
    assert words in first["text"]


def test_compile_runaway_recursion_is_bounded(server):
    out = compile_(server, "loop(X) :- loop(X).\nscript(go(H), A) :- loop(1), A = wait(1).\ngo(h).")
    assert out["ok"] is False
    first = out["diagnostics"][0]
    assert first["in_script"] and first["line"] == 1 and first["text"].startswith("script.step:1:")
    assert "recursion deeper than" in first["text"] and "Limits.max_depth" in first["text"]


@pytest.mark.parametrize("payload", [{"avatar": "default"}, {"script": 3}, {"script": "wait(1).", "format": "gif"}])
def test_compile_bad_requests(server, payload):
    _, out = request(server, "POST", "/api/compile", payload)
    assert out["ok"] is False and "script" in out["diagnostics"][0]["message"]


def test_compile_warnings_are_reported(server):
    out = compile_(server, "turn(h, l_index1, down, fast).", avatar="loa1")
    assert out["ok"], out
    assert any("l_index1" in w["text"] for w in out["warnings"])


# ------------------------------------------------------------ /api/examples


def test_examples_list_every_gallery_script(server):
    from step2vrml.resources import data_dir

    _, out = request(server, "GET", "/api/examples")
    paths = [e["path"] for e in out["examples"]]
    assert sorted(paths) == sorted(p.relative_to(data_dir("gallery")).as_posix()
                                   for p in data_dir("gallery").rglob("*.step"))
    cats = {e["category"] for e in out["examples"]}
    assert {"body", "thesis", "signs", "handshapes", "fingerspelling"} <= cats  # the manifest's categories
    walk = next(e for e in out["examples"] if e["path"] == "body/walk.step")
    assert walk["title"] == "Walk"


@pytest.mark.parametrize("path", ["body/walk.step", "handshapes/flat.step", "signs/geia.step", "alphabet/alpha.step",
                                  "thesis/look_at_ball.step"])
def test_examples_load_and_compile(server, path):
    _, ex = request(server, "GET", "/api/example?path=" + quote(path))
    assert ex["ok"] and ex["text"].strip()
    out = compile_(server, ex["text"])
    assert out["ok"], [d["text"] for d in out.get("diagnostics", [])]
    assert out["duration"] > 0


@pytest.mark.parametrize("path", ["../pyproject.toml", "/etc/passwd", "body/nothing.step"])
def test_examples_refuse_other_files(server, path):
    _, out = request(server, "GET", "/api/example?path=" + quote(path))
    assert out["ok"] is False and "no example" in out["diagnostics"][0]["message"]


def test_direction_menu_is_base_then_canonical_interpolations():
    names = api.direction_names()
    assert names["base"] == list(BASE_DIRECTIONS) and len(names["base"]) == 26
    assert all(n.endswith("2") for n in names["interpolated"]) and "left_front2" in names["interpolated"]
    assert not set(names["base"]) & set(names["interpolated"])


# ------------------------------------------------------------ the command


def _cli(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "step2vrml", "author", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("args, expect", [
    (["-a", "defualt", "--port", "0"], "did you mean 'default'"),
    (["--port", "70000"], "--port 70000"),
    (["--x3dom", "/nonexistent", "--port", "0"], "--x3dom '/nonexistent'"),
])
def test_command_bad_options_exit_2(args, expect):
    out = _cli(*args)
    assert out.returncode == 2 and expect in out.stderr and "Traceback" not in out.stderr


def test_command_refuses_a_port_in_use(server):
    out = _cli("--port", str(server.server_address[1]))
    assert out.returncode == 2 and "cannot listen on 127.0.0.1" in out.stderr


def test_command_serves_until_interrupted():
    proc = subprocess.Popen([sys.executable, "-m", "step2vrml", "author", "--port", "0", "-a", "loa1"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    try:
        seen = []
        for line in proc.stderr:  # warnings (X3DOM missing, ...) may come before the banner
            seen.append(line)
            url = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
            if url:
                break
        assert url, seen
        conn = http.client.HTTPConnection("127.0.0.1", int(url.group(1)), timeout=30)
        conn.request("GET", "/api/avatar")
        reply = json.loads(conn.getresponse().read())
        conn.close()
        assert reply["ok"] and reply["key"] == "loa1"  # -a sets the page's starting avatar
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0
        assert "stopped" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_compiles_from_several_threads_do_not_mix(server):
    scripts = [f"wait({n})." for n in (1, 2, 3, 4)]
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda s: compile_(server, s), scripts))
    assert [r["duration"] for r in results] == [1, 2, 3, 4]


def test_command_help_lists_the_options():
    out = _cli("-h")
    assert out.returncode == 0
    for opt in ("--port", "--host", "--open-browser", "--no-open-browser", "-a"):
        assert opt in out.stdout


# ------------------------------------------------------------ the page in Chromium

_JS_ROTATION = """(def) => {
  const el = document.getElementById(def);
  const r = el && el._x3domNode ? el._x3domNode._vf.rotation : null;
  if (!r) return null;
  const aa = r.toAxisAngle();
  return [aa[0].x, aa[0].y, aa[0].z, aa[1]];
}"""
_READY = "window.step2vrmlAuthor && window.step2vrmlAuthor.ready && window.step2vrmlAuthor.player.frames > 3"


_JS_SET = """([sel, value]) => {
  const el = document.querySelector(sel);
  el.value = value;
  el.dispatchEvent(new Event(el.tagName === "SELECT" ? "change" : "input", {bubbles: true}));
  return el.value;
}"""


def set_value(page, selector: str, value: str) -> None:
    """Set a field and fire the event the page listens to (no actionability waits: frames are slow here)."""
    assert page.evaluate(_JS_SET, [selector, value]) == value, (selector, value)


def press(page, selector: str) -> None:
    """Click a button through its DOM event (the handlers are the real ones; Playwright's stability waits cost seconds)."""
    page.locator(selector).dispatch_event("click")


def _angle(r) -> float:
    return 0.0 if r is None else abs(r[3])


@pytest.fixture(scope="module")
def page(server):
    if missing_requirements():
        pytest.skip(missing_requirements())
    with chromium(1100, 900) as browser:
        p = browser.new_page()
        p.goto(server.url + "?size=200x240")  # a small canvas: software WebGL draws it fast
        p.wait_for_function(_READY, timeout=LOAD_TIMEOUT_MS)
        p.errors = browser.errors
        yield p


def _wait_scene(page, version: int) -> None:
    page.wait_for_function(f"window.step2vrmlAuthor.sceneVersion > {version} && window.step2vrmlAuthor.ready",
                           timeout=LOAD_TIMEOUT_MS)


@pytest.mark.browser
def test_page_apply_direction_turns_the_joint(page):
    assert _angle(page.evaluate(_JS_ROTATION, "hanim_l_shoulder")) == 0.0
    set_value(page, "#joint", "l_shoulder")
    set_value(page, "#direction", "front")
    page.click("#apply")  # once through Playwright's real mouse click
    page.wait_for_function(f"({_JS_ROTATION})('hanim_l_shoulder')[3] > 1", timeout=30_000)
    r = page.evaluate(_JS_ROTATION, "hanim_l_shoulder")
    assert abs(r[0]) > 0.99 and 1.5 < r[3] < 1.8  # about X, a little over a quarter turn
    assert page.input_value("#script") == ""


@pytest.mark.browser
def test_page_angle_buttons_step_and_apply(page):
    set_value(page, "#joint", "r_elbow")
    for sel, value in (("#axis-x", "0"), ("#axis-y", "0"), ("#axis-z", "1"), ("#angle", "0.4")):
        set_value(page, sel, value)
    press(page, "#angle-plus")
    page.wait_for_function(f"Math.abs(({_JS_ROTATION})('hanim_r_elbow')[3] - 0.6) < 1e-3", timeout=30_000)
    press(page, "#angle-minus")
    press(page, "#angle-minus")
    page.wait_for_function(f"Math.abs(({_JS_ROTATION})('hanim_r_elbow')[3] - 0.2) < 1e-3", timeout=30_000)
    assert page.input_value("#angle") == "0.2"


@pytest.mark.browser
def test_page_pose_reset_keeps_fingers(page):
    set_value(page, "#joint", "l_index2")
    for sel, value in (("#axis-x", "1"), ("#axis-y", "0"), ("#axis-z", "0"), ("#angle", "1")):
        set_value(page, sel, value)
    press(page, "#apply")
    page.wait_for_function(f"({_JS_ROTATION})('hanim_l_index2')[3] > 0.9", timeout=30_000)
    press(page, "#pose-reset")
    page.wait_for_function(f"({_JS_ROTATION})('hanim_l_shoulder')[3] < 1e-6", timeout=30_000)
    assert _angle(page.evaluate(_JS_ROTATION, "hanim_l_index2")) > 0.9
    press(page, "#finger-reset")
    page.wait_for_function(f"({_JS_ROTATION})('hanim_l_index2')[3] < 1e-6", timeout=30_000)


@pytest.mark.browser
def test_page_add_to_script_and_test_plays(page):
    press(page, "#clear")
    set_value(page, "#joint", "l_shoulder")
    set_value(page, "#direction", "front")
    set_value(page, "#speed", "slow")
    press(page, "#add")
    set_value(page, "#joint", "l_elbow")
    for sel, value in (("#axis-x", "1"), ("#axis-y", "0"), ("#axis-z", "0"), ("#angle", "0.6")):
        set_value(page, sel, value)
    set_value(page, "#speed", "fast")
    press(page, "#add")
    assert page.input_value("#script") == ("turn(h, l_shoulder, front, slow),\n"
                                           "turn(h, l_elbow, rotation(1, 0, 0, 0.6), fast).")
    version = page.evaluate("window.step2vrmlAuthor.sceneVersion")
    press(page, "#test")
    _wait_scene(page, version)
    page.wait_for_function("window.step2vrmlAuthor.player.playing && window.step2vrmlAuthor.player.phase > 0.05",
                           timeout=LOAD_TIMEOUT_MS)
    first = page.evaluate(_JS_ROTATION, "hanim_l_shoulder")
    assert first is not None
    page.wait_for_function(f"JSON.stringify(({_JS_ROTATION})('hanim_l_shoulder')) !== {json.dumps(json.dumps(first))}",
                           timeout=LOAD_TIMEOUT_MS)  # the animation plays
    assert "Compiled in" in page.inner_text("#diagnostics")
    assert page.is_enabled("#download-wrl") and page.is_enabled("#download-x3d")
    press(page, "#stop")
    page.wait_for_function("!window.step2vrmlAuthor.player.playing", timeout=LOAD_TIMEOUT_MS)
    frames = page.evaluate("window.step2vrmlAuthor.player.frames")
    page.wait_for_function(f"window.step2vrmlAuthor.player.frames > {frames + 2}", timeout=LOAD_TIMEOUT_MS)
    held = page.evaluate(_JS_ROTATION, "hanim_l_shoulder")  # the pose once the stopped clock reached X3DOM
    frames = page.evaluate("window.step2vrmlAuthor.player.frames")
    page.wait_for_function(f"window.step2vrmlAuthor.player.frames > {frames + 10}", timeout=LOAD_TIMEOUT_MS)
    assert page.evaluate(_JS_ROTATION, "hanim_l_shoulder") == held
    press(page, "#replay")
    assert page.evaluate("window.step2vrmlAuthor.player.playing")
    for button, head in (("#download-wrl", b"#VRML V2.0 utf8"), ("#download-x3d", b"<?xml")):
        with page.expect_download(timeout=30_000) as info:
            press(page, button)
        download = info.value
        assert download.suggested_filename == "script." + button.rsplit("-", 1)[1]
        data = open(download.path(), "rb").read()
        assert data.startswith(head) and b"l_elbow" in data


@pytest.mark.browser
def test_page_syntax_error_is_shown_and_the_page_keeps_working(page):
    set_value(page, "#script", "turn(h, l_shoulder front, fast).")
    version = page.evaluate("window.step2vrmlAuthor.sceneVersion")
    press(page, "#test")
    page.wait_for_function("!document.getElementById('diagnostics').hidden && "
                           "document.getElementById('diagnostics').textContent.includes('error')", timeout=30_000)
    text = page.inner_text("#diagnostics")
    assert re.search(r"script\.step:1:20: error: ", text) and "^" in text
    assert page.locator("#backdrop mark").count() == 1  # the offending line is highlighted
    assert page.evaluate("window.step2vrmlAuthor.sceneVersion") == version  # the avatar was kept
    set_value(page, "#script", "turn(h, r_shoulder, right_up, fast).")
    press(page, "#test")
    _wait_scene(page, version)
    assert "Compiled in" in page.inner_text("#diagnostics")
    assert page.locator("#backdrop mark").count() == 0
    assert not [e for e in page.errors if "pageerror" in e], page.errors


@pytest.mark.browser
def test_page_examples_avatars_and_viewpoints(page):
    page.wait_for_function("document.querySelectorAll('#examples option').length > 100", timeout=30_000)
    set_value(page, "#examples", "body/nod.step")
    page.wait_for_function("document.getElementById('script').value.includes('nod')", timeout=30_000)
    version = page.evaluate("window.step2vrmlAuthor.sceneVersion")
    set_value(page, "#avatar", "loa1")
    _wait_scene(page, version)
    assert page.locator("#joint option").count() == 17
    page.set_input_files("#avatar-file", files=[{"name": "broken.wrl", "mimeType": "model/vrml",
                                                 "buffer": b"#VRML V2.0 utf8\nTransform { children [\n"}])
    page.wait_for_function("!document.getElementById('avatar-diagnostics').hidden", timeout=30_000)
    assert re.search(r"broken\.wrl:2:\d+: error:", page.inner_text("#avatar-diagnostics"))
    assert page.evaluate("window.step2vrmlAuthor.avatar") == "loa1"  # the loaded avatar stays
    assert page.input_value("#avatar") == "loa1"  # and the list still names it
    assert page.locator("button.viewpoint").count() == 5
    press(page, "button.viewpoint[data-viewpoint='hanim_Side_view']")
    page.wait_for_function("document.getElementById('hanim_Side_view')._x3domNode._vf.isActive", timeout=30_000)


# (script box before, line added, script box after): commas between actions, a period after the last;
# a rule or an object fact ends its own sentence, so the new line starts a new one
ADD_CASES = [
    ("", "wait(1)", "wait(1)."),
    ("% my script\n", "wait(1)", "% my script\nwait(1)."),
    ("nod(h).", "wait(1)", "nod(h),\nwait(1)."),
    ("nod(h). % done\n\n% end", "wait(1)", "nod(h), % done\nwait(1).\n\n% end"),
    ("nod(h),", "wait(1)", "nod(h),\nwait(1)."),
    ("say(\"50% done\").", "wait(1)", "say(\"50% done\"),\nwait(1)."),
    ("script(w(H), A) :-\n    A = nod(H).", "wait(1)", "script(w(H), A) :-\n    A = nod(H).\nwait(1)."),
    ("object(ball, position(1, 0, 2)).", "wait(1)", "object(ball, position(1, 0, 2)).\nwait(1)."),
    ("f(x) :- true.\nnod(h).", "wait(1)", "f(x) :- true.\nnod(h),\nwait(1)."),
]


@pytest.mark.browser
@pytest.mark.parametrize("before, added, after", ADD_CASES)
def test_page_add_line_keeps_the_punctuation(page, before, added, after):
    got = page.evaluate("""([before, added]) => {
      const box = document.getElementById("script");
      box.value = before;
      window.step2vrmlAuthor.addLine(added);
      return box.value;
    }""", [before, added])
    assert got == after
