"""Humanoid model extraction, H-Anim names and the avatar loader, on the corpus and on small built files."""

from __future__ import annotations

import gzip
import shutil
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from conftest import CORPUS
from step2vrml.avatar import loader, names
from step2vrml.avatar.humanoid import find_humanoids, rotation_matrix
from step2vrml.avatar.loader import load_avatar, shipped_avatars
from step2vrml.avatar.model import Humanoid
from step2vrml.avatar.x3d_reader import parse_x3d
from step2vrml.diagnostics import StepError

# Counted once from the files (joints, segments, sites, viewpoints, LOA, root name).
CORPUS_FACTS = {
    "nancy/nancy.wrl": (17, 16, 0, 4, 0, "HumanoidRoot"),
    "hier2x3d/Humanoid1.x3d": (18, 13, 69, 0, 1, "humanoid_root"),
    "hier2x3d/Humanoid4.x3d": (146, 119, 92, 0, 4, "humanoid_root"),
    "hier2x3d/Humanoid2NoSegSite.x3dv": (71, 0, 0, 0, 2, "humanoid_root"),
    "hier2x3d/HAnimModelHandLeft.x3d": (24, 23, 0, 0, 0, "humanoid_root"),
}


@lru_cache(maxsize=None)
def corpus_humanoid(relative: str) -> Humanoid:
    _scene, humanoids = load_avatar(str(CORPUS / relative))
    assert len(humanoids) == 1
    return humanoids[0]


X3D_MINI = """<X3D profile='Immersive' version='4.0'><Scene>
  <HAnimHumanoid DEF='hanim_mini' name='mini' version='2.0' info='"authorName=Test" "gender=none"'>
    <HAnimJoint DEF='hanim_humanoid_root' name='humanoid_root' center='0 0.9 0' containerField='skeleton'>
      <HAnimJoint DEF='hanim_l_shoulder' name='l_shoulder' center='0.2 1.4 0'>
        <HAnimJoint DEF='hanim_l_elbow' name='l_elbow' center='0.2 1.1 0'>
          <HAnimSegment DEF='hanim_l_forearm' name='l_forearm'>
            <HAnimSite DEF='hanim_l_forearm_tip' name='l_forearm_tip' translation='0.2 0.85 0'/>
          </HAnimSegment>
        </HAnimJoint>
      </HAnimJoint>
    </HAnimJoint>
    <HAnimJoint USE='hanim_humanoid_root' containerField='joints'/>
    <HAnimJoint USE='hanim_l_shoulder' containerField='joints'/>
    <HAnimJoint USE='hanim_l_elbow' containerField='joints'/>
  </HAnimHumanoid>
</Scene></X3D>
"""


# ------------------------------------------------------------------ the corpus


@pytest.mark.parametrize("relative", sorted(CORPUS_FACTS))
def test_corpus_counts(relative):
    joints, segments, sites, viewpoints, loa, root = CORPUS_FACTS[relative]
    h = corpus_humanoid(relative)
    assert (len(h.joints), len(h.segments), len(h.sites), len(h.viewpoints)) == (joints, segments, sites, viewpoints)
    assert names.level_of_articulation(h.joints) == loa
    assert h.root is not None and h.root.name == root
    assert [j.name for j in h.joints.values() if j.parent is None] == [root]


@pytest.mark.parametrize("relative", sorted(CORPUS_FACTS))
def test_tree_is_consistent(relative):
    h = corpus_humanoid(relative)
    for joint in h.joints.values():
        for child in joint.children:
            assert h.joints[child].parent == joint.name
        if joint.parent is not None:
            assert joint.name in h.joints[joint.parent].children
        assert joint.node is not None and joint.span is not None
    for segment in h.segments.values():
        assert segment.joint in h.joints
    for site in h.sites.values():
        assert site.joint in h.joints and site.segment in h.segments


