"""Bounded work and no tracebacks: hostile scripts, avatars, manifests and subtitles in, one located diagnostic and exit 2 out.

Each case of issue 11 ("Bounded work", "Tracebacks found") runs through
`step2vrml.cli.main` (or the reader the CLI calls) and asserts the message and
its `file:line:col`; none asserts a time.
"""

from __future__ import annotations

import gzip
import re
from pathlib import Path

import pytest

from step2vrml.cli import main
from step2vrml.diagnostics import StepError, format_diagnostic
from step2vrml.gallery.manifest import load_manifest
from step2vrml.inputs import InputLimits, read_bytes
from step2vrml.step.engine import Bindings, Engine, Limits
from step2vrml.step.parser import parse_term


def compile_(capsys, tmp_path: Path, text: str | bytes, *options: str, out: str = "out.wrl") -> tuple[int, str]:
    script = tmp_path / "s.step"
    if isinstance(text, str):
        text = text.encode("utf-8")
    script.write_bytes(text)
    status = main([str(script), "default", "-o", str(tmp_path / out), *options])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return status, err


def located(err: str, line: int, column: int | None = None) -> bool:
    match = re.search(r"s\.step:(\d+):(\d+): error:", err)
    return bool(match) and int(match.group(1)) == line and (column is None or int(match.group(2)) == column)


# ---------------------------------------------------------------- bounded work


def test_nested_repeats_of_zero_length_actions_stop(capsys, tmp_path):
    status, err = compile_(capsys, tmp_path, "repeat(repeat(repeat(wait(0),2000),2000),2000).\n")
    assert status == 2 and located(err, 1, 15)
    assert "more than 10000 repeat/until iterations in all" in err and "Limits.max_iterations" in err


def test_zero_length_actions_are_steps(capsys, tmp_path):
    status, err = compile_(capsys, tmp_path, "repeat(wait(0), 9000).\n", "--max-steps", "3000")
    # 3000 + 1000 for each of the 4 terms written; 9000 zero-length waits pass it
    assert status == 2 and "more than 7000 inference steps, at an action" in err and located(err, 1, 8)


def test_atom_concat_doubling_is_bounded(capsys, tmp_path):
    script = ("d(0, A, A).\nd(N, A, C) :- N > 0, atom_concat(A, A, B), N1 is N - 1, d(N1, B, C).\n"
              "script(x(h), wait(1)) :- d(29, a, _).\nx(h).\n")
    status, err = compile_(capsys, tmp_path, script)
    assert status == 2 and located(err, 2, 22)
    assert "would build 1048576 elements (at most 1000000 in one term)" in err


def test_many_built_terms_are_bounded_in_all():
    engine = Engine([], limits=Limits(max_built=1_000))
    goal = parse_term("numlist(1, 300, L), reverse(L, A), reverse(L, B), reverse(L, C)", "q.step")
    with pytest.raises(StepError) as caught:
        engine.first(goal, Bindings())
    diagnostic = caught.value.diagnostics[0]
    assert "more than 1000 characters and list items built in all" in diagnostic.message
    assert str(diagnostic.span) == "q.step:1:51"  # the third reverse passes 1000


@pytest.mark.parametrize("body, at", [
    ("bits(40, L), L = [2|_]", "bits/2|b/1|>/2|is/2"),
    ("findall(X, between(1, 100000000, X), L), length(L, N), N > 0", "between/3"),
])
def test_runaway_search_names_the_step_limit_and_the_option(capsys, tmp_path, body, at):
    script = f"b(0). b(1).\nbits(0, []).\nbits(N, [X|T]) :- N > 0, b(X), N1 is N - 1, bits(N1, T).\n" \
             f"script(x(h), wait(1)) :- {body}.\nx(h).\n"
    status, err = compile_(capsys, tmp_path, script, "--max-steps", "20000")
    # 20000 + 1000 per term of x(h); the step that trips is one goal of the loop
    assert status == 2 and re.search(rf"more than 22000 inference steps, at '({at})'", err)
    assert "--max-steps N" in err and re.search(r"s\.step:\d+:\d+: error", err)


def test_help_states_the_limits(capsys):
    with pytest.raises(SystemExit):
        main(["compile", "--help"])
    out = re.sub(r"\s+", " ", capsys.readouterr().out)
    assert "--max-steps N" in out and "default 200,000" in out
    assert "--max-input-bytes N" in out and "1 MiB for scripts" in out and "8 MiB for avatars" in out


