"""The GSL handshape library and manual alphabet: finger angles by forward kinematics, palm orientation, every avatar."""

from __future__ import annotations

import functools
import math
import re

import numpy as np
import pytest

from conftest import CORPUS
from step2vrml.avatar.loader import load_avatar
from step2vrml.motion import quat
from step2vrml.motion.kinematics import site_position, world_positions
from step2vrml.gsllexicon import GSL_DIR
from step2vrml.sign import run_program
from animkit import held_pose_at as pose_at

FINGERS = ("index", "middle", "ring", "pinky")
HAND_AVATARS = ["default", "second", str(CORPUS / "hier2x3d" / "Humanoid4.x3d")]
HANDSHAPES = re.findall(r"^hs\((\w+),", (GSL_DIR / "handshapes.step").read_text(encoding="utf-8"), re.M)
LETTERS = re.findall(r"^letter_form\((\w+), '(.)', (\w+), (\w+)\)", (GSL_DIR / "alphabet.step").read_text(encoding="utf-8"), re.M)


@functools.lru_cache(maxsize=None)
def humanoid(name: str):
    return load_avatar(name)[1][0]




def points(h, pose) -> dict:
    return world_positions(h, pose, np.zeros(3), quat.identity(), np.zeros(3))


def bend(h, pts, a: str, b: str, c: str) -> float:
    """Degrees the chain a->b->c bends at b, beyond its bend at rest."""
    def angle(p):
        u, v = p[b] - p[a], p[c] - p[b]
        return math.degrees(math.acos(np.clip(np.dot(u, v) / np.linalg.norm(u) / np.linalg.norm(v), -1, 1)))
    rest = {j.name: j.center for j in h.joints.values()}
    names = {n: h.joint(n).name for n in (a, b, c)}
    pts = {n: pts[names[n]] for n in names}
    return angle(pts) - angle({n: rest[names[n]] for n in names})


@functools.lru_cache(maxsize=None)
def handshape_poses(avatar: str) -> dict:
    """name -> joint name -> world position, each handshape held on the right hand."""
    h = humanoid(avatar)
    actions = [f"seq([speak('{n}'), handshape(h, right, {n}, 0.3), wait(0.3)])" for n in HANDSHAPES]
    anim = run_program("seq([\n" + ",\n".join(actions) + "]).\n", h)
    starts = {c.text: c.start for c in anim.captions}
    return {n: points(h, pose_at(anim, starts[n] + 0.45)) for n in HANDSHAPES}


def finger_bends(avatar: str, shape: str, side: str = "r") -> dict[str, tuple[float, float, float]]:
    h, pts = humanoid(avatar), handshape_poses(avatar)[shape]
    out = {}
    for f in FINGERS:
        j = [f"{side}_{f}{k}" for k in range(4)]
        tip_chain = (j[1], j[2], j[3])
        out[f] = (bend(h, pts, j[0], j[1], j[2]), bend(h, pts, *tip_chain),
                  bend(h, pts, j[1], j[2], j[3]))
    thumb = [f"{side}_thumb{k}" for k in (1, 2, 3)]
    out["thumb"] = (bend(h, pts, f"{side}_wrist", thumb[0], thumb[1]), bend(h, pts, *thumb), 0.0)
    return out


@pytest.mark.parametrize("avatar", HAND_AVATARS[:2])
def test_fist_bends_every_proximal_joint_past_60_degrees(avatar):
    for finger, (mcp, pip, _) in finger_bends(avatar, "fist").items():
        if finger != "thumb":
            assert mcp > 60, (finger, mcp)
            assert pip > 60, (finger, pip)


def palm_point(h, pose, pts, finger: str) -> np.ndarray:
    """The palm surface under a curled finger: halfway from its knuckle toward the wrist (along the
    wrist-middle1 line), 1.5 cm to the palm side of the bones (the default hand's half thickness)."""
    wrist, m1, k1 = (pts[h.joint(n).name] for n in ("r_wrist", "r_middle1", f"r_{finger}1"))
    normal = quat.rotate(pose.get(h.joint("r_wrist").name, quat.identity()), np.array([1.0, 0.0, 0.0]))
    return k1 + 0.5 * (wrist - m1) + 0.015 * normal  # right hand at rest: the palm faces +X


@pytest.mark.parametrize("avatar", HAND_AVATARS[:2])
@pytest.mark.parametrize("shape", ["fist", "fist_a"])
def test_closed_fists_put_every_fingertip_against_the_palm_within_2_cm(avatar, shape):
    h = humanoid(avatar)
    pose = pose_at(run_program(f"seq([handshape(h, right, {shape}, 0.3), wait(0.3)]).\n", h), 0.45)
    pts = points(h, pose)
    for finger in FINGERS:
        tip = site_position(h, pose, f"r_{finger}_distal_tip", np.zeros(3), quat.identity(), np.zeros(3))
        assert np.linalg.norm(tip - palm_point(h, pose, pts, finger)) < 0.02, (shape, finger)