@pytest.mark.parametrize("relative", sorted(CORPUS_FACTS))
def test_rest_geometry(relative):
    h = corpus_humanoid(relative)
    with_direction = [j for j in h.joints.values() if j.rest_direction is not None]
    assert len(with_direction) >= len(h.joints) // 2
    for joint in with_direction:
        assert np.isclose(np.linalg.norm(joint.rest_direction), 1.0)
        assert joint.segment_length is not None and joint.segment_length > 0
    for joint in h.joints.values():
        assert (joint.rest_direction is None) == (joint.segment_length is None)


@pytest.mark.parametrize("relative", ["nancy/nancy.wrl", "hier2x3d/Humanoid1.x3d", "hier2x3d/Humanoid4.x3d"])
def test_rest_directions_point_the_standard_way(relative):
    h = corpus_humanoid(relative)
    down, up = np.array([0, -1, 0]), np.array([0, 1, 0])
    for name in ("l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_hip", "r_hip", "l_knee", "r_knee"):
        assert h.joint(name).rest_direction @ down > 0.9, name
    assert h.joint("HumanoidRoot").rest_direction @ up > 0.9
    assert h.joint("spine").rest_direction @ up > 0.9
    # arm lengths: upper arm ~0.3 m in all three, measured from the files
    assert 0.25 < h.joint("l_shoulder").segment_length < 0.35


def test_humanoid4_hierarchy_is_the_standard_one():
    h = corpus_humanoid("hier2x3d/Humanoid4.x3d")
    assert list(h.joints) == list(names.JOINT_NAMES_20)
    for joint in h.joints.values():
        assert joint.parent == names.PARENTS_20[joint.name]
        assert names.standard_parent(joint.name) == (names.canonical_name(joint.parent) if joint.parent else None)


@pytest.mark.parametrize("relative, script_name, file_name", [
    ("hier2x3d/Humanoid4.x3d", "l_wrist", "l_radiocarpal"),
    ("hier2x3d/Humanoid4.x3d", "l_index0", "l_carpometacarpal_2"),
    ("hier2x3d/Humanoid4.x3d", "l_index1", "l_metacarpophalangeal_2"),
    ("hier2x3d/Humanoid4.x3d", "r_pinky3", "r_carpal_distal_interphalangeal_5"),
    ("hier2x3d/Humanoid4.x3d", "l_thumb1", "l_carpometacarpal_1"),
    ("hier2x3d/Humanoid4.x3d", "l_thumb3", "l_carpal_interphalangeal_1"),
    ("hier2x3d/Humanoid4.x3d", "r_ankle", "r_talocrural"),
    ("hier2x3d/Humanoid4.x3d", "HumanoidRoot", "humanoid_root"),
    ("hier2x3d/Humanoid4.x3d", "l_radiocarpal", "l_radiocarpal"),
    ("hier2x3d/Humanoid4.x3d", "left_arm", "l_shoulder"),
    ("hier2x3d/Humanoid4.x3d", "right_forearm", "r_elbow"),
    ("hier2x3d/Humanoid4.x3d", "left_hand", "l_radiocarpal"),
    ("hier2x3d/Humanoid4.x3d", "left_index", "l_metacarpophalangeal_2"),
    ("hier2x3d/Humanoid4.x3d", "head", "skullbase"),
    ("hier2x3d/Humanoid4.x3d", "neck", "vc4"),
    ("hier2x3d/Humanoid4.x3d", "spine", "vl1"),
    ("hier2x3d/Humanoid4.x3d", "root", "humanoid_root"),
    ("hier2x3d/Humanoid4.x3d", "l_midcarpal_2", "l_midcarpal_2"),
    ("hier2x3d/Humanoid1.x3d", "spine", "vl5"),  # the nearest spine joint it has
    ("hier2x3d/Humanoid1.x3d", "left_leg", "l_hip"),
    ("nancy/nancy.wrl", "humanoid_root", "HumanoidRoot"),  # a 2.0 name on a 1.1 avatar
    ("nancy/nancy.wrl", "l_radiocarpal", "l_wrist"),
    ("nancy/nancy.wrl", "neck", "vc4"),
    ("nancy/nancy.wrl", "spine", "vl1"),
    ("nancy/nancy.wrl", "right_thigh", "r_hip"),
    ("hier2x3d/HAnimModelHandLeft.x3d", "left_hand", "l_radiocarpal"),
    ("hier2x3d/HAnimModelHandLeft.x3d", "l_middle2", "l_carpal_proximal_interphalangeal_3"),
])
def test_script_names_resolve(relative, script_name, file_name):
    joint = corpus_humanoid(relative).joint(script_name)
    assert joint is not None and joint.name == file_name


