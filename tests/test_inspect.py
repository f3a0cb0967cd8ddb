"""`step2vrml inspect`: the text report (joint tree, missing joints) and the --json schema."""

from __future__ import annotations

import json
import re

import pytest

from conftest import CORPUS, MODELS, ROOT
from step2vrml.avatar import names as N
from step2vrml.avatar.loader import load_avatar
from step2vrml.cli import main
from step2vrml.commands.inspect import group_of, missing_joints

CASES = ROOT / "tests" / "cases" / "validate"
NANCY = CORPUS / "nancy" / "nancy.wrl"
CENTER = r"\(-?\d+\.\d{3}, -?\d+\.\d{3}, -?\d+\.\d{3}\)"


def inspect(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(["inspect", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def depth(humanoid, name: str) -> int:
    level, joint = 0, humanoid.joints[name]
    while joint.parent is not None:
        level, joint = level + 1, humanoid.joints[joint.parent]
    return level


def test_loa1_text_has_the_tree_and_the_missing_joint_report(capsys):
    status, out, _ = inspect(capsys, "loa1")
    assert status == 0
    humanoid = load_avatar("loa1")[1][0]
    for joint in humanoid.joints.values():  # one line per joint, indented by its depth, with its center
        pattern = rf"^    {'  ' * depth(humanoid, joint.name)}{joint.name}  {CENTER}"
        assert re.search(pattern, out, re.M), joint.name
    missing = len(N.JOINT_NAMES_11) - len(humanoid.joints)
    assert f"missing standard joints ({missing} of {len(N.JOINT_NAMES_11)} H-Anim 1.1 joints):" in out
    assert "hands (38): scripts that turn l_index1 will warn and skip" in out
    assert "face (7): scripts that turn l_eyelid_joint will warn and skip" in out
    assert "level of articulation: 1 (LOA 2 also needs" in out
    assert "version: 1.1 (H-Anim 1.1, VRML97 Humanoid/Joint PROTOs)" in out


def test_nancy_text(capsys):
    status, out, _ = inspect(capsys, str(NANCY))
    assert status == 0
    lines = out.splitlines()
    assert lines[0] == f"{NANCY}: 1 humanoid"
    assert "humanoid 'nancy'" in lines
    assert "    HumanoidRoot  (-0.004, 0.855, 0.000)" in lines
    assert "      vl1  (-0.004, 1.070, -0.028)  segment l1" in lines
    assert "        vc4  (0.000, 1.430, -0.046)  segment c4" in lines
    assert "    authorName = Cindy Ballreich" in lines
    assert "  level of articulation: 0 (LOA 1 also needs vl5)" in lines
    assert "  sites: none" in lines
    assert "  viewpoints (4):" in lines
    assert "  missing standard joints (77 of 94 H-Anim 1.1 joints):" in lines
    spine = "    spine (22): scripts that turn vl5 will warn and skip; 'spine', 'torso' and 'back' use vl1"
    assert spine in lines


def test_full_2_0_humanoid_misses_nothing(capsys):
    status, out, _ = inspect(capsys, str(CORPUS / "hier2x3d" / "Humanoid4.x3d"))
    assert status == 0
    assert "  missing standard joints: none (all 146 H-Anim 2.0 joints are present)" in out
    assert "    humanoid_root [HumanoidRoot]  (0.000, 0.824, 0.028)  segment sacrum" in out
    assert "  level of articulation: 4" in out


def test_several_humanoids_are_all_listed(capsys):
    status, out, _ = inspect(capsys, str(CASES / "two_humanoids.wrl"))
    assert status == 0
    assert out.splitlines()[0].endswith(": 2 humanoids")
    assert "humanoid 'ann'" in out and "humanoid 'bob'" in out
    status, out, _ = inspect(capsys, "--json", str(CASES / "two_humanoids.wrl"))
    assert [h["name"] for h in json.loads(out)["humanoids"]] == ["ann", "bob"]


def check_schema(data: dict) -> None:
    assert set(data) == {"file", "humanoids"} and data["humanoids"]
    for h in data["humanoids"]:
        assert {"name", "version", "flavour", "loa", "info", "joints", "segments", "sites", "viewpoints",
                "missing"} <= set(h)
        assert isinstance(h["name"], str) and isinstance(h["version"], str) and isinstance(h["loa"], int)
        assert h["flavour"] in ("1.1", "2.0") and isinstance(h["info"], dict)
        names = [j["name"] for j in h["joints"]]
        assert h["joints"][0]["parent"] is None
        for j in h["joints"]:
            assert set(j) == {"name", "canonical", "def", "center", "parent"}
            assert isinstance(j["canonical"], str) and (j["def"] is None or isinstance(j["def"], str))
            assert len(j["center"]) == 3 and all(type(v) is float and round(v, 4) == v for v in j["center"])
            assert j["parent"] is None or j["parent"] in names
        for s in h["segments"]:
            assert set(s) == {"name", "def", "joint"} and s["joint"] in names
        for s in h["sites"]:
            assert set(s) == {"name", "def", "segment", "joint", "position"} and len(s["position"]) == 3
        for v in h["viewpoints"]:
            assert set(v) == {"description", "def", "position", "orientation"}
            assert len(v["position"]) == 3 and len(v["orientation"]) == 4
        assert all(isinstance(n, str) and n not in names for n in h["missing"])


@pytest.mark.parametrize("avatar", [str(CORPUS / "hier2x3d" / "Humanoid1.x3d"), "default",
                                    str(MODELS / "default.x3d")])
def test_json_schema(capsys, avatar: str):
    status, out, _ = inspect(capsys, "--json", avatar)
    assert status == 0
    data = json.loads(out)
    check_schema(data)
    humanoid = load_avatar(avatar)[1][0]
    assert [j["name"] for j in data["humanoids"][0]["joints"]] == list(humanoid.joints)
    assert data["humanoids"][0]["missing"] == missing_joints(humanoid)


def test_missing_joint_groups():
    assert [group_of(n) for n in ("l_index1", "l_midcarpal_2", "vt6", "skullbase", "temporomandibular",
                                  "l_shoulder", "l_tarsometatarsal_1")] == [
        "hands", "hands", "spine", "spine", "face", "body", "body"]


def test_unusable_avatars_exit_2(capsys, tmp_path):
    status, _, err = inspect(capsys, str(CASES / "no_humanoid.wrl"))
    assert status == 2 and "has no H-Anim humanoid" in err
    status, _, err = inspect(capsys, str(tmp_path / "missing.wrl"))
    assert status == 2 and "no such file" in err


def test_version_left_to_the_proto_default_is_read_from_the_declaration(capsys):
    """castle's tovrmlx3d writes 1.1 PROTOs as ProtoDeclares and omits version in the instance."""
    status, out, _ = inspect(capsys, "--json", str(ROOT / "tests" / "cases" / "convert" / "castle_protos.x3d"))
    assert status == 0
    assert json.loads(out)["humanoids"][0]["version"] == "1.1"
