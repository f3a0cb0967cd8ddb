"""Tests of the shipped avatars (hanim_models/): generator, geometry, files, validity, and X_ITE playing them."""

from __future__ import annotations

import importlib
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from conftest import MODELS, ROOT, SCHEMAS
from step2vrml.avatar import names
from step2vrml.avatar.humanoid import find_humanoids
from step2vrml.avatar.loader import load_scene
from step2vrml.avatar.scene import Node, Use
from step2vrml.avatar.validate import validate_file

KEYS = ("default", "second", "loa1")
FILES = [f"{key}{suffix}" for key in KEYS for suffix in (".wrl", ".x3d")]
FINGER_JOINTS = {f"{s}_thumb{i}" for s in "lr" for i in (1, 2, 3)} | {
    f"{s}_{f}{i}" for s in "lr" for f in ("index", "middle", "ring", "pinky") for i in range(4)}
FACE_JOINTS = set(names.FACE)
VIEWS = ["Front_view", "Side_view", "Top_view", "Inclined_view", "Best_view"]


def _helpers():
    """The generator's modules (they live next to generate.py, not in the package)."""
    if str(MODELS) not in sys.path:
        sys.path.insert(0, str(MODELS))
    dont_write = sys.dont_write_bytecode
    sys.dont_write_bytecode = True  # keep __pycache__ out of the shipped data folder
    try:
        return {name: importlib.import_module(name)
                for name in ("skeleton", "geometry", "parts", "bodies", "scenes", "generate")}
    finally:
        sys.dont_write_bytecode = dont_write


@pytest.fixture(scope="module")
def gen():
    return _helpers()


@pytest.fixture(scope="module")
def bodies(gen):
    return {key: make() for key, make in gen["bodies"].BODIES.items()}


_SCENES: dict[str, object] = {}


def scene_of(name: str):
    if name not in _SCENES:
        _SCENES[name] = load_scene(MODELS / name)
    return _SCENES[name]


def humanoid_of(name: str):
    humanoids = find_humanoids(scene_of(name))
    assert len(humanoids) == 1
    return humanoids[0]


# ---------------------------------------------------------------- skeleton and geometry


def test_default_skeleton_uses_the_published_joint_centers(gen):
    joints = {j.name: j for j in gen["skeleton"].full_skeleton()}
    # H-Anim suggested centers (symmetrised): sacroiliac as published, hips/shoulders averaged L/R.
    assert joints["sacroiliac"].center == (0.0, 0.9149, 0.0016)
    assert joints["l_hip"].center == pytest.approx((0.0956, 0.9148, 0.0014))
    assert joints["l_shoulder"].center == pytest.approx((0.1968, 1.4392, -0.0356))
    assert joints["skullbase"].center == (0.0, 1.6209, 0.0236)


def test_skeleton_is_symmetric_and_parents_come_first(gen):
    joints = gen["skeleton"].full_skeleton()
    by_name = {j.name: j for j in joints}
    seen: set[str] = set()
    for j in joints:
        assert j.parent is None or j.parent in seen, f"{j.name} comes before its parent"
        seen.add(j.name)
        if j.name.startswith("l_"):
            mirror = by_name["r_" + j.name[2:]]
            x, y, z = j.center
            assert mirror.center == pytest.approx((-x, y, z))


@pytest.mark.parametrize("side, outward", [("l", 1.0), ("r", -1.0)])
def test_hand_rests_flat_palm_to_thigh_fingers_down_thumb_forward(gen, side, outward):
    joints = {j.name: np.array(j.center) for j in gen["skeleton"].full_skeleton()}
    tips = gen["skeleton"].fingertips()
    wrist = joints[f"{side}_wrist"]
    for finger in ("index", "middle", "ring", "pinky"):
        chain = [joints[f"{side}_{finger}{i}"] for i in range(4)] + [tips[f"{side}_{finger}"]]
        ys = [p[1] for p in chain]
        assert ys == sorted(ys, reverse=True), f"{finger} does not point down"
        assert all(abs(p[0] - wrist[0]) < 1e-9 for p in chain), "a flat hand keeps the fingers in the palm plane"
    # thumb forward of the index finger, index forward of the pinky (palm faces the body)
    assert tips[f"{side}_thumb"][2] > tips[f"{side}_index"][2] > tips[f"{side}_pinky"][2]
    # the thumb is never on the thigh's side of the palm by more than a few mm
    assert outward * (tips[f"{side}_thumb"][0] - wrist[0]) > -0.01


