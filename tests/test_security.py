"""Hostile avatars and requests: Inline/texture urls confined to the avatar's folder, Inline expansion bounded, the X3DOM allow-list, and the author server's confinement, Origin check and budgets."""

from __future__ import annotations

import http.client
import json
import os
import socket
import threading
from pathlib import Path
from urllib.parse import quote

import pytest
from lxml import etree

from step2vrml.author import api, server as author_server
from step2vrml.author.server import running
from step2vrml.author.worker import Budget
from step2vrml.avatar import inline
from step2vrml.avatar.loader import load_avatar
from step2vrml.diagnostics import SourceCache, StepError, format_diagnostic
from step2vrml.emit.x3dom import x3dom_scene_fragment
from step2vrml.emit.x3dom_safe import filter_element
from step2vrml.motion.tracks import Animation

HOSTILE = Path(__file__).parent / "cases" / "hostile"
HOSTILE_AVATARS = sorted(p.name for p in HOSTILE.iterdir() if p.suffix in (".wrl", ".x3d"))
SECRET = "SECRET-FIRST-LINE do not print me"
HUMANOID = """#VRML V2.0 utf8
PROTO Joint [ exposedField SFString name "" exposedField MFNode children [ ] ] {
  Transform { children IS children } }
PROTO Humanoid [ exposedField SFString name "" exposedField MFNode humanoidBody [ ] ] {
  Group { children IS humanoidBody } }
DEF Body Humanoid { name "Body" humanoidBody [ DEF hanim_HumanoidRoot Joint { name "HumanoidRoot"
  children [ %s ] } ] }
"""