@pytest.mark.parametrize("shape", ["fist", "fist_a", "e"])
def test_closed_handshapes_flex_the_knuckles_too_not_only_the_finger_joints(shape):
    # a claw (knuckles straight, tips curled) was how Α and Ε read before (issue 10)
    for finger, (mcp, pip, _) in finger_bends("default", shape).items():
        if finger != "thumb":
            assert mcp > 45 and pip > 60, (shape, finger, mcp, pip)


@pytest.mark.parametrize("avatar", HAND_AVATARS[:2])
def test_flat_hand_keeps_the_fingers_under_10_degrees(avatar):
    for finger, (mcp, pip, _) in finger_bends(avatar, "flat").items():
        if finger != "thumb":
            assert abs(mcp) < 10 and abs(pip) < 10, (finger, mcp, pip)


@pytest.mark.parametrize("avatar", HAND_AVATARS[:2])
def test_index_differs_from_the_fist_only_in_the_index(avatar):
    fist, index = finger_bends(avatar, "fist"), finger_bends(avatar, "index")
    for finger in ("middle", "ring", "pinky", "thumb"):
        assert np.allclose(fist[finger], index[finger], atol=1.0), finger
    assert fist["index"][0] - index["index"][0] > 60
    assert abs(index["index"][0]) < 10


@pytest.mark.parametrize("shape, finger, state", [
    ("v", "index", "extended"), ("v", "ring", "curled"), ("y", "pinky", "extended"), ("y", "index", "curled"),
    ("horns", "pinky", "extended"), ("horns", "middle", "curled"), ("w", "ring", "extended"),
    ("w", "pinky", "curled"), ("k", "index", "extended"), ("bent", "middle", "knuckle"),
])
def test_base_handshapes_extend_and_curl_the_right_fingers(shape, finger, state):
    mcp, pip, _ = finger_bends("default", shape)[finger]
    if state == "extended":
        assert abs(mcp) < 15 and abs(pip) < 15
    elif state == "curled":
        assert mcp > 60 and pip > 60
    else:  # draped: bent at the knuckle only
        assert mcp > 60 and abs(pip) < 20


def test_the_library_has_the_base_handshapes_of_the_references():
    required = {"flat", "fist", "index", "v", "c", "o", "claw", "bent", "pinch", "thumb_up", "spread", "y",
                "horns", "l", "hooked_v", "h", "w", "f", "k"}
    assert required <= set(HANDSHAPES)


def test_there_are_24_letters_each_citing_its_sources():
    assert len(LETTERS) == 24
    assert "".join(g for _, g, _, _ in LETTERS) == "ΑΒΓΔΕΖΗΘΙΚΛΜΝΞΟΠΡΣΤΥΦΧΨΩ"
    text = (GSL_DIR / "alphabet.step").read_text(encoding="utf-8")
    for name, glyph, _, _ in LETTERS:
        comment = re.search(rf"^% {glyph} {name}: .*Sources: (.*)\. Confidence: (.*)\.$", text, re.M)
        assert comment and re.search(r"S\d", comment.group(1)), name


@functools.lru_cache(maxsize=None)
def letter_run(avatar: str):
    h = humanoid(avatar)
    actions = [f"seq([speak('{n}'), letter(h, right, {n}, 0.3), wait(0.3)])" for n, *_ in LETTERS]
    return h, run_program("seq([\n" + ",\n".join(actions) + ", sign_rest(h)]).\n", h)


@pytest.mark.parametrize("avatar", HAND_AVATARS)
def test_every_letter_takes_its_palm_orientation(avatar):
    h, anim = letter_run(avatar)
    assert not [w for w in anim.warnings if "joint" in w.message]
    starts = {c.text: c.start for c in anim.captions}
    wrist, middle = h.joint("r_wrist").name, h.joint("r_middle1").name
    for name, _, _, palm in LETTERS:
        pts = points(h, pose_at(anim, starts[name] + 0.45))
        knuckles = pts[middle] - pts[wrist]
        knuckles /= np.linalg.norm(knuckles)
        expected = {"up": (0, 1, 0), "down": (0, -1, 0), "side": (1, 0, 0), "forward": (0, 0, 1)}[palm.split("_")[0]]
        assert np.dot(knuckles, expected) > 0.8, (name, palm, knuckles)


def test_letters_on_the_loa1_avatar_warn_naming_the_missing_finger_joints():
    h = humanoid("loa1")
    anim = run_program("letter(h, right, kappa, 0.3).\n", h)
    missing = {m.group(1) for w in anim.warnings if (m := re.search(r"has no joint '(\w+)'", w.message))}
    assert {"r_index1", "r_middle2", "r_thumb1", "r_pinky3"} <= missing
    assert "r_shoulder" in anim.tracks