def test_hand_dimensions_are_anthropometric(gen):
    joints = {j.name: np.array(j.center) for j in gen["skeleton"].full_skeleton()}
    tip = gen["skeleton"].fingertips()["l_middle"]
    palm = np.linalg.norm(joints["l_middle1"] - joints["l_wrist"])
    hand = np.linalg.norm(tip - joints["l_wrist"])
    assert 0.09 <= palm <= 0.11
    assert 0.18 <= hand <= 0.21


def _phalanx_axis(parts, segment):
    """(start, end, radius) of the rod of one phalanx segment."""
    rods = [p for p in parts[segment] if type(p).__name__ == "Rod"]
    assert len(rods) == 1
    rod = rods[0]
    axis = rod.rotation[:, 1] * rod.radii[1]
    return rod.center - axis, rod.center + axis, max(rod.radii[0], rod.radii[2])


def _segment_distance(a0, a1, b0, b1, samples=40):
    ts = np.linspace(0, 1, samples)
    pa = a0 + np.outer(ts, a1 - a0)
    pb = b0 + np.outer(ts, b1 - b0)
    return float(np.min(np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)))


@pytest.mark.parametrize("part", ["proximal", "middle", "distal"])
def test_fingers_are_visibly_separate(bodies, part):
    parts = bodies["default"].parts
    fingers = ["index", "middle", "ring", "pinky"]
    for side in "lr":
        for a, b in zip(fingers, fingers[1:]):
            a0, a1, ra = _phalanx_axis(parts, f"{side}_{a}_{part}")
            b0, b1, rb = _phalanx_axis(parts, f"{side}_{b}_{part}")
            gap = _segment_distance(a0, a1, b0, b1) - ra - rb
            assert gap > 0.002, f"{side} {a}/{b} {part} phalanges touch (gap {gap * 1000:.1f} mm)"


def test_each_finger_joint_carries_its_own_phalanx(bodies):
    body = bodies["default"]
    for spec in body.joints:
        if spec.name in FINGER_JOINTS:
            assert body.parts[spec.segment], f"{spec.segment} has no shape"
    for segment in ("l_index_proximal", "l_index_middle", "l_index_distal", "r_thumb_distal"):
        joint = next(j for j in body.joints if j.segment == segment)
        ball = next(p for p in body.parts[segment] if type(p).__name__ == "Ellipsoid")
        assert np.allclose(ball.center, joint.center), "each phalanx has a ball on its own pivot"


def test_meshes_face_outward(bodies):
    geometry = _helpers()["geometry"]
    for body in bodies.values():
        for segment, parts in body.parts.items():
            for part in parts:
                if isinstance(part, geometry.Mesh) and part.solid:
                    assert geometry.mesh_volume(part) > 0, f"{body.key}: a mesh of {segment} is inside out"


@pytest.mark.parametrize("segment, joint, material", [
    ("l_eyeball", "l_eyeball_joint", "eye_white"), ("r_eyeball", "r_eyeball_joint", "eye_white"),
    ("l_eyebrow", "l_eyebrow_joint", "brow"), ("r_eyebrow", "r_eyebrow_joint", "brow"),
    ("l_eyelid", "l_eyelid_joint", "skin"), ("jaw", "temporomandibular", "lips"),
])
def test_face_features_ride_on_their_joints(bodies, segment, joint, material):
    body = bodies["default"]
    spec = next(j for j in body.joints if j.name == joint)
    assert spec.segment == segment
    assert any(p.material == material for p in body.parts[segment])


def test_eyes_are_centered_on_the_eyeball_joints(bodies):
    body = bodies["default"]
    for side in "lr":
        joint = next(j for j in body.joints if j.name == f"{side}_eyeball_joint")
        white = next(p for p in body.parts[f"{side}_eyeball"] if p.material == "eye_white")
        assert np.allclose(white.center, joint.center)


def test_axis_angle_round_trips(gen):
    g = gen["geometry"]
    rng = np.random.default_rng(7)
    for _ in range(50):
        axis = g.unit(rng.normal(size=3))
        angle = float(rng.uniform(0.0, np.pi))
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        r = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        x, y, z, a = g.axis_angle(r)
        k2 = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
        r2 = np.eye(3) + np.sin(a) * k2 + (1 - np.cos(a)) * k2 @ k2
        assert np.allclose(r, r2, atol=1e-9)


