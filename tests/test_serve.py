"""The resident compiler (resident.py) and `step2vrml serve` (serve.py): CLI bytes, budgets, diagnostics over HTTP."""

from __future__ import annotations

import http.client
import json
import os
import signal
import subprocess
import sys
import threading
from urllib.parse import unquote

import pytest

from step2vrml import resident
from step2vrml.author.worker import Budget
from step2vrml.serve import running

from forkkit import in_child
from test_spares import wait_dead

WAVE = "seq([turn(h, r_shoulder, up, fast), turn(h, r_elbow, left_up, fast)]).\n"
RUNAWAY = "script(spin(H), A) :- between(1, inf, _), fail.\nspin(h).\n"  # backtracks forever, never nests


@pytest.fixture(scope="module")
def srv():
    # a 1 s CPU budget and no step limit in the way: only the budget can stop RUNAWAY
    with running(budget=Budget(cpu_s=1), max_steps=10**12) as server:
        yield server


def post(srv, path: str, body: dict | bytes, headers: dict | None = None):
    conn = http.client.HTTPConnection(*srv.server_address[:2], timeout=120)
    data = body if isinstance(body, bytes) else json.dumps(body).encode("utf-8")
    try:
        conn.request("POST", path, body=data, headers={"Content-Type": "application/json", **(headers or {})})
        resp = conn.getresponse()
        return resp.status, dict(resp.getheaders()), resp.read()
    finally:
        conn.close()


def cli(*argv: str, stdin: str = "") -> bytes:
    proc = subprocess.run([sys.executable, "-m", "step2vrml", *argv], input=stdin.encode("utf-8"),
                          capture_output=True, env=dict(os.environ), check=True)
    return proc.stdout


def test_the_resident_engine_writes_the_command_lines_bytes(srv):
    sign = resident.serve_request(resident.Request("sign", "Καλημέρα"))
    assert sign.ok and sign.output == cli("sign", "Καλημέρα", "-a", "default", "--format", "wrl")
    assert "ΚΑΛΗΜΕΡΑ" in sign.report
    wave = resident.serve_request(resident.Request("compile", WAVE, "second", "x3d", seed=3))
    assert wave.ok and wave.output == cli("compile", "-", "-a", "second", "--format", "x3d", "--seed", "3",
                                          stdin=WAVE)


def test_serve_answers_with_the_engines_bytes_and_report(srv):
    status, headers, body = post(srv, "/sign", {"text": "Καλημέρα", "avatar": "default", "format": "wrl"})
    assert status == 200 and headers["Content-Type"] == "model/vrml"
    assert body == resident.serve_request(resident.Request("sign", "Καλημέρα")).output
    assert "ΚΑΛΗΜΕΡΑ" in unquote(headers["X-Step2vrml-Report"])
    status, _, body = post(srv, "/compile", {"script": WAVE, "format": "x3dv", "reply": "json"})
    reply = json.loads(body)
    assert status == 200 and reply["ok"] and reply["output"].startswith("#X3D")


def test_bad_input_is_a_located_compiler_style_diagnostic(srv):
    status, _, body = post(srv, "/compile", {"script": "seq([\n  turn(h, r_elbw, up, fast)]).\n"})
    diag = json.loads(body)["diagnostics"][0]
    assert status == 422 and (diag["file"], diag["line"], diag["column"]) == ("<stdin>", 2, 11)
    assert "did you mean 'r_elbow'" in diag["text"] and diag["text"].splitlines()[-1].strip().startswith("^")
    status, _, body = post(srv, "/sign", {"text": "Καλημέρα", "avatar": "defualt"})
    assert status == 422 and "did you mean 'default'" in json.loads(body)["diagnostics"][0]["text"]
    status, _, body = post(srv, "/compile", b"{not json")
    assert status == 400 and not json.loads(body)["ok"]
    status, _, body = post(srv, "/compile", b"{}", {"Content-Length": str(1 << 20)})  # refused before it is read
    assert status == 413 and "at most" in json.loads(body)["diagnostics"][0]["message"]


def test_a_step_budget_overrun_is_located():
    reply = resident.serve_request(resident.Request("compile", RUNAWAY), max_steps=2_000)
    diag = reply.diagnostics[0]
    assert not reply.ok and diag["file"] == "<stdin>" and diag["line"] == 1 and "steps" in diag["message"]