@pytest.mark.parametrize("relative, script_name", [
    ("hier2x3d/Humanoid1.x3d", "neck"),  # no neck joint at all
    ("nancy/nancy.wrl", "l_index0"),  # no fingers
    ("nancy/nancy.wrl", "l_sholder"),
])
def test_absent_joints_resolve_to_none(relative, script_name):
    h = corpus_humanoid(relative)
    assert h.joint(script_name) is None
    assert script_name not in h.script_names()


def test_canonical_names_on_the_joints():
    h = corpus_humanoid("hier2x3d/Humanoid4.x3d")
    assert h.joints["l_radiocarpal"].canonical == "l_wrist"
    assert h.joints["l_carpometacarpal_2"].canonical == "l_index0"
    assert h.joints["l_midcarpal_2"].canonical == "l_midcarpal_2"
    assert h.joints["vl5"].canonical == "vl5"


def test_nancy_details():
    h = corpus_humanoid("nancy/nancy.wrl")
    assert (h.name, h.version, h.flavour, h.def_name) == ("nancy", "1.1", "1.1", "Humanoid")
    assert h.info["authorName"] == "Cindy Ballreich"
    assert h.info["humanoidVersion"] == "Nancy V1.2b"
    assert [v.description for v in h.viewpoints] == ["Inclined View", "Front View", "Side View", "Top View"]
    assert np.allclose(h.viewpoints[1].position, [0, 0.854, 2.57665])
    assert h.joints["vl1"].children == ["l_shoulder", "r_shoulder", "vc4"]
    assert h.joints["vl1"].parent == "HumanoidRoot"
    assert np.allclose(h.joints["l_knee"].center, [0.0738, 0.517, -0.0284])
    assert h.segments["l1"].joint == "vl1" and h.segments["l1"].def_name == "hanim_c7"
    assert h.joints["l_hip"].stiffness == (0.0, 0.0, 0.0) and h.joints["l_hip"].llimit is None
    assert h.joint("neck").segment_length == pytest.approx(np.linalg.norm([0, 1.54 - 1.43, -0.0409 + 0.0458]))


def test_hand_model_and_metadata_info():
    h = corpus_humanoid("hier2x3d/HAnimModelHandLeft.x3d")
    assert h.info == {"authorName": "Kwan-Hee YOO, Don Brutzman and Joe Williams"}
    assert h.root.children == ["l_radiocarpal"]
    assert h.joint("l_wrist").children == ["l_midcarpal_2", "l_midcarpal_3", "l_midcarpal_4_5"]


def test_humanoid1_sites_carry_positions():
    h = corpus_humanoid("hier2x3d/Humanoid1.x3d")
    crotch = h.sites["crotch"]
    assert np.allclose(crotch.position, [0.0034, 0.8266, 0.0257])
    assert (crotch.segment, crotch.joint) == ("pelvis", "sacroiliac")


# ------------------------------------------------------------------ built files


def test_tip_site_ends_a_chain():
    (h,) = find_humanoids(parse_x3d(X3D_MINI, "mini.x3d"))
    assert h.info == {"authorName": "Test", "gender": "none"}
    elbow = h.joint("left_forearm")
    assert elbow.name == "l_elbow" and elbow.children == []
    assert np.allclose(elbow.rest_direction, [0, -1, 0]) and elbow.segment_length == pytest.approx(0.25)
    assert h.sites["l_forearm_tip"].segment == "l_forearm"
    assert h.joint("l_shoulder").segment_length == pytest.approx(0.3)