def test_a_gzip_bomb_is_cut_off_while_it_streams(capsys, tmp_path):
    bomb = tmp_path / "bomb.wrz"
    bomb.write_bytes(gzip.compress(b"#VRML V2.0 utf8\n" + b" " * (InputLimits().max_avatar_bytes + 1)))
    status = main([str(tmp_path / "x.step"), str(bomb)])
    err = capsys.readouterr().err
    limit = InputLimits().max_avatar_bytes
    assert status == 2 and f"{bomb}:1:1: error: avatar '{bomb}' is larger than {limit} bytes once decompressed" in err
    assert "--max-input-bytes" in err


def test_gzip_streaming_reads_every_member(tmp_path):
    path = tmp_path / "two.wrz"
    path.write_bytes(gzip.compress(b"a" * 500) + gzip.compress(b"b" * 500))
    assert read_bytes(path, "avatar", 1000) == b"a" * 500 + b"b" * 500
    with pytest.raises(StepError, match="larger than 999 bytes once decompressed"):
        read_bytes(path, "avatar", 999)


def test_input_bytes_bound_and_option(capsys, tmp_path):
    script = tmp_path / "s.step"
    script.write_text("wait(1).\n" * 300, encoding="utf-8")
    assert main(["check", str(script), "--max-input-bytes", "1000"]) == 2
    err = capsys.readouterr().err
    assert f"{script}:1:1: error: script '{script}' is larger than 1000 bytes" in err
    assert main(["check", str(script)]) == 0  # the bound is per run: back to the default
    capsys.readouterr()
    status = main([str(script), "default", "-o", str(tmp_path / "o.wrl"), "--max-input-bytes", "20000"])
    err = capsys.readouterr().err
    assert status == 2 and "default.wrl:1:1: error: avatar" in err and "larger than 20000 bytes" in err


# ---------------------------------------------------------------- tracebacks found


def test_a_310_digit_number(capsys, tmp_path):
    digits = "1" * 310
    status, err = compile_(capsys, tmp_path, f"script(x(h), wait(1)) :- X is {digits}.0 * 2.\nx(h).\n")
    assert status == 2 and located(err, 1, 31) and "number out of range" in err
    status, err = compile_(capsys, tmp_path, f"wait({digits}).\n")
    assert status == 2 and located(err, 1, 6)


def test_a_term_ten_thousand_deep_in_a_rule(capsys, tmp_path):
    deep = "f(" * 10_000 + "a" + ")" * 10_000
    status, err = compile_(capsys, tmp_path, f"script(x(h), wait(1)) :- X = {deep}.\nx(h).\n")
    assert status == 2 and located(err, 1) and "term nested more than 200 levels deep" in err


def test_a_long_list_in_a_rule(capsys, tmp_path):
    items = ",".join(["1"] * 20_000)
    status, err = compile_(capsys, tmp_path, f"p([{items}]).\nscript(x(h), wait(1)) :- p(_).\nx(h).\n")
    assert status == 2 and located(err, 1, 3) and "longer than 2000 items" in err


def test_a_file_name_over_255_bytes(capsys, tmp_path):
    status, err = compile_(capsys, tmp_path, "wait(1).\n")
    assert status == 0
    status = main([str(tmp_path / "s.step"), "a" * 300])
    err = capsys.readouterr().err
    assert status == 2 and "File name too long" in err and "Traceback" not in err
    status = main(["b" * 300 + ".step", "default"])
    err = capsys.readouterr().err
    assert status == 2 and "cannot read script" in err and "the file name is too long" in err


@pytest.mark.parametrize("text", ['say(h, "a\x01b").\n', 'say(h, "a\\x01\\b").\n'])
def test_control_characters_for_x3d(capsys, tmp_path, text):
    status, err = compile_(capsys, tmp_path, text, out="out.x3d")
    assert status == 2 and located(err, 1, 8) and "control character U+0001" in err


def test_control_characters_built_at_run_time(capsys, tmp_path):
    status, err = compile_(capsys, tmp_path, "script(x(h), say(h, A)) :- char_code(A, 1).\nx(h).\n", out="out.x3d")
    assert status == 2 and located(err, 1, 14) and "the caption holds the control character U+0001" in err


def test_a_manifest_nested_deeply(tmp_path):
    path = tmp_path / "manifest.toml"
    path.write_text("x = " + "[" * 20_000 + "]" * 20_000 + "\n", encoding="utf-8")  # past any recursion limit
    with pytest.raises(StepError) as caught:
        load_manifest(path)
    text = format_diagnostic(caught.value.diagnostics[0])
    assert text.startswith(f"{path}:1:20004: error: manifest values are nested too deeply")


