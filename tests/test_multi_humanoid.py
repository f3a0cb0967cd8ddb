"""Several humanoids in one scene (avatar/cast.py, agents.py): `-a NAME=AVATAR` twice and `--scene FILE` in; each member driven under its own DEF prefix, placed and faced, valid H-Anim out."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from step2vrml.avatar.cast import Place, build_cast, read_scene_file
from step2vrml.avatar.humanoid import find_humanoids
from step2vrml.avatar.loader import load_avatar
from step2vrml.cli import main
from step2vrml.diagnostics import StepError
from step2vrml.motion import quat
from step2vrml.motion.kinematics import world_positions
from test_emit import assert_valid_x3d, driven, read_back

# anna points her right arm to her front, nikos raises his left arm; a caption names the signer
SCRIPT = ("turn(anna, r_shoulder, front, fast),\n"
          "par([turn(nikos, l_shoulder, left_up, fast), speak(nikos, \"hi\")]).\n")
SCENE = """\
[[humanoid]]
name = "anna"
avatar = "loa1"
position = [-0.5, 0, 0.2]
facing = "nikos"

[[humanoid]]
name = "nikos"
avatar = "loa1"
position = [0.5, 0, 0.2]
facing = -90
"""
FORMATS = ("wrl", "x3d", "x3dv", "html")


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    (tmp_path / "two.step").write_text(SCRIPT, encoding="utf-8")
    (tmp_path / "two.toml").write_text(SCENE, encoding="utf-8")
    return {"script": tmp_path / "two.step", "scene": tmp_path / "two.toml", "dir": tmp_path}


def run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def compiled(capsys, files, fmt: str, *how) -> str:
    out = files["dir"] / f"out.{fmt}"
    code, _, err = run(capsys, files["script"], *(how or ("--scene", files["scene"])), "-o", out)
    assert code == 0, err
    return out.read_text(encoding="utf-8")


@pytest.mark.parametrize("fmt", FORMATS)
def test_each_joint_is_driven_on_its_own_humanoid(capsys, files, fmt):
    chains = driven(read_back(fmt, compiled(capsys, files, fmt)))
    rotations = {target for target, field in chains if field == "rotation"}
    assert rotations == {"anna_r_shoulder", "nikos_l_shoulder"}
    timers = {chain["timer"] for chain in chains.values()}
    assert len(timers) == 1  # one clip: one Timer drives both


def test_placement_facing_and_final_pose_by_forward_kinematics(capsys, files):
    scene = read_back("wrl", compiled(capsys, files, "wrl"))
    chains = driven(scene)
    humanoids = {h.name: h for h in find_humanoids(scene)}
    assert list(humanoids) == ["anna", "nikos"]
    ends = {}
    for name, h in humanoids.items():
        pose = {}
        for (target, field), chain in chains.items():
            joint = next((j for j in h.joints.values() if j.def_name == target), None)
            if joint is not None and field == "rotation":
                x, y, z, angle = chain["keyValue"][-4:]
                pose[joint.name] = quat.from_axis_angle((x, y, z), angle)
        body = quat.from_axis_angle(h.rotation[:3], h.rotation[3])
        ends[name] = world_positions(h, pose, h.translation, body)
        assert np.allclose(h.translation, (-0.5 if name == "anna" else 0.5, 0, 0.2), atol=1e-4)
    # anna faces nikos (+X): her arm, turned to her front, points at him
    anna = ends["anna"]["r_wrist"] - ends["anna"]["r_shoulder"]
    assert np.degrees(math.acos(anna[0] / np.linalg.norm(anna))) < 5
    # nikos faces -X (facing = -90): his own left (+X) is world +Z, so left_up is up and toward +Z
    nikos = ends["nikos"]["l_wrist"] - ends["nikos"]["l_shoulder"]
    expected = np.array([0.0, 1.0, 1.0]) / math.sqrt(2)
    assert np.degrees(math.acos(nikos @ expected / np.linalg.norm(nikos))) < 8


def test_json_carries_every_member_with_its_place(capsys, files):
    data = json.loads(compiled(capsys, files, "json"))
    assert data["tracks"] == {}
    assert set(data["humanoids"]) == {"anna", "nikos"}
    assert list(data["humanoids"]["anna"]["tracks"]) == ["anna_r_shoulder"]
    assert list(data["humanoids"]["nikos"]["tracks"]) == ["nikos_l_shoulder"]
    assert data["humanoids"]["anna"]["place"]["rotation"] == [0, 1, 0, 1.5708]
    assert data["captions"][0]["text"] == "nikos: hi"


@pytest.mark.parametrize("fmt", ("wrl", "x3d"))
def test_output_validates_with_no_errors(capsys, files, fmt):
    text = compiled(capsys, files, fmt)
    if fmt == "x3d":
        assert_valid_x3d(text)
    code, out, err = run(capsys, "validate", files["dir"] / f"out.{fmt}")
    assert code == 0 and "error:" not in out and " 0 errors" in err, out + err
    # both members have the same findings (X3D: the 1.1-names warnings), nothing cast-specific
    assert sorted(line.split(": ", 2)[2].replace("'nikos'", "'anna'") for line in out.splitlines()) == \
        sorted(2 * [line.split(": ", 2)[2] for line in out.splitlines() if "'anna'" in line])


def test_repeated_a_options_stand_in_a_row(capsys, files):
    text = compiled(capsys, files, "wrl", "-a", "anna=loa1", "-a", "nikos=loa1")
    humanoids = {h.name: h for h in find_humanoids(read_back("wrl", text))}
    assert [tuple(h.translation) for h in humanoids.values()] == [(-0.5, 0.0, 0.0), (0.5, 0.0, 0.0)]
    assert "DEF step2vrml_Cast_view Viewpoint" in text


def test_one_named_avatar_is_the_plain_one_humanoid_compile(capsys, files):
    (files["dir"] / "one.step").write_text("turn(anna, r_elbow, up, fast).\n", encoding="utf-8")
    outs = []
    for avatar in ("anna=loa1", "loa1"):
        out = files["dir"] / f"one-{avatar.split('=')[0]}.wrl"
        assert run(capsys, files["dir"] / "one.step", "-a", avatar, "-o", out)[0] == 0
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_compile_script_takes_a_cast():
    from step2vrml import compile_script

    text = compile_script("turn(anna, r_elbow, up, fast), turn(bo, l_elbow, up, fast).",
                          [Place("anna", "loa1"), Place("bo", "loa1", (1, 0, 0))], format="json")
    assert {n: list(h["tracks"]) for n, h in json.loads(text)["humanoids"].items()} == \
        {"anna": ["anna_r_elbow"], "bo": ["bo_l_elbow"]}


def test_unknown_humanoid_is_a_located_error_with_did_you_mean(capsys, files):
    bad = files["dir"] / "bad.step"
    bad.write_text("turn(anna, r_elbow, up, fast),\nturn(nicos, r_elbow, up, fast).\n", encoding="utf-8")
    code, out, err = run(capsys, bad, "--scene", files["scene"], "-o", files["dir"] / "bad.wrl")
    assert code == 2 and out == ""
    assert f"{bad}:2:6: error: unknown humanoid 'nicos'; did you mean 'nikos'?" in err
    assert not (files["dir"] / "bad.wrl").exists()


@pytest.mark.parametrize("text, message", [
    ('[[humanoid]]\nname = "anna"\navatr = "loa1"\n', ":1:1: error: unknown [[humanoid]] key 'avatr'; did you mean 'avatar'?"),
    ('[[humanoid]]\nname = "anna"\navatar = "loa1"\n\n[[humanoid]]\nname = "anna"\navatar = "loa1"\n',
     ":5:1: error: two humanoids are named 'anna'"),
    (('[[humanoid]]\nname = "anna"\navatar = "loa1"\nfacing = "nikoss"\n\n[[humanoid]]\nname = "nikos"\n'
      'avatar = "loa1"\n'), ":1:1: error: humanoid 'anna': unknown facing 'nikoss'; did you mean 'nikos'?"),
    ('[[humanoid]]\nname = "Anna"\navatar = "loa1"\n', "humanoid name 'Anna' must be a lower-case word"),
    ('[[humanoid]\n', ":1:"),
])
def test_bad_scene_files(capsys, files, text, message):
    files["scene"].write_text(text, encoding="utf-8")
    code, out, err = run(capsys, files["script"], "--scene", files["scene"])
    assert code == 2 and out == "" and message in err, err
    assert "Traceback" not in err


def test_several_a_need_names_and_scene_excludes_a(capsys, files):
    code, _, err = run(capsys, files["script"], "-a", "anna=loa1", "-a", "loa1")
    assert code == 2 and "-a NAME=AVATAR" in err
    code, _, err = run(capsys, files["script"], "--scene", files["scene"], "-a", "loa1")
    assert code == 2 and "given twice" in err


def test_world_built_ins_and_h_in_a_cast():
    from step2vrml.evaluate import evaluate
    from step2vrml.step.library import stdlib_programs
    from step2vrml.step.parser import parse

    _, cast = build_cast([Place("anna", "loa1", (-0.5, 0, 0)), Place("nikos", "loa1", (0.5, 0, 0.4))],
                             load_avatar)
    text = ("do(getPosition(nikos, X, _, Z)), test(X > 0.49), test(Z > 0.39),\n"
            "turn(h, r_elbow, front, fast),\n"  # h: the first member
            "look_at(anna, nikos).\n")
    animation = evaluate(parse(text, "w.step"), cast.members, library=stdlib_programs())
    anna, nikos = animation.cast["anna"], animation.cast["nikos"]
    assert list(anna.tracks) == ["r_elbow"] and nikos.tracks == {} and nikos.body_rotation is None
    facing = quat.rotate(anna.body_rotation.rotations[-1], (0.0, 0.0, 1.0))  # her front, in the world
    assert np.allclose(facing, np.array([1.0, 0, 0.4]) / math.hypot(1.0, 0.4), atol=1e-3)
    with pytest.raises(StepError, match="unknown object 'nicos'; did you mean 'nikos'"):
        evaluate(parse("do(getPosition(nicos, X, Y, Z)).\n", "w.step"), cast.members)


def test_an_avatar_named_twice_is_read_once():
    calls = []

    def load(avatar):
        calls.append(avatar)
        return load_avatar(avatar)

    _, cast = build_cast([Place("anna", "loa1"), Place("nikos", "loa1", (1, 0, 0))], load)
    assert calls == ["loa1"]
    a, b = cast.members["anna"], cast.members["nikos"]
    assert a.node is not b.node and a.joints["l_elbow"].def_name == "anna_l_elbow"
    assert b.joints["l_elbow"].def_name == "nikos_l_elbow"


def test_the_dialogue_gallery_entry_compiles():
    from step2vrml.gallery.compiler import Workshop
    from step2vrml.gallery.manifest import load_manifest

    entry = next(e for e in load_manifest(ROOT / "gallery" / "manifest.toml") if e.id == "dialogue-greeting")
    assert entry.problem is None
    done = Workshop().compile(entry, entry.avatars[0])
    assert done.avatar == "greeting" and done.viewpoints[0] == ("step2vrml_Cast_view", "Cast_view")
    for name in ("anna", "nikos"):
        assert any(j.startswith(("r_shoulder", "r_elbow")) for j in done.animation.cast[name].tracks)
    assert {c.text.split(":")[0] for c in done.animation.captions} == {"anna", "nikos"}
    assert [p.name for p in read_scene_file(str(entry.scene))] == ["anna", "nikos"]
    with pytest.raises(StepError):  # the page's fragment is a cast: no member may be left out
        from step2vrml.emit.assemble import assemble
        from step2vrml.emit.common import EmitOptions

        scene, cast = Workshop().cast(entry.scene)
        lone = type(done.animation)(duration=1.0, tracks={}, name="x")
        assemble(scene, cast, [lone], EmitOptions(), "x3d", [])


# ---------------------------------------------------------------- in a player

_BOTH_MOVED = """(names) => {
  const scene = document.getElementById("canvas").browser.currentScene;
  return names.every(n => scene.getNamedNode(n).rotation.angle > 0.3);
}"""


@pytest.mark.browser
def test_both_humanoids_render_and_move_in_x_ite(capsys, files):
    import os

    import browserkit

    missing = browserkit.missing_requirements()
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"browser tests cannot run: {missing}")
        pytest.skip(missing)
    (files["dir"] / "arms.step").write_text(
        "par([turn(anna, r_elbow, front, time(2, second)), turn(nikos, l_elbow, front, time(2, second))]),\n"
        "wait(time(4, second)).\n", encoding="utf-8")
    out = files["dir"] / "arms.wrl"
    assert run(capsys, files["dir"] / "arms.step", "--scene", files["scene"], "-o", out)[0] == 0
    with browserkit.x_ite_stage(320, 240) as stage:
        page = stage.x_ite_page(stage.add(out))
        assert page.bound_viewpoint() == "Cast_view"
        assert page.field("anna_Humanoid", "translation") == [-0.5, 0.0, 0.2]
        assert page.field("nikos_Humanoid", "translation") == [0.5, 0.0, 0.2]
        page.page.wait_for_function(_BOTH_MOVED, arg=["anna_r_elbow", "nikos_l_elbow"],
                                    timeout=browserkit.LOAD_TIMEOUT_MS)
        assert page.field("anna_l_elbow", "rotation") == [0.0, 0.0, 1.0, 0.0]  # only the named arms move
        assert page.field("nikos_r_elbow", "rotation") == [0.0, 0.0, 1.0, 0.0]
        assert not stage.errors