def test_several_humanoids_and_missing_name():
    second = X3D_MINI.replace("hanim_", "two_").replace("name='mini' version='2.0' ", "")
    text = X3D_MINI.replace("</Scene>", "<Group DEF='HumanoidGroup'>" + second.split("<Scene>")[1].split("</Scene>")[0]
                            + "</Group></Scene>")
    first, other = find_humanoids(parse_x3d(text, "two.x3d"))
    assert (first.name, first.version) == ("mini", "2.0")
    assert (other.name, other.version, other.def_name) == ("", "", "two_mini")
    assert list(other.joints) == list(first.joints)
    assert other.joints["l_elbow"].def_name == "two_l_elbow"


def test_joint_centers_are_carried_through_transforms():
    text = """<X3D><Scene><HAnimHumanoid name='t' version='2.0'>
      <HAnimJoint name='humanoid_root' center='0 1 0' containerField='skeleton'>
        <Transform translation='0 0.5 0' rotation='0 0 1 1.5707963267948966'>
          <HAnimJoint name='vl5' center='1 0 0'/>
        </Transform>
      </HAnimJoint></HAnimHumanoid></Scene></X3D>"""
    (h,) = find_humanoids(parse_x3d(text, "t.x3d"))
    assert h.joints["vl5"].parent == "humanoid_root"
    assert np.allclose(h.joints["vl5"].center, [0, 1.5, 0])
    assert np.allclose(rotation_matrix((0, 0, 1, np.pi / 2)) @ [1, 0, 0], [0, 1, 0])


def test_vrml97_humanoid_via_the_vrml_reader():
    from step2vrml.avatar.vrml_reader import parse_vrml

    text = """#VRML V2.0 utf8
PROTO Joint [ exposedField SFString name "" exposedField SFVec3f center 0 0 0
              exposedField MFNode children [] ] { Transform { center IS center children IS children } }
PROTO Humanoid [ exposedField SFString name "" exposedField SFString version "1.1"
                 exposedField MFString info [] exposedField MFNode humanoidBody []
                 exposedField MFNode joints [] ] { Group { children IS humanoidBody } }
DEF Body Humanoid { name "v" info "copyright=me" humanoidBody [
  DEF hanim_HumanoidRoot Joint { name "HumanoidRoot" center 0 1 0
    children DEF hanim_vl5 Joint { name "vl5" center 0 1.2 0 } } ]
  joints [ USE hanim_HumanoidRoot USE hanim_vl5 ] }
"""
    (h,) = find_humanoids(parse_vrml(text, "v.wrl"))
    assert (h.name, h.version, h.info) == ("v", "1.1", {"copyright": "me"})  # version: the PROTO default
    assert list(h.joints) == ["HumanoidRoot", "vl5"] and h.joints["vl5"].parent == "HumanoidRoot"
    assert np.allclose(h.joint("root").rest_direction, [0, 1, 0])
    assert h.joint("spine").name == "vl5"


# ------------------------------------------------------------------ names


def test_name_tables():
    assert len(names.JOINT_NAMES_11) == 94 and len(names.JOINT_NAMES_20) == 146
    assert len(names.LOA_11[1]) == 17 and len(names.LOA_11[2]) == 71 and len(names.LOA_11[3]) == 89
    assert names.SEGMENTS_11["l_index2"] == "l_index_middle" and names.SEGMENTS_11["vc4"] == "c4"
    assert names.SEGMENTS_20["l_carpal_distal_interphalangeal_2"] == "l_carpal_distal_phalanx_2"
    assert set(names.MAP_20_TO_11.values()) <= set(names.JOINT_NAMES_11)
    assert set(names.MAP_20_TO_11) <= set(names.JOINT_NAMES_20)
    assert set(names.ALIASES.values()) <= set(names.JOINT_NAMES_11)