def test_a_manifest_entry_that_is_not_a_table(tmp_path):
    path = tmp_path / "manifest.toml"
    path.write_text("# gallery\nentry = [1]\n", encoding="utf-8")
    with pytest.raises(StepError) as caught:
        load_manifest(path)
    assert format_diagnostic(caught.value.diagnostics[0]).startswith(
        f"{path}:2:1: error: 'entry' must be an array of tables")


def test_non_utf8_files_are_located(capsys, tmp_path):
    status, err = compile_(capsys, tmp_path, b"wait(1).\nsay(h, \"caf\xe9\").\n")
    assert status == 2 and located(err, 2, 12) and "byte 0xe9" in err
    srt = tmp_path / "a.srt"
    srt.write_bytes(b"1\n00:00:01,000 --> 00:00:02,000\nhi \xfe\n")
    status = main(["sign", "--srt", str(srt), "-o", str(tmp_path / "o.wrl")])
    assert status == 2 and f"{srt}:3:4: error: the subtitle file is not UTF-8" in capsys.readouterr().err
    manifest = tmp_path / "m.toml"
    manifest.write_bytes(b"[[entry]]\ntitle = \"\xff\"\n")
    with pytest.raises(StepError) as caught:
        load_manifest(manifest)
    assert str(caught.value.diagnostics[0].span) == f"{manifest}:2:10"


def test_nothing_to_run_is_located_and_names_the_term(capsys, tmp_path):
    status, err = compile_(capsys, tmp_path, "walk(h, 4).\n")
    assert status == 2 and located(err, 1, 1)
    assert "nothing to run: 'walk/2' is neither a script nor a primitive; did you mean 'walk_forward/3'?" in err
    status, err = compile_(capsys, tmp_path, "% only a comment\n")
    assert status == 2 and located(err, 1, 1) and "no top-level actions" in err


@pytest.mark.parametrize("name", ["walk.obj", "walk.foo"])  # .glb is a format (emit/gltf.py)
def test_an_output_extension_naming_no_format(capsys, tmp_path, name):
    status, err = compile_(capsys, tmp_path, "wait(1).\n", out=name)
    assert status == 2 and f"the extension '{Path(name).suffix}' names no format" in err
    assert not (tmp_path / name).exists()
    status, _ = compile_(capsys, tmp_path, "wait(1).\n", "--format", "wrl", out=name)
    assert status == 0 and (tmp_path / name).read_text(encoding="utf-8").startswith("#VRML V2.0")


def test_a_proto_bomb_is_refused_at_its_bound(capsys, tmp_path, monkeypatch):
    """PROTOs of ten instances of PROTOs of ten...: expansion (for the X3DOM page) stops at MAX_EXPANDED_NODES."""
    from conftest import MODELS
    from step2vrml.avatar import protos

    monkeypatch.setattr(protos, "MAX_EXPANDED_NODES", 20_000)  # the same check, reached sooner
    protos = ["PROTO P0 [] { Group {} }"] + [
        f"PROTO P{i} [] {{ Group {{ children [ {' '.join(f'P{i - 1} {{}}' for _ in range(10))} ] }} }}"
        for i in range(1, 9)] + ["P8 {}"]
    avatar = tmp_path / "bomb.wrl"
    avatar.write_text((MODELS / "default.wrl").read_text(encoding="utf-8").replace(
        "#VRML V2.0 utf8", "#VRML V2.0 utf8\n" + "\n".join(protos), 1), encoding="utf-8")
    (tmp_path / "w.step").write_text("wait(1).\n", encoding="utf-8")
    assert main([str(tmp_path / "w.step"), str(avatar), "-o", str(tmp_path / "o.html"), "--x3dom",
                 "https://example.org/x3dom/"]) == 2
    err = capsys.readouterr().err
    assert "bomb.wrl:2:" in err and "more than 20,000 nodes" in err
    assert not (tmp_path / "o.html").exists()


def test_an_avatar_of_too_many_nodes_is_refused(capsys, tmp_path, monkeypatch):
    from step2vrml.avatar import loader

    monkeypatch.setattr(loader, "MAX_SCENE_NODES", 500)  # the same check, reached sooner
    avatar = tmp_path / "many.wrl"
    avatar.write_text("#VRML V2.0 utf8\n" + "Group {}\n" * 600, encoding="utf-8")
    assert main(["inspect", str(avatar)]) == 2
    err = capsys.readouterr().err
    assert "many.wrl:502:1:" in err and "more than 500 nodes" in err
    assert main(["inspect", "default"]) == 0  # 451 nodes: real avatars are far below the bound