def avatar(folder: Path, body: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "avatar.wrl"
    path.write_text(HUMANOID % body)
    return path


def text_of(diags) -> str:
    return "\n".join(format_diagnostic(d) for d in diags)


# ------------------------------------------------------------ reading outside the avatar


@pytest.fixture
def outside(tmp_path):
    """A secret file and a VRML file outside the avatar's folder, and a symlink to each inside it."""
    other = tmp_path / "other"
    other.mkdir()
    (other / "secret.txt").write_text(SECRET + "\n")
    (other / "part.wrl").write_text("#VRML V2.0 utf8\nDEF Outside Shape { geometry Box { } }\n")
    home = tmp_path / "av"
    home.mkdir()
    os.symlink(other / "secret.txt", home / "link.wrl")
    os.symlink(other / "part.wrl", home / "part_link.wrl")
    return tmp_path


@pytest.mark.parametrize("url", ["{other}/secret.txt", "../other/secret.txt", "file://{other}/secret.txt",
                                 "link.wrl", "part_link.wrl", "../other/part.wrl", "/etc/passwd",
                                 "../../../../../../etc/hostname"])
def test_inline_outside_the_avatar_folder_is_refused(outside, url):
    url = url.format(other=outside / "other")
    path = avatar(outside / "av", f'Inline {{ url "{url}" }} Shape {{ geometry Sphere {{ }} }}')
    scene, (h,) = load_avatar(str(path))
    (note,) = scene.warnings
    assert note.severity == "warning" and note.span.line == 7 and "outside the avatar's folder, refused" in note.message
    assert "Outside" not in scene.defs() and SECRET not in text_of(scene.warnings)


def test_allow_path_reads_there_but_never_quotes_a_non_scene_file(outside):
    path = avatar(outside / "av", 'Inline { url "../other/part.wrl" } Inline { url "../other/secret.txt" }')
    with inline.allowed_paths([outside / "other"]):
        scene, _ = load_avatar(str(path))
    assert "Outside" in scene.defs()
    (note,) = scene.warnings
    assert "'secret.txt' is not a VRML or X3D file" in note.message and SECRET not in text_of(scene.warnings)


def test_cli_missing_decorative_inline_still_compiles_and_allow_path_is_an_option(outside, tmp_path, capsys):
    from step2vrml.cli import main

    path = avatar(outside / "av", 'Inline { url "axes.wrl" } Inline { url "../other/secret.txt" }')
    script = tmp_path / "s.step"
    script.write_text("wait(1).\n")
    run = [str(script), str(path), "-o", str(tmp_path / "out.wrl")]
    assert main(run) == 0
    err = capsys.readouterr().err
    assert "'axes.wrl' (no such file)" in err and "refused" in err
    assert main(run + ["--allow-path", str(outside / "other")]) == 0
    err = capsys.readouterr().err
    assert "is not a VRML or X3D file" in err and SECRET not in err and "refused" not in err


def _chain(folder: Path, levels: int, leaf: str) -> Path:
    """f0 inlines f1 twice, f1 inlines f2 twice, ...: 2**levels copies of the leaf."""
    folder.mkdir(exist_ok=True)
    for i in range(levels + 1):
        body = f'Inline {{ url "f{i + 1}.wrl" }} Inline {{ url "f{i + 1}.wrl" }}' if i < levels else leaf
        (folder / f"f{i}.wrl").write_text(f"#VRML V2.0 utf8\nDEF N{i} Group {{ children [ {body} ] }}\n")
    return folder / "f0.wrl"


def test_inline_reads_each_file_once(tmp_path, monkeypatch):
    reads: list[Path] = []
    real = inline.read_file_bytes
    monkeypatch.setattr(inline, "read_file_bytes", lambda p: reads.append(p) or real(p))
    scene = inline.load_inlined(_chain(tmp_path, 8, "Shape { geometry Box { } }"))
    assert sorted(p.name for p in reads) == [f"f{i}.wrl" for i in range(1, 9)]
    assert sum(1 for n in scene.nodes() if n.type == "Box") == 2 ** 8
    leaves = [n.def_name for n in scene.nodes() if n.def_name and n.def_name.endswith(("N8",) + tuple(
        f"N8_{k}" for k in range(2, 256)))]
    assert len(set(leaves)) == 256 and {"N8", "f8_N8", "f8_N8_255"} <= set(leaves)  # collisions renamed, one each


def test_inline_expansion_is_bounded(tmp_path, monkeypatch):
    monkeypatch.setattr(inline, "MAX_INLINED_NODES", 2_000)  # the same stop as at 50,000, sooner
    leaf = " ".join(["Shape { geometry Box { } }"] * 100)
    with pytest.raises(StepError) as info:
        inline.load_inlined(_chain(tmp_path, 30, leaf))  # 2**30 leaves unbounded
    diag = info.value.diagnostics[0]
    assert "more than 2000 nodes" in diag.message and diag.span.file.endswith(".wrl")


def test_relative_urls_are_rewritten_for_the_output_folder(tmp_path):
    home = tmp_path / "av"
    (home / "parts").mkdir(parents=True)
    (home / "parts" / "p.wrl").write_text(
        '#VRML V2.0 utf8\nShape { appearance Appearance { texture ImageTexture { url [ "skin.png" ] } } }\n'
        'Script { url "../nancy.js" }\n')
    path = avatar(home, 'Inline { url "parts/p.wrl" } '
                        'Shape { appearance Appearance { texture ImageTexture { url [ "../../up.png" "http://x/a.png" ] } } }')
    scene, _ = load_avatar(str(path))
    notes = inline.relocate_urls(scene, home, tmp_path / "out")
    urls = [u for n in scene.nodes() if "url" in n.fields for u in n.fields["url"].items]
    assert urls == ["../av/parts/skin.png", "../av/nancy.js", "http://x/a.png"]
    (note,) = notes
    assert "'../../up.png' is outside the avatar's folder" in note.message and note.span.line == 7


def test_source_cache_is_bounded_lru_by_bytes():
    cache = SourceCache(max_bytes=10)
    cache.add("a", "aaaa")
    cache.add("b", "bbbb")
    assert cache.line("a", 1) == "aaaa"  # a is now the most recent
    cache.add("c", "cccc")
    assert list(cache.texts) == ["a", "c"]


# ------------------------------------------------------------ the X3DOM allow-list

_DANGER = ("img", "svg", "iframe", "script", "onload", "onerror", "onclick", "onmouseover", "srcdoc",
           "javascript:", "__pwned", "<!", "cdata")


@pytest.mark.parametrize("name", HOSTILE_AVATARS)
def test_hostile_avatars_lose_every_script_in_the_x3dom_fragment(name):
    scene, (h,) = load_avatar(str(HOSTILE / name))
    warnings: list = []
    fragment = x3dom_scene_fragment(scene, h, [Animation(1.0, {}, name="rest")], warnings=warnings)
    lowered = fragment.lower()
    assert not [word for word in _DANGER if word in lowered], fragment
    assert "<shape>" in lowered and any("left out of the page" in w.message for w in warnings)


def test_filter_element_keeps_only_known_elements_and_fields():
    root = etree.fromstring(
        "<Scene xmlns:h='http://www.w3.org/1999/xhtml'><Transform DEF='a' onclick='x' translation='1 2 3' "
        "style='x' h:onload='y'><h:img src='x'/><script>alert(1)</script><Shape><!-- c --><Box size='1 1 1'>"
        "text</Box></Shape><math/></Transform><ROUTE fromNode='a' fromField='b' toNode='c' toField='d' on='1'/>"
        "<Group containerField='children onload'/></Scene>")
    warnings: list = []
    filter_element(root, warnings)
    out = etree.tostring(root).decode()
    assert out == ("<Scene xmlns:h=\"http://www.w3.org/1999/xhtml\"><Transform DEF=\"a\" translation=\"1 2 3\">"
                   "<Shape><Box size=\"1 1 1\"/></Shape></Transform>"
                   "<ROUTE fromNode=\"a\" fromField=\"b\" toNode=\"c\" toField=\"d\"/><Group/></Scene>")
    assert "Transform.onclick" in warnings[0].message and "script" in warnings[0].message


# ------------------------------------------------------------ the author server


@pytest.fixture(scope="module")
def srv():
    with running(folders=[HOSTILE], budget=Budget(cpu_s=2)) as s:
        yield s


def request(srv, method, path, body=None, headers=None):
    conn = http.client.HTTPConnection(*srv.server_address[:2], timeout=120)
    data = json.dumps(body).encode() if body is not None else None
    hdrs = {"Content-Type": "application/json"} if data else {}
    hdrs.update(headers or {})
    try:
        conn.request(method, path, body=data, headers=hdrs)
        resp = conn.getresponse()
        return resp.status, json.loads(resp.read())
    finally:
        conn.close()


@pytest.mark.parametrize("name", ["/etc/passwd", "../../../../etc/passwd", str(Path(__file__)),
                                  str(HOSTILE / ".." / ".." / "conftest.py")])
def test_author_avatar_names_are_confined(srv, name):
    for method, path, body in (("GET", "/api/avatar?name=" + quote(name), None),
                               ("POST", "/api/compile", {"script": "wait(1).", "avatar": name, "format": "x3dom"})):
        code, out = request(srv, method, path, body)
        text = "\n".join(d["text"] for d in out["diagnostics"])
        assert code == 200 and not out["ok"] and "is not one this server may read" in text
        assert "root:" not in text and "import" not in text


def test_author_reads_files_under_its_folders(srv):
    code, out = request(srv, "GET", "/api/avatar?name=" + quote(str(HOSTILE / "svg_onload.wrl")))
    assert code == 200 and out["ok"] and "svg" not in out["fragment"].lower()


@pytest.mark.parametrize("origin, status", [("http://evil.example", 403), ("null", 403), (None, 200), ("self", 200)])
def test_author_refuses_cross_origin_requests(srv, origin, status):
    host = f"127.0.0.1:{srv.server_address[1]}"
    headers = {"Host": host}
    if origin:
        headers["Origin"] = f"http://{host}" if origin == "self" else origin
    code, out = request(srv, "POST", "/api/compile", {"script": "wait(1).", "avatar": "loa1", "format": "wrl"}, headers)
    assert code == status and out["ok"] == (status == 200)


def test_author_runaway_is_killed_at_its_budget_while_others_are_answered(srv, monkeypatch):
    # No evaluator bound in the way: only the worker's CPU budget can stop this script, which
    # backtracks forever without nesting (a nesting one may reach any max_depth on a fast machine).
    monkeypatch.setattr(api, "LIMITS", api.LIMITS.__class__(max_depth=10**6, max_steps=10**12,
                                                            max_iterations=10**9, max_duration_s=1e12,
                                                            max_keys=10**9))
    order: list[str] = []
    result: dict = {}

    def runaway():
        result["runaway"] = request(srv, "POST", "/api/compile", {
            "script": "script(go(H), A) :- between(1, inf, _), fail.\ngo(h).", "avatar": "loa1"})[1]
        order.append("runaway")

    thread = threading.Thread(target=runaway)
    thread.start()
    code, quick = request(srv, "POST", "/api/compile", {"script": "wait(2).", "avatar": "loa1", "format": "wrl"})
    order.append("quick")
    thread.join(timeout=300)
    assert code == 200 and quick["ok"] and quick["duration"] == 2
    text = "\n".join(d["text"] for d in result["runaway"]["diagnostics"])
    assert not result["runaway"]["ok"] and "was stopped" in text
    assert order == ["quick", "runaway"]


def test_author_closes_idle_connections(srv, monkeypatch):
    monkeypatch.setattr(author_server.Handler, "timeout", 0.5)
    with socket.create_connection(srv.server_address[:2], timeout=60) as sock:
        assert sock.recv(1) == b""  # the server hung up on a connection that sent nothing


def test_gallery_rewrites_avatar_urls_for_its_entry_folders(tmp_path):
    from step2vrml.gallery.compiler import Workshop

    path = avatar(tmp_path / "av", 'Shape { appearance Appearance { texture ImageTexture { url "skin.png" } } }')
    scene, _ = Workshop(tmp_path / "site" / "entries" / "_").avatar(str(path))
    (texture,) = [n for n in scene.nodes() if n.type == "ImageTexture"]
    assert texture.fields["url"].items == ["../../../av/skin.png"]


@pytest.mark.parametrize("name", ["secret", "secret.wrl", "secret.x3dv"])
def test_an_avatar_that_is_no_scene_file_is_never_quoted(tmp_path, name):
    (tmp_path / name).write_text(SECRET + "\n")
    with pytest.raises(StepError) as info:
        load_avatar(str(tmp_path / name))
    assert "neither X3D XML nor VRML" in str(info.value) and SECRET not in text_of(info.value.diagnostics)


@pytest.mark.parametrize("url, safe", [
    ("skin.png", True), ("../tex/skin.png", True), ("http://example.com/a.png", True), ("HTTPS://x/y", True),
    ("javascript:alert(1)", False), (" JavaScript:alert(1)", False), ("java\tscript:alert(1)", False),
    ("java\nscript:alert(1)", False), ("\x01javascript:x", False), ("data:text/html,<script>", False),
    ("vbscript:x", False), ("file:///etc/passwd", False), ("1javascript:x", False),
])
def test_only_relative_and_http_urls_reach_the_page(url, safe):
    from step2vrml.emit.x3dom_safe import is_safe_url

    assert is_safe_url(url) is safe


def test_author_serves_at_most_max_threads_connections(monkeypatch):
    monkeypatch.setattr(author_server.AuthorServer, "max_threads", 1)
    monkeypatch.setattr(author_server.Handler, "timeout", 1.0)
    with running() as one:
        idle = socket.create_connection(one.server_address[:2], timeout=60)  # takes the only slot
        code, out = request(one, "GET", "/api/examples")  # waits until the idle one is dropped
        idle.setblocking(False)
        assert code == 200 and out["ok"] and idle.recv(1) == b""  # it was closed before this was answered
        idle.close()


def test_a_malformed_url_is_a_warning_not_a_traceback(tmp_path, capsys):
    from step2vrml.cli import main

    from conftest import MODELS

    (tmp_path / "a.wrl").write_text((MODELS / "default.wrl").read_text(encoding="utf-8").replace(
        "#VRML V2.0 utf8", '#VRML V2.0 utf8\nInline { url "http://[/x" }\n'
        'Shape { appearance Appearance { texture ImageTexture { url "http://[/y" } } }', 1), encoding="utf-8")
    (tmp_path / "w.step").write_text("wait(1).\n", encoding="utf-8")
    assert main([str(tmp_path / "w.step"), str(tmp_path / "a.wrl"), "-o", str(tmp_path / "o.wrl")]) == 0
    assert "'http://[/x' (not a well-formed url)" in capsys.readouterr().err