@pytest.mark.parametrize("name, canonical", [
    ("humanoid_root", "HumanoidRoot"), ("l_talocrural", "l_ankle"), ("r_radiocarpal", "r_wrist"),
    ("l_carpometacarpal_1", "l_thumb1"), ("l_metacarpophalangeal_1", "l_thumb2"),
    ("l_carpal_interphalangeal_1", "l_thumb3"), ("l_carpometacarpal_2", "l_index0"),
    ("l_metacarpophalangeal_2", "l_index1"), ("l_carpal_proximal_interphalangeal_2", "l_index2"),
    ("l_carpal_distal_interphalangeal_2", "l_index3"), ("r_carpometacarpal_3", "r_middle0"),
    ("r_carpal_distal_interphalangeal_4", "r_ring3"), ("l_metacarpophalangeal_5", "l_pinky1"),
    ("left_arm", "l_shoulder"), ("right_arm", "r_shoulder"), ("left_forearm", "l_elbow"),
    ("left_hand", "l_wrist"), ("left_leg", "l_hip"), ("left_thigh", "l_hip"), ("right_knee", "r_knee"),
    ("head", "skullbase"), ("neck", "vc4"), ("torso", "vl1"), ("waist", "vl1"), ("body", "HumanoidRoot"),
    ("vl1", "vl1"), ("l_shoulder", "l_shoulder"), ("x_tail", "x_tail"), ("l_midcarpal_2", "l_midcarpal_2"),
])
def test_canonical_name(name, canonical):
    assert names.canonical_name(name) == canonical


@pytest.mark.parametrize("name, parent", [
    ("HumanoidRoot", None), ("sacroiliac", "HumanoidRoot"), ("vl5", "HumanoidRoot"), ("vc7", "vt1"),
    ("skullbase", "vc1"), ("l_sternoclavicular", "vt1"), ("l_wrist", "l_elbow"), ("l_index0", "l_wrist"),
    ("l_thumb2", "l_thumb1"), ("l_metatarsal", "l_midtarsal"), ("temporomandibular", "skullbase"),
    ("l_midcarpal_2", "l_wrist"), ("l_cuneonavicular_1", "l_talocalcaneonavicular"),
    ("l_carpometacarpal_2", "l_midcarpal_2"), ("humanoid_root", None), ("left_hand", "l_elbow"),
    ("l_talocalcaneonavicular", "l_ankle"), ("x_tail", None),
])
def test_standard_parent(name, parent):
    assert names.standard_parent(name) == parent


def test_standard_joint_and_site_kinds():
    assert names.is_standard_joint("l_shoulder") and names.is_standard_joint("l_radiocarpal")
    assert not names.is_standard_joint("left_arm") and not names.is_standard_joint("x_tail")
    assert names.site_kind("l_index_distal_tip") == "end effector"
    assert names.site_kind("Front_view") == "viewpoint" and names.site_kind("x_hat") == "application"
    assert names.site_kind("crotch") is None
    assert names.standard_segment("l_hip") == "l_thigh" and names.standard_segment("l_talocrural") == "l_talus"


@pytest.mark.parametrize("joints, level", [
    ([], -1), (["HumanoidRoot"], 0), (["humanoid_root"], 0),
    (sorted(names.LOA_11[1]), 1), (sorted(names.LOA_11[1] - {"vc4"}), 1),  # 2.0 LOA 1 has no neck
    (sorted(names.LOA_11[1] - {"l_elbow"}), 0), (sorted(names.LOA_11[2]), 2),
    (names.JOINT_NAMES_11, 3), (names.JOINT_NAMES_20, 4),
])
def test_level_of_articulation(joints, level):
    assert names.level_of_articulation(joints) == level


# ------------------------------------------------------------------ loader


@pytest.fixture
def models(tmp_path, monkeypatch) -> Path:
    """A stand-in hanim_models/ folder with one small X3D avatar and one corpus VRML avatar."""
    folder = tmp_path / "hanim_models"
    folder.mkdir()
    (folder / "mini.x3d").write_text(X3D_MINI, encoding="utf-8")
    shutil.copy(CORPUS / "nancy" / "nancy.wrl", folder / "nancy.wrl")
    (folder / "notes.txt").write_text("not an avatar")
    import step2vrml.resources as resources

    monkeypatch.setattr(resources, "data_dir", lambda name: folder if name == "hanim_models" else tmp_path)
    return folder