def test_a_runaway_is_stopped_at_its_cpu_budget_while_a_concurrent_request_is_answered(srv):
    order: list[str] = []
    result: dict = {}

    def runaway():
        result["runaway"] = post(srv, "/compile", {"script": RUNAWAY})
        order.append("runaway")

    thread = threading.Thread(target=runaway)
    thread.start()
    status, _, body = post(srv, "/sign", {"text": "Καλημέρα"})
    order.append("sign")
    thread.join(timeout=300)
    assert status == 200 and body.startswith(b"#VRML V2.0")
    status, _, body = result["runaway"]
    text = json.loads(body)["diagnostics"][0]["text"]
    assert status == 422 and "was stopped" in text  # at its CPU budget, or its wall-clock one on a busy machine
    assert order == ["sign", "runaway"]


def test_serve_refuses_other_hosts_and_sites(srv):
    status, _, _ = post(srv, "/sign", {"text": "Καλημέρα"}, {"Host": "evil.example"})
    assert status == 403
    host = f"127.0.0.1:{srv.server_address[1]}"
    status, _, _ = post(srv, "/sign", {"text": "Καλημέρα"}, {"Host": host, "Origin": "http://evil.example"})
    assert status == 403


@pytest.mark.parametrize("payload, words", [({"script": 3}, "'script' (a string)"),
                                            ({"script": "wait(1).", "format": "html"}, "unknown format"),
                                            ({"script": "wait(1).", "seed": "x"}, "'seed' an integer"),
                                            ({"script": "x" * 200_001}, "at most 200000")])
def test_request_fields_are_checked(payload, words):
    with pytest.raises(resident.StepError) as err:
        resident.request_from_json(payload, "compile")
    assert words in str(err.value)


def test_held_avatars_go_once_to_each_forked_child_only(srv):
    from step2vrml.avatar import loader

    held = loader._HELD[loader.resolve_avatar("default")][1]
    assert loader.load_avatar("default")[0] is not held  # the warm process itself reads as usual

    def child() -> bytes:  # its first load is the held scene, a second one (another cast member) is not
        first, second = loader.load_avatar("default")[0], loader.load_avatar("default")[0]
        return bytes([first is held, second is held])

    assert in_child(child, 2) == b"\x01\x00"


def test_a_text_that_looks_like_an_option_is_only_text(tmp_path):
    target = tmp_path / "written.step"
    reply = resident.serve_request(resident.Request("sign", f"--script={target}"))
    assert not reply.ok and "nothing to sign" in reply.diagnostics[0]["message"] and not target.exists()
    reply = resident.serve_request(resident.Request("compile", "x :- true.\nx.\n", entry="--strict"))
    assert not reply.ok and "--strict" in reply.diagnostics[0]["text"]  # an entry, not the --strict option


def test_requests_go_to_the_spares_and_a_killed_spare_is_skipped(srv):
    expected = resident.serve_request(resident.Request("sign", "Καλημέρα")).output  # a child forked for it
    calls = srv.spares.calls
    status, _, body = post(srv, "/sign", {"text": "Καλημέρα"})
    assert status == 200 and body == expected and srv.spares.calls == calls + 1
    killed = srv.spares.pids()
    for pid in killed:
        os.kill(pid, signal.SIGKILL)
    for pid in killed:
        wait_dead(pid)
    for _ in range(3):  # the dead ones skipped, then their replacements
        status, _, body = post(srv, "/sign", {"text": "Καλημέρα"})
        assert status == 200 and body == expected


def test_no_request_sees_what_an_earlier_one_did_to_the_avatar(srv):
    # each request relocates the held avatar's urls and fills caches in its child: the answers stay the same
    answers = {post(srv, "/sign", {"text": "Καλημέρα", "format": "x3d"})[2] for _ in range(srv.spares.count + 2)}
    assert len(answers) == 1 and answers == {cli("sign", "Καλημέρα", "-a", "default", "--format", "x3d")}


def test_without_spares_each_request_gets_a_child_forked_for_it():
    with running(spares=0) as server:
        assert server.spares is None
        status, _, body = post(server, "/sign", {"text": "Καλημέρα"})
    assert status == 200 and body == resident.serve_request(resident.Request("sign", "Καλημέρα")).output