def test_fingerspelling_holds_each_letter_longer_than_its_transition():
    h = humanoid("default")
    anim = run_program("fingerspell(h, right, 'Νίκος').\n", h)
    text = (GSL_DIR / "alphabet.step").read_text(encoding="utf-8")
    hold = float(re.search(r"^fingerspell_hold\(([\d.]+)\)", text, re.M).group(1))
    step = float(re.search(r"^fingerspell_transition\(([\d.]+)\)", text, re.M).group(1))
    assert hold > step
    # Ν, Ι, Κ, Ο, Σ (accent and final sigma normalised): the first letter comes from rest
    # (a distance-timed transition of 0.25-0.8 beats), the other four a transition and a hold each
    assert 4 * (step + hold) + hold + 0.25 <= anim.duration + 1e-3 <= 4 * (step + hold) + hold + 0.8 + 2e-3
    track = anim.tracks[h.joint("r_index1").name]
    assert len(track.times) >= 5


def _fitted_target(shape: str, pts: dict) -> np.ndarray:
    """Where handshapes.step's comment says the fitted thumb tip goes (default avatar, right hand)."""
    unit = lambda v: v / np.linalg.norm(v)
    if shape == "k":  # `side`: 30% along the draped middle's proximal phalanx, between it and the index
        return (pts["r_index1"] + pts["r_middle1"]) / 2 + 0.3 * (pts["r_middle2"] - pts["r_middle1"])
    # `tucked`: 40% along the middle and ring's proximal phalanges, 1.2 cm toward the wrist
    m1 = pts["r_middle1"]
    return (m1 + pts["r_ring1"]) / 2 + 0.4 * (pts["r_middle2"] - m1) + 0.012 * unit(pts["r_wrist"] - m1)


@pytest.mark.parametrize("shape", ["k", "draped3", "draped2", "index_tucked"])
def test_fitted_thumb_tips_reach_their_targets_within_15_mm(shape):
    h = humanoid("default")
    anim = run_program(f"seq([handshape(h, right, {shape}, 0.3), wait(0.3)]).\n", h)
    pose = pose_at(anim, 0.45)
    tip = site_position(h, pose, "r_thumb_distal_tip", np.zeros(3), quat.identity(), np.zeros(3))
    target = _fitted_target(shape, points(h, pose))
    assert np.linalg.norm(tip - target) < 0.015, (shape, tip, target)
    # the earlier values left the tip 5-9 cm away, sticking out of the hand
    assert np.linalg.norm(tip - points(h, pose)["r_middle1"]) < 0.035


def test_the_l_of_gamma_holds_the_thumb_near_a_right_angle_to_the_index():
    h = humanoid("default")
    pose = pose_at(run_program("seq([handshape(h, right, l, 0.3), wait(0.3)]).\n", h), 0.45)
    pts = points(h, pose)
    tip = site_position(h, pose, "r_thumb_distal_tip", np.zeros(3), quat.identity(), np.zeros(3))
    index, thumb = pts["r_index3"] - pts["r_index1"], tip - pts["r_thumb1"]
    angle = math.degrees(math.acos(np.dot(index, thumb) / np.linalg.norm(index) / np.linalg.norm(thumb)))
    assert 70 < angle < 100, angle


@pytest.mark.parametrize("avatar", HAND_AVATARS)
def test_hanging_letters_hang_in_front_of_the_chest_and_kappa_turns_its_middle_finger_sideways(avatar):
    h, anim = letter_run(avatar)
    starts = {c.text: c.start for c in anim.captions}
    j = {n: h.joint(n).name for n in ("r_shoulder", "l_shoulder", "r_wrist", "r_middle1", "r_middle2")}
    hanging = [name for name, _, _, palm in LETTERS if palm == "down_back"]
    assert {"gamma", "lambda", "pi", "tau"} <= set(hanging)
    for name in hanging:
        pts = points(h, pose_at(anim, starts[name] + 0.45))
        half = np.linalg.norm(pts[j["l_shoulder"]] - pts[j["r_shoulder"]]) / 2
        # nearer the midline than the shoulder (the forearm crosses the body instead of pointing at the viewer)
        assert abs(pts[j["r_wrist"]][0]) < 0.5 * half, (name, pts[j["r_wrist"]])
    kappa = points(h, pose_at(anim, starts["kappa"] + 0.45))
    middle = kappa[j["r_middle2"]] - kappa[j["r_middle1"]]
    middle /= np.linalg.norm(middle)
    # draped middle: forward and toward the other hand's side, not straight at the viewer
    assert middle[0] > 0.5 and middle[2] > 0.3, middle