def test_shipped_names(models):
    assert shipped_avatars() == {"mini": models / "mini.x3d", "nancy": models / "nancy.wrl"}
    _scene, (h,) = load_avatar("mini")
    assert h.name == "mini"
    with pytest.raises(StepError) as info:
        load_avatar("mnii")
    assert "no avatar named 'mnii'; did you mean 'mini'?" in str(info.value)
    assert "mini, nancy" in info.value.diagnostics[0].hint


@pytest.mark.parametrize("relative", sorted(CORPUS_FACTS))
def test_load_corpus_by_extension(relative):
    scene, humanoids = load_avatar(str(CORPUS / relative))
    assert scene.encoding == {".wrl": "vrml97", ".x3dv": "x3dv", ".x3d": "x3d"}[Path(relative).suffix]
    assert len(humanoids[0].joints) == CORPUS_FACTS[relative][0]


def test_load_sniffs_gzip_and_unknown_extensions(tmp_path):
    nancy = CORPUS / "nancy" / "nancy.wrl"
    h1 = CORPUS / "hier2x3d" / "Humanoid1.x3d"
    (tmp_path / "nancy.wrz").write_bytes(gzip.compress(nancy.read_bytes()))
    (tmp_path / "h1.x3dz").write_bytes(gzip.compress(h1.read_bytes()))
    shutil.copy(nancy, tmp_path / "nancy.avatar")
    shutil.copy(h1, tmp_path / "h1.xml")
    for name, joints in (("nancy.wrz", 17), ("h1.x3dz", 18), ("nancy.avatar", 17), ("h1.xml", 18)):
        _scene, (h,) = load_avatar(str(tmp_path / name))
        assert len(h.joints) == joints, name


def test_load_errors(tmp_path, models):
    with pytest.raises(StepError, match=r"no such file; did you mean 'mini.x3d'\?"):
        load_avatar(str(models / "mini.x3"))
    (tmp_path / "box.x3d").write_text("<X3D><Scene><Shape><Box/></Shape></Scene></X3D>")
    with pytest.raises(StepError, match="has no H-Anim humanoid"):
        load_avatar(str(tmp_path / "box.x3d"))
    with pytest.raises(StepError, match="neither X3D XML nor VRML"):
        load_avatar(str(models / "notes.txt"))
    with pytest.raises(StepError, match="not a file"):
        load_avatar(str(tmp_path))


# An X3D scene whose humanoid lives in an inlined file (X3D_MINI); nancy gets an inlined ground box.
INLINE_WRAPPER = """<X3D profile='Immersive' version='4.0'><Scene>
  <Transform translation='1 0 0'><Inline url='"http://example.com/mini.x3d" "parts/mini.x3d"'/></Transform>
</Scene></X3D>
"""


@pytest.mark.parametrize("wrapper", ["wrapper.x3d", "nancy.wrl"])
def test_load_avatar_resolves_inlines(tmp_path, wrapper):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "mini.x3d").write_text(X3D_MINI, encoding="utf-8")
    (tmp_path / "wrapper.x3d").write_text(INLINE_WRAPPER, encoding="utf-8")
    nancy = (CORPUS / "nancy" / "nancy.wrl").read_text(encoding="utf-8")
    geometry = "#VRML V2.0 utf8\nShape { geometry Box { size 0.1 0.1 0.1 } }\n"
    (tmp_path / "parts" / "ground.wrl").write_text(geometry, encoding="utf-8")
    (tmp_path / "nancy.wrl").write_text(nancy + '\nInline { url "parts/ground.wrl" }\n', encoding="utf-8")
    written = loader.load_scene(tmp_path / wrapper)
    assert any(n.type == "Inline" for n in written.nodes())
    scene, (h,) = load_avatar(str(tmp_path / wrapper))
    assert not any(n.type == "Inline" for n in scene.nodes())
    assert h.name == {"wrapper.x3d": "mini", "nancy.wrl": "nancy"}[wrapper]
    if wrapper == "nancy.wrl":
        assert any(n.type == "Box" for n in scene.nodes())


