"""The compile command through `step2vrml.cli.main([...])`: formats, stdout, clips, avatars, and bad input (exit 2, nothing written)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import CORPUS, ROOT
from step2vrml import compile_script
from step2vrml.avatar.loader import load_avatar, shipped_avatars
from step2vrml.avatar.vrml_reader import parse_vrml
from step2vrml.cli import main
from test_emit import assert_valid_x3d, driven, read_back

WALK = "walk_forward(h, 0.7, 2).\n"
HAND = ("par([turn(h, r_shoulder, front_up2, 0.6), turn(h, r_elbow, front, 0.6)]),\n"
        "turn(h, r_wrist, left, 0.4).\n")
LACKS = "turn(h, r_shoulder, front_up2, fast),\nturn(h, r_index1, front, fast).\n"
HEADS = {"wrl": "#VRML V2.0 utf8", "x3d": "<?xml", "x3dv": "#X3D V4.0 utf8", "html": "<!DOCTYPE html>",
         "json": "{"}


@pytest.fixture
def scripts(tmp_path: Path) -> dict[str, Path]:
    out = {}
    for name, text in (("walk", WALK), ("hand", HAND), ("lacks", LACKS)):
        out[name] = tmp_path / f"{name}.step"
        out[name].write_text(text, encoding="utf-8")
    return out


def run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def files_in(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


@pytest.mark.parametrize("fmt", list(HEADS))
def test_format_follows_the_output_extension(capsys, scripts, tmp_path, fmt):
    out = tmp_path / f"walk.{fmt}"
    code, stdout, _ = run(capsys, scripts["walk"], "default", "-o", out)
    assert code == 0 and stdout == ""
    text = out.read_text(encoding="utf-8")
    assert text.startswith(HEADS[fmt])
    if fmt == "json":
        assert json.loads(text)["name"] == "walk"
    elif fmt == "x3d":
        assert_valid_x3d(text)
    if fmt != "json":
        targets = {t for t, _ in driven(read_back(fmt, text))}
        assert {"hanim_l_hip", "hanim_r_hip"} <= targets


def test_vrml97_to_stdout_by_default(capsys, scripts):
    code, stdout, stderr = run(capsys, scripts["hand"], "default")
    assert code == 0 and stdout.startswith("#VRML V2.0 utf8") and stderr == ""
    chains = driven(parse_vrml(stdout, "out.wrl"))
    assert {("hanim_r_shoulder", "rotation"), ("hanim_r_elbow", "rotation"),
            ("hanim_r_wrist", "rotation")} <= set(chains)


def test_format_option_and_avatar_option(capsys, scripts):
    code, stdout, _ = run(capsys, "-a", "default", scripts["hand"], "--format", "json")
    assert code == 0
    data = json.loads(stdout)
    assert data["name"] == "hand" and "hanim_r_elbow" in data["tracks"]


def test_the_api_gives_what_the_command_writes(capsys, scripts):
    code, stdout, _ = run(capsys, scripts["hand"], "default", "--seed", "3", "--no-loop")
    assert code == 0
    assert compile_script(scripts["hand"], "default", seed=3, loop=False, name="hand") == stdout
    assert compile_script(HAND, "default", format="json", name="hand") == \
        compile_script(str(scripts["hand"]), load_avatar("default"), format="json", name="hand")


def test_options_reach_the_file(capsys, scripts):
    code, stdout, _ = run(capsys, scripts["hand"], "default", "--start", "click", "--no-loop",
                          "--tempo", "120", "--format", "x3dv")
    assert code == 0
    scene = parse_vrml(stdout, "out.x3dv")
    timer = scene.defs()["step2vrml_hand_Timer"]
    assert timer.fields["loop"].items == [False]
    assert "step2vrml_Touch" in scene.defs()
    code, slow, _ = run(capsys, scripts["hand"], "default", "--format", "x3dv")
    fast_cycle = timer.fields["cycleInterval"].floats()[0]
    slow_cycle = parse_vrml(slow, "slow.x3dv").defs()["step2vrml_hand_Timer"].fields["cycleInterval"]
    assert fast_cycle == pytest.approx(slow_cycle.floats()[0] / 2, rel=0.05)


def test_several_clips_in_one_file(capsys, scripts, tmp_path):
    out = tmp_path / "two.wrl"
    code, _, _ = run(capsys, "--clip", f"wave={scripts['hand']}", scripts["walk"], "default", "-o", out)
    assert code == 0
    scene = parse_vrml(out.read_text(encoding="utf-8"), "two.wrl")
    timers = {n.def_name for n in scene.nodes() if n.type == "TimeSensor"}
    assert {"step2vrml_walk_Timer", "step2vrml_wave_Timer"} <= timers
    code, _, err = run(capsys, "--clip", "nonsense", "default")
    assert code == 2 and "NAME=SCRIPT" in err


def test_x3dom_player_is_copied_or_linked(capsys, scripts, tmp_path):
    player = ROOT / "node_modules" / "x3dom"
    out = tmp_path / "site" / "hand.html"
    out.parent.mkdir()
    code, _, _ = run(capsys, scripts["hand"], "default", "-o", out, "--x3dom", player)
    assert code == 0 and files_in(out.parent) == {"hand.html", "x3dom.js", "x3dom.css"}
    code, stdout, _ = run(capsys, scripts["hand"], "default", "--format", "html", "--x3dom",
                          "https://cdn.example.org/x3dom/")
    assert code == 0 and 'src="https://cdn.example.org/x3dom/x3dom.js"' in stdout


def test_a_page_never_links_a_player_that_is_not_there(capsys, scripts, tmp_path):
    out = tmp_path / "page" / "hand.html"
    out.parent.mkdir()
    code, _, _ = run(capsys, scripts["hand"], "default", "-o", out)  # the pinned npm X3DOM, copied
    assert code == 0 and files_in(out.parent) == {"hand.html", "x3dom.js", "x3dom.css"}
    assert 'src="x3dom.js"' in out.read_text(encoding="utf-8")
    code, stdout, err = run(capsys, scripts["hand"], "default", "--format", "html")
    assert code == 2 and stdout == "" and "--x3dom URL" in err
    signed = tmp_path / "signed" / "s.html"
    signed.parent.mkdir()
    assert main(["sign", "καλημέρα", "-a", "default", "-o", str(signed)]) == 0
    assert files_in(signed.parent) == {"s.html", "x3dom.js", "x3dom.css"}


def test_a_joint_the_avatar_lacks_is_a_warning(capsys, scripts, tmp_path):
    out = tmp_path / "lacks.wrl"
    code, _, err = run(capsys, scripts["lacks"], "loa1", "-o", out)
    assert code == 0 and out.is_file()
    assert f"{scripts['lacks']}:2:" in err and "warning" in err and "r_index1" in err
    assert ("hanim_r_shoulder", "rotation") in driven(parse_vrml(out.read_text(encoding="utf-8"), "o"))


def test_strict_makes_it_an_error_and_writes_nothing(capsys, scripts, tmp_path):
    out = tmp_path / "lacks.wrl"
    code, stdout, err = run(capsys, scripts["lacks"], "loa1", "--strict", "-o", out)
    assert code == 2 and "error" in err and "r_index1" in err
    assert files_in(tmp_path) == {"walk.step", "hand.step", "lacks.step"}


@pytest.mark.parametrize("case", ["missing avatar", "unreadable avatar", "no avatar", "missing folder",
                                  "missing script", "bad object", "format clash", "x3dom dir"])
def test_bad_input_exits_2_and_writes_nothing(capsys, scripts, tmp_path, case):
    broken = tmp_path / "broken.wrl"
    broken.write_text("#VRML V2.0 utf8\nTransform { children [ Shape { \n", encoding="utf-8")
    out = tmp_path / "out.wrl"
    argv, expected = {
        "missing avatar": ([scripts["walk"], tmp_path / "nobody.wrl", "-o", out], "nobody.wrl"),
        "unreadable avatar": ([scripts["walk"], broken, "-o", out], "broken.wrl:"),
        "no avatar": ([scripts["walk"]], "no avatar"),
        "missing folder": ([scripts["walk"], "default", "-o", tmp_path / "nowhere" / "w.wrl"], "nowhere"),
        "missing script": ([tmp_path / "nothing.step", "default", "-o", out], "nothing.step"),
        "bad object": ([scripts["walk"], "default", "--object", "ball=1,2", "-o", out], "NAME=X,Y,Z"),
        "format clash": ([scripts["walk"], "default", "--format", "x3d", "-o", out], "extension"),
        "x3dom dir": ([scripts["walk"], "default", "--x3dom", tmp_path, "-o", tmp_path / "w.html"],
                      "x3dom.js"),
    }[case]
    before = files_in(tmp_path)
    code, stdout, err = run(capsys, *argv)
    assert code == 2 and stdout == ""
    assert expected in err and "Traceback" not in err
    assert files_in(tmp_path) == before


@pytest.mark.parametrize("strip", [False, True], ids=["kept", "stripped"])
def test_nancy(capsys, scripts, tmp_path, strip):
    out = tmp_path / "nancy.wrl"
    extra = ["--strip-animation"] if strip else []
    code, _, _ = run(capsys, scripts["walk"], CORPUS / "nancy" / "nancy.wrl", "-o", out, *extra)
    assert code == 0
    scene = parse_vrml(out.read_text(encoding="utf-8"), "nancy.wrl")
    theirs = [r for r in scene.routes() if not r.from_node.startswith("step2vrml_")]
    assert (len(theirs) == 0) == strip
    assert ("hanim_l_hip", "rotation") in driven(scene)
    x3d = tmp_path / "nancy.x3d"
    assert run(capsys, scripts["walk"], CORPUS / "nancy" / "nancy.wrl", "-o", x3d, *extra)[0] == 0
    assert_valid_x3d(x3d.read_text(encoding="utf-8"))


@pytest.mark.parametrize("fmt", ["wrl", "x3d"])
@pytest.mark.parametrize("avatar", ["hier2x3d/Humanoid1.x3d", "hier2x3d/Humanoid4.x3d",
                                    "hier2x3d/Humanoid2NoSegSite.x3dv"], ids=lambda a: Path(a).stem)
def test_corpus_x3d_avatars(capsys, scripts, tmp_path, avatar, fmt):
    out = tmp_path / f"hand.{fmt}"
    code, _, err = run(capsys, scripts["hand"], CORPUS / avatar, "-o", out)
    assert code == 0, err
    text = out.read_text(encoding="utf-8")
    if fmt == "x3d":
        assert_valid_x3d(text)
    else:
        assert "skin" in err  # VRML97 has no skinning: said, not silently lost
    targets = {t for t, _ in driven(read_back(fmt, text))}
    assert {"hanim_r_shoulder", "hanim_r_elbow", "hanim_r_radiocarpal"} <= targets


@pytest.mark.parametrize("avatar", sorted(shipped_avatars()))
def test_every_shipped_avatar(capsys, scripts, tmp_path, avatar):
    for fmt in ("wrl", "x3d"):
        out = tmp_path / f"walk.{fmt}"
        code, _, err = run(capsys, scripts["walk"], avatar, "-o", out)
        assert code == 0 and err == "", err
        if fmt == "x3d":
            assert_valid_x3d(out.read_text(encoding="utf-8"))
