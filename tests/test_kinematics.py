"""Forward kinematics and turning a joint to a named direction on a small hand-built humanoid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from step2vrml.avatar.model import Humanoid, Joint, Site
from step2vrml.diagnostics import StepError
from step2vrml.motion import directions as D
from step2vrml.motion import kinematics as K
from step2vrml.motion import quat as Q

SETTINGS = settings(max_examples=120, deadline=None)

# name, parent, center; a torso joint between root and shoulders so parent frames can bend.
SKELETON = [
    ("HumanoidRoot", None, (0.0, 0.9, 0.0)),
    ("vc7", "HumanoidRoot", (0.0, 1.4, 0.0)),
    ("l_shoulder", "vc7", (0.2, 1.4, 0.0)),
    ("l_elbow", "l_shoulder", (0.2, 1.1, 0.0)),
    ("l_wrist", "l_elbow", (0.2, 0.85, 0.0)),
    ("r_shoulder", "vc7", (-0.2, 1.4, 0.0)),
    ("r_elbow", "r_shoulder", (-0.2, 1.1, 0.0)),
    ("r_wrist", "r_elbow", (-0.2, 0.85, 0.0)),
]
L_TIP = (0.2, 0.68, 0.03)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def build_humanoid() -> Humanoid:
    joints = {n: Joint(n, n, None, np.array(c), parent=p) for n, p, c in SKELETON}
    for j in joints.values():
        if j.parent:
            joints[j.parent].children.append(j.name)
    for j in joints.values():
        if j.children and j.parent is not None:  # the root keeps None: exercises the fallback
            j.rest_direction = _unit(joints[j.children[0]].center - j.center)
    joints["l_wrist"].rest_direction = _unit(np.array(L_TIP) - joints["l_wrist"].center)
    sites = {"l_hand_tip": Site("l_hand_tip", None, np.array(L_TIP), "l_hand", "l_wrist")}
    return Humanoid("tester", "1.1", {}, None, joints, sites=sites, lookup={"left_arm": "l_shoulder"})


H = build_humanoid()


def _deg(u, v) -> float:
    """Angle between two vectors in degrees (atan2: accurate near 0 and 180)."""
    u, v = _unit(u), _unit(v)
    return math.degrees(math.atan2(np.linalg.norm(np.cross(u, v)), np.dot(u, v)))


def _matrix_positions(h: Humanoid, pose) -> dict:
    """Independent reference: nested VRML Transforms as 4x4 matrices, T(c) R T(-c) per joint."""

    def local(j):
        m = np.eye(4)
        m[:3, :3] = Q.to_matrix(pose.get(j.name, Q.identity()))
        t1, t2 = np.eye(4), np.eye(4)
        t1[:3, 3], t2[:3, 3] = j.center, -np.asarray(j.center)
        return t1 @ m @ t2

    out = {}
    for j in h.joints.values():
        m, k = np.eye(4), j
        while k is not None:
            m = local(k) @ m
            k = h.joints[k.parent] if k.parent else None
        out[j.name] = (m @ np.append(j.center, 1.0))[:3]
    return out


quats = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(lambda q: np.linalg.norm(q) > 1e-2).map(Q.normalize)
poses = st.fixed_dictionaries({}, optional={n: quats for n, _, _ in SKELETON})


def test_rest_pose_is_the_model():
    pos = K.world_positions(H, {})
    rots = K.world_rotations(H, None)
    for n, _, c in SKELETON:
        assert np.allclose(pos[n], c) and np.allclose(rots[n], Q.identity())


@SETTINGS
@given(poses)
def test_positions_match_nested_transforms(pose):
    ours = K.world_positions(H, pose)
    ref = _matrix_positions(H, pose)
    for n in H.joints:
        assert np.allclose(ours[n], ref[n], atol=1e-9)


@SETTINGS
@given(poses)
def test_world_rotation_is_ancestors_then_own(pose):
    rots = K.world_rotations(H, pose)
    expected = Q.mul(Q.mul(pose.get("HumanoidRoot", Q.identity()), pose.get("vc7", Q.identity())),
                     pose.get("l_shoulder", Q.identity()))
    assert np.allclose(Q.rotate(rots["l_shoulder"], (1, 2, 3)), Q.rotate(expected, (1, 2, 3)), atol=1e-9)


def test_body_transform_goes_on_top():
    turn = Q.from_axis_angle((0, 1, 0), math.pi / 2)  # face +X
    pos = K.world_positions(H, {}, body_translation=(1, 0, 2), body_rotation=turn, root_translation=(0, 0.1, 0))
    # the left shoulder (+X) ends up at -Z after a quarter turn about up
    assert np.allclose(pos["l_shoulder"], (1 + 0.0, 1.5, 2 - 0.2), atol=1e-12)


def test_shoulder_front_points_the_upper_arm_front():
    q = K.local_rotation_for_direction(H, "l_shoulder", D.direction("front"))
    pose = {"l_shoulder": q}
    assert _deg(K.segment_direction(H, pose, "l_shoulder"), (0, 0, 1)) < 0.5
    assert np.allclose(K.world_positions(H, pose)["l_elbow"], (0.2, 1.4, 0.3), atol=1e-9)


def test_thesis_elbow_example_shoulder_front_and_elbow_front_point_the_forearm_up():
    front = D.direction("front")
    pose = {"l_shoulder": K.local_rotation_for_direction(H, "l_shoulder", front)}
    pose["l_elbow"] = K.local_rotation_for_direction(H, "l_elbow", front, pose)
    assert _deg(K.segment_direction(H, pose, "l_elbow"), (0, 1, 0)) < 0.5
    assert np.allclose(K.world_positions(H, pose)["l_wrist"], (0.2, 1.65, 0.3), atol=1e-9)
    # with the shoulder at rest the same turn points the forearm front (2.4.2)
    alone = {"l_elbow": pose["l_elbow"]}
    assert _deg(K.segment_direction(H, alone, "l_elbow"), front) < 1e-6


@pytest.mark.parametrize("name", D.BASE_DIRECTIONS + ("front_down2", "left_front2", "down_front2"))
@pytest.mark.parametrize("joint", ["l_shoulder", "r_elbow", "l_wrist", "vc7"])
def test_every_direction_is_reached_from_rest(joint, name):
    pose = {joint: K.local_rotation_for_direction(H, joint, D.direction(name))}
    assert _deg(K.segment_direction(H, pose, joint), D.direction(name)) < 1e-6


def test_direction_is_read_in_the_parent_rest_frame():
    bent = {"vc7": Q.from_axis_angle((1, 0, 0), 0.7)}
    a = K.local_rotation_for_direction(H, "l_shoulder", D.direction("left_up"))
    b = K.local_rotation_for_direction(H, "l_shoulder", D.direction("left_up"), bent)
    assert np.allclose(a, b)


@pytest.mark.parametrize("current, via", [(None, (0, 0, 1)), ("left", (1, 0, 0)), ("back", (0, 0, -1))])
def test_half_turn_swings_through_the_current_side(current, via):
    pose = {} if current is None else {"l_shoulder": K.local_rotation_for_direction(H, "l_shoulder", D.direction(current))}
    q = K.local_rotation_for_direction(H, "l_shoulder", D.direction("up"), pose)
    halfway = Q.rotate(Q.slerp(Q.identity(), q, 0.5), (0, -1, 0))
    assert np.allclose(halfway, via, atol=1e-9)


@pytest.mark.parametrize(
    "joint, source, expected",
    [("l_shoulder", "model", (0, -1, 0)), ("l_wrist", "model", _unit(np.subtract(L_TIP, (0.2, 0.85, 0)))),
     ("r_wrist", "parent", (0, -1, 0)), ("HumanoidRoot", "up", (0, 1, 0)), ("left_arm", "model", (0, -1, 0))],
)
def test_rest_direction_sources(joint, source, expected):
    d, src = K.rest_direction(H, joint)
    assert src == source and np.allclose(d, expected)
    if source != "model":
        assert K.segment_direction(H, {}, joint) is None
        assert np.allclose(K.segment_direction(H, {}, joint, fallback=True), expected)


def test_site_moves_with_its_joint():
    assert np.allclose(K.site_position(H, {}, "l_hand_tip"), L_TIP)
    pose = {"l_shoulder": K.local_rotation_for_direction(H, "l_shoulder", D.direction("left"))}
    # arm out to the left: the tip is 0.72 m out along +X, 0.03 in front
    assert np.allclose(K.site_position(H, pose, "l_hand_tip"), (0.2 + 0.72, 1.4, 0.03), atol=1e-9)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: K.local_rotation_for_direction(H, "l_sholder", (0, 0, 1)), "did you mean 'l_shoulder'"),
        (lambda: K.local_rotation_for_direction(H, "l_shoulder", (0, 0, 0)), "zero-length"),
        (lambda: K.site_position(H, {}, "l_hand_tp"), "did you mean 'l_hand_tip'"),
    ],
)
def test_bad_input_is_a_step_error(call, message):
    with pytest.raises(StepError) as err:
        call()
    assert message in str(err.value)


def test_stray_pose_key_is_a_bug_upstream():
    with pytest.raises(ValueError):
        K.world_positions(H, {"l_knee": Q.identity()})


def test_one_joints_position_is_the_whole_skeletons_to_the_bit(humanoid):
    rng = np.random.default_rng(7)
    pose = {name: Q.normalize(rng.normal(size=4)) for name in list(humanoid.joints)[::3]}
    body = ((0.1, -0.2, 0.3), Q.normalize([0.9, 0.1, 0.3, -0.2]), (0.0, 0.05, 0.01))
    every = K.world_positions(humanoid, pose, *body)
    for name in humanoid.joints:
        assert K.joint_world_position(humanoid, pose, name, *body).tobytes() == every[name].tobytes()
    assert K.chain_from_root(humanoid, "r_wrist")[-3:] == ["r_shoulder", "r_elbow", "r_wrist"]


@pytest.mark.parametrize("bad", [[0, 0, 0, 0], [np.nan, 1, 0, 0], [np.inf, 0, 0, 0],
                                 [[1, 0, 0, 0], [0, 0, 0, 0]], [[1, 0, 0, 0], [np.nan, 0, 0, 0]]])
def test_normalize_refuses_zero_and_non_finite_quaternions(bad):
    with pytest.raises(ValueError):
        Q.normalize(bad)
    assert Q.normalize(np.zeros((0, 4))).shape == (0, 4)