def test_a_missing_inline_holding_the_humanoid_is_reported_at_the_inline(tmp_path):
    (tmp_path / "wrapper.x3d").write_text(INLINE_WRAPPER, encoding="utf-8")
    with pytest.raises(StepError, match="no H-Anim humanoid.*1 Inline.s. were skipped") as info:
        load_avatar(str(tmp_path / "wrapper.x3d"))
    skipped = info.value.diagnostics[1]
    assert skipped.severity == "warning" and "no such file" in skipped.message
    assert (Path(skipped.span.file).name, skipped.span.line) == ("wrapper.x3d", 2)


def test_real_shipped_avatars_load():
    avatars = loader.shipped_avatars()
    for name, path in avatars.items():
        assert path.is_file()
        _scene, humanoids = load_avatar(name)
        assert humanoids and humanoids[0].root is not None, name


# ------------------------------------------------------------------ arm geometry queries (world_state.World.arm_query)

# query -> what it reads from the humanoid's rest centers; the result goes into setPosition(h, X, Y, Z)
ARM_QUERIES = {
    "get_shoulder_center(h, l, position(X, Y, Z))": lambda h: h.joint("l_shoulder").center,
    "get_shoulder_center(h, right, position(X, Y, Z))": lambda h: h.joint("r_shoulder").center,
    "get_upperarm_vector(h, l, vector(X, Y, Z))": lambda h: h.joint("l_elbow").center - h.joint("l_shoulder").center,
    "get_arm_vector(h, r, vector(X, Y, Z))": lambda h: _unit(h.joint("r_wrist").center - h.joint("r_shoulder").center),
    "get_forearm_length(h, r, X), Y = 0, Z = 0": lambda h: [np.linalg.norm(
        h.joint("r_wrist").center - h.joint("r_elbow").center), 0, 0],
}
ARM_AVATARS = ["default", "loa1", str(CORPUS / "nancy" / "nancy.wrl"),
               str(CORPUS / "hier2x3d" / "Humanoid1.x3d")]


def _unit(v):
    return v / np.linalg.norm(v)


def _run(goal: str, humanoid: Humanoid):
    from step2vrml.evaluate import evaluate  # noqa: PLC0415 - a later stage, only for these tests
    from step2vrml.step.parser import parse  # noqa: PLC0415

    return evaluate(parse(goal, "<arm>"), humanoid)


@pytest.mark.parametrize("avatar", ARM_AVATARS, ids=lambda a: Path(a).name)
@pytest.mark.parametrize("query", sorted(ARM_QUERIES))
def test_arm_queries_read_the_rest_pose_without_numpy_warnings(avatar, query):
    h = load_avatar(avatar)[1][0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a divide-by-zero RuntimeWarning fails the test
        animation = _run(f"{query}, setPosition(h, X, Y, Z).", h)
    assert np.allclose(animation.translation.positions[-1], ARM_QUERIES[query](h), atol=1e-9)


DEGENERATE_ARM = X3D_MINI.replace("center='0.2 1.1 0'>", "center='0.2 1.4 0'>").replace(
    "<HAnimSegment DEF='hanim_l_forearm'", "<HAnimJoint DEF='hanim_l_wrist' name='l_wrist' center='0.2 1.4 0'/>"
    "<HAnimSegment DEF='hanim_l_forearm'")


def test_an_arm_of_no_length_is_an_error_not_a_nan(tmp_path):
    assert DEGENERATE_ARM.count("center='0.2 1.4 0'") == 3  # shoulder, elbow and wrist at one place
    (h,) = find_humanoids(parse_x3d(DEGENERATE_ARM, "flat.x3d"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(StepError, match="get_arm_vector: the avatar's l_shoulder and l_wrist are at the same"):
            _run("get_arm_vector(h, l, vector(X, Y, Z)), setPosition(h, X, Y, Z).", h)
        animation = _run("get_shoulder_center(h, l, position(X, Y, Z)), setPosition(h, X, Y, Z).", h)
    assert np.allclose(animation.translation.positions[-1], [0.2, 1.4, 0])