def test_second_body_has_other_proportions_not_a_uniform_scale(bodies):
    d, s = bodies["default"], bodies["second"]

    def centers(body):
        return {j.name: np.array(j.center) for j in body.joints}

    cd, cs = centers(d), centers(s)
    assert 1.57 <= s.height <= 1.63
    leg = lambda c: c["l_hip"][1] - c["l_ankle"][1]  # noqa: E731
    shoulders = lambda c: c["l_shoulder"][0] - c["r_shoulder"][0]  # noqa: E731
    assert leg(cs) / s.height < leg(cd) / d.height - 0.01  # shorter legs for its height
    assert shoulders(cs) / s.height > shoulders(cd) / d.height + 0.02  # broader
    assert [j.name for j in s.joints] == [j.name for j in d.joints]
    assert cs["l_ankle"][1] > 0  # feet still on the ground: soles at y = 0, ankles above


# ---------------------------------------------------------------- the generated files


def test_generator_is_deterministic(gen):
    first = gen["generate"].render_all()
    second = gen["generate"].render_all()
    assert first == second
    assert sorted(first) == sorted(FILES)


def test_committed_files_are_up_to_date():
    result = subprocess.run([sys.executable, str(MODELS / "generate.py"), "--check"],
                            capture_output=True, text=True, cwd=ROOT, timeout=120,
                            env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("name", FILES)
def test_file_is_small(name):
    assert (MODELS / name).stat().st_size < 300 * 1024


@pytest.mark.parametrize("name", FILES)
def test_file_parses_with_our_readers(name):
    scene = scene_of(name)
    assert scene.encoding == ("vrml97" if name.endswith(".wrl") else "x3d")
    humanoid = humanoid_of(name)
    assert humanoid.version == ("1.1" if name.endswith(".wrl") else "2.0")


@pytest.mark.parametrize("name", [f for f in FILES if f.endswith(".wrl")])
def test_vrml_declares_the_hanim_protos(name):
    assert set(scene_of(name).protos()) == {"Humanoid", "Joint", "Segment", "Site", "Displacer"}
    assert (MODELS / name).read_text(encoding="utf-8").startswith("#VRML V2.0 utf8\n")


@pytest.mark.parametrize("name", [f for f in FILES if f.startswith(("default", "second"))])
def test_full_bodies_have_all_signing_joints(name):
    joints = set(humanoid_of(name).joints)
    assert FINGER_JOINTS <= joints and len(FINGER_JOINTS) == 38
    assert FACE_JOINTS <= joints
    assert names.LOA_11[2] <= joints  # every H-Anim 1.1 LOA 2 joint
    assert {"vl5", "vt1", "vc7", "skullbase", "l_sternoclavicular", "r_acromioclavicular"} <= joints
    assert len(joints) == 79


@pytest.mark.parametrize("name", ["loa1.wrl", "loa1.x3d"])
def test_loa1_has_exactly_the_17_joints(name):
    joints = set(humanoid_of(name).joints)
    assert joints == set(names.LOA_11[1]) and len(joints) == 17
    assert names.level_of_articulation(joints) == 1


@pytest.mark.parametrize("name", FILES)
def test_names_are_hanim_11_and_defs_are_prefixed(name):
    h = humanoid_of(name)
    segment_names = set(names.SEGMENTS_11.values())
    for joint in h.joints.values():
        assert joint.name in names.PARENTS_11, joint.name
        assert joint.def_name == "hanim_" + joint.name
    for segment in h.segments.values():
        assert segment.name in segment_names, segment.name
        assert segment.def_name == "hanim_" + segment.name
    for site in h.sites.values():
        assert site.def_name == "hanim_" + site.name
        assert names.site_kind(site.name) in ("end effector", "application")


@pytest.mark.parametrize("name", FILES)
def test_joint_tree_follows_the_hanim_11_hierarchy(name):
    h = humanoid_of(name)
    present = set(h.joints)
    for joint in h.joints.values():
        expected = names.PARENTS_11[joint.name]
        while expected is not None and expected not in present:
            expected = names.PARENTS_11[expected]
        assert joint.parent == expected, f"{joint.name} hangs on {joint.parent}, not {expected}"


@pytest.mark.parametrize("name", FILES)
def test_rest_pose_and_joint_nodes(name):
    for node in scene_of(name).nodes():
        if node.type in ("Joint", "HAnimJoint"):
            assert set(node.fields) <= {"name", "center", "children"}
            kids = node.fields["children"].nodes if "children" in node.fields else []
            segments = [k for k in kids if isinstance(k, Node) and k.type.endswith("Segment")]
            assert len(segments) <= 1 and (not segments or kids[0] is segments[0]), "Segment first in children"


@pytest.mark.parametrize("name", FILES)
def test_humanoid_lists_everything_once(name):
    h = humanoid_of(name)
    humanoid = h.node
    for field, kind in (("joints", "Joint"), ("segments", "Segment"), ("sites", "Site")):
        listed = [u.name for u in humanoid.fields[field].nodes if isinstance(u, Use)]
        assert len(listed) == len(set(listed)) == len(getattr(h, field))
        assert all(n.startswith("hanim_") for n in listed)


@pytest.mark.parametrize("name", FILES)
def test_standard_viewpoints_and_navigation(name):
    h = humanoid_of(name)
    assert [v.description for v in h.viewpoints] == VIEWS
    nav = [n for n in scene_of(name).nodes() if n.type == "NavigationInfo"]
    assert len(nav) == 1 and nav[0].fields["type"].items == ["EXAMINE", "ANY"]


@pytest.mark.parametrize("name, height", [(f, 1.60 if f.startswith("second") else 1.75) for f in FILES])
def test_height_and_info(name, height):
    h = humanoid_of(name)
    assert float(h.info["height"]) == pytest.approx(height, abs=0.005)
    assert h.sites["skull_tip"].position[1] == pytest.approx(height, abs=0.01)
    for tag in ("authorName", "copyright", "gender", "usageRestrictions"):
        assert tag in h.info
    joints = np.array([j.center for j in h.joints.values()])
    assert joints[:, 1].min() > 0.0  # everything above the ground the feet stand on


@pytest.mark.parametrize("name", [f for f in FILES if not f.startswith("loa1")])
def test_finger_tip_sites(name):
    h = humanoid_of(name)
    for side in "lr":
        for finger in ("thumb", "index", "middle", "ring", "pinky"):
            site = h.sites[f"{side}_{finger}_distal_tip"]
            assert site.segment == f"{side}_{finger}_distal"
            last = h.joint(f"{side}_{finger}3")
            assert 0.015 < np.linalg.norm(site.position - last.center) < 0.035
            assert last.segment_length == pytest.approx(float(np.linalg.norm(site.position - last.center)))


@pytest.mark.parametrize("name", FILES)
def test_our_validator_finds_no_errors(name):
    errors = [d for d in validate_file(MODELS / name) if d.severity == "error"]
    assert errors == []


@pytest.mark.parametrize("name", [f for f in FILES if f.endswith(".wrl")])
def test_vrml_files_have_no_warnings_either(name):
    assert validate_file(MODELS / name) == []


@pytest.fixture(scope="module")
def xsd():
    path = SCHEMAS / "x3d-4.0.xsd"
    if not path.is_file():
        pytest.fail(f"the X3D schema is missing: expected {path}")
    return etree.XMLSchema(etree.parse(str(path)))


@pytest.mark.parametrize("name", [f for f in FILES if f.endswith(".x3d")])
def test_x3d_validates_against_the_xsd(xsd, name):
    doc = etree.parse(str(MODELS / name))
    assert xsd.validate(doc), "\n".join(str(e) for e in xsd.error_log)


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("key", KEYS)
def test_screenshots_are_committed_and_shown(key):
    readme = (MODELS / "README.md").read_text(encoding="utf-8")
    for view in ("front", "side"):
        png = MODELS / f"{key}-{view}.png"
        assert _png_size(png) == (480, 640)
        assert f"({key}-{view}.png)" in readme


# ---------------------------------------------------------------- in a real browser


@pytest.fixture(scope="module")
def stage():
    from browserkit import missing_requirements, x_ite_stage

    problem = missing_requirements()
    if problem:
        pytest.skip(problem)
    with x_ite_stage(240, 320) as st:  # small: software WebGL draws it faster
        yield st


@pytest.mark.browser
@pytest.mark.parametrize("name", FILES)
def test_x_ite_plays_the_file(stage, name):
    before = len(stage.errors)
    page = stage.x_ite_page(stage.add(MODELS / name))
    try:
        assert page.bound_viewpoint() == "Front_view"
        h = humanoid_of(name)
        assert page.field("hanim_l_elbow", "center") == pytest.approx(list(h.joint("l_elbow").center), abs=1e-4)
        assert page.field("hanim_l_elbow", "rotation") == [0.0, 0.0, 1.0, 0.0]
        page.bind("hanim_Side_view")
        assert page.bound_viewpoint() == "Side_view"
        joint = "hanim_l_index2" if not name.startswith("loa1") else "hanim_l_wrist"
        page.set_rotation(joint, (0.0, 0.0, 1.0, 0.8))
        assert page.field(joint, "rotation") == pytest.approx([0.0, 0.0, 1.0, 0.8], abs=1e-6)
    finally:
        page.page.close()
    assert stage.errors[before:] == []
