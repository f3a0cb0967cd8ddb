"""Forward kinematics, turning a joint to a named direction, and two-link IK on a small hand-built humanoid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from step2vrml.avatar.model import Humanoid, Joint, Site
from step2vrml.diagnostics import StepError
from step2vrml.motion import directions as D
from step2vrml.motion import ik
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
        (lambda: ik.reach(H, {}, ("l_shoulder", "r_elbow", "r_wrist"), (0, 1, 0)), "not a chain"),
        (lambda: ik.reach(H, {}, ("l_shoulder", "l_elbw", "l_wrist"), (0, 1, 0)), "did you mean 'l_elbow'"),
    ],
)
def test_bad_input_is_a_step_error(call, message):
    with pytest.raises(StepError) as err:
        call()
    assert message in str(err.value)


def test_stray_pose_key_is_a_bug_upstream():
    with pytest.raises(ValueError):
        K.world_positions(H, {"l_knee": Q.identity()})


# --- two-link IK -------------------------------------------------------------------------

coords = st.floats(-1.0, 1.0, allow_nan=False)
points = st.tuples(coords, coords, coords).map(np.array)
dirs = points.filter(lambda v: np.linalg.norm(v) > 0.1).map(_unit)
lengths = st.floats(0.1, 0.5)


def _two_link_end(sol, shoulder, u, f, rest, fore_rest):
    upper = Q.rotate(sol.shoulder_rotation, rest) * u
    fore = Q.rotate(Q.mul(sol.shoulder_rotation, sol.elbow_rotation), fore_rest) * f
    return shoulder + upper, shoulder + upper + fore


@SETTINGS
@given(points, lengths, lengths, points, dirs, st.one_of(st.none(), dirs))
def test_two_link_reaches_or_points(shoulder, u, f, target, rest, fore_rest):
    sol = ik.two_link(shoulder, u, f, target, rest, fore_rest_dir=fore_rest)
    elbow, end = _two_link_end(sol, shoulder, u, f, rest, rest if fore_rest is None else fore_rest)
    d = np.linalg.norm(target - shoulder)
    assert math.isclose(sol.distance, d) and np.all(np.isfinite(sol.shoulder_rotation))
    # 1e-6 m: nearly parallel rest directions cost a few ulps of angle in the composed rotations
    assert np.allclose(elbow, sol.elbow_position, atol=1e-6) and np.allclose(end, sol.end_position, atol=1e-6)
    on_boundary = min(abs(d - abs(u - f)), abs(d - (u + f))) < 1e-9  # floating point decides either way
    assert on_boundary or sol.reachable == (abs(u - f) <= d <= u + f)
    if sol.reachable:
        assert np.linalg.norm(end - target) < 1e-6
    elif d > u + f and not on_boundary:
        assert _deg(end - shoulder, target - shoulder) < 1e-6 and sol.elbow_angle < 1e-9
        assert _deg(elbow - shoulder, target - shoulder) < 1e-6


@SETTINGS
@given(points, lengths, lengths, points, dirs)
def test_two_link_bends_in_the_rest_target_plane(shoulder, u, f, target, rest):
    aim = target - shoulder
    normal = np.cross(rest, aim)
    if np.linalg.norm(aim) < 1e-3 or np.linalg.norm(normal) < 1e-3 * np.linalg.norm(aim):
        return  # plane undefined: covered by the degenerate tests
    sol = ik.two_link(shoulder, u, f, target, rest)
    assert abs(np.dot(_unit(normal), sol.elbow_position - shoulder)) < 1e-9
    # the elbow is on the rest direction's side of the shoulder-target line
    side = rest - np.dot(rest, _unit(aim)) * _unit(aim)
    assert np.dot(sol.elbow_position - shoulder, side) >= -1e-9
    axis, angle = Q.to_axis_angle(sol.shoulder_rotation)
    assert angle < 1e-9 or abs(np.dot(axis, _unit(normal))) > 1 - 1e-9  # turns about n = rest x target


def test_two_link_thesis_numbers():
    # u = f = 0.3, target 0.3*sqrt(2) away in front-down: a right angle at the elbow
    shoulder = np.array([0.2, 1.4, 0.0])
    target = shoulder + 0.3 * np.array([0.0, -1.0, 1.0])
    sol = ik.two_link(shoulder, 0.3, 0.3, target, (0, -1, 0))
    assert sol.reachable and math.isclose(sol.elbow_angle, math.pi / 2)
    assert np.allclose(sol.elbow_position, shoulder + (0, -0.3, 0), atol=1e-12)  # beta = gamma = 45 deg
    assert np.allclose(sol.shoulder_rotation, Q.identity(), atol=1e-12)


@pytest.mark.parametrize("offset", [(0, 0, 0), (1e-9, 0, 0)])
@pytest.mark.parametrize("u, f", [(0.3, 0.3), (0.3, 0.25)])
def test_two_link_target_at_the_shoulder(offset, u, f):
    shoulder = np.array([0.2, 1.4, 0.0])
    sol = ik.two_link(shoulder, u, f, shoulder + offset, (0, -1, 0))
    assert sol.reachable == (u == f) and sol.distance < 1e-6
    assert np.all(np.isfinite(sol.shoulder_rotation)) and np.all(np.isfinite(sol.elbow_rotation))
    assert np.allclose(sol.shoulder_rotation, Q.identity())  # the thesis's alpha = beta = 0
    assert math.isclose(sol.elbow_angle, math.pi)
    assert np.allclose(sol.end_position, shoulder + (0, f - u, 0), atol=1e-12)


def test_two_link_target_on_the_rest_line_uses_a_stable_plane():
    shoulder = np.zeros(3)
    sol = ik.two_link(shoulder, 0.3, 0.25, (0, -0.4, 0), (0, -1, 0))
    assert sol.reachable and np.linalg.norm(sol.end_position - (0, -0.4, 0)) < 1e-9
    assert sol.elbow_position[2] > 0  # the documented default side: front


def _left_pole_ok(elbow, shoulder, target):
    """The elbow's offset from the shoulder-target line points down and to the pole's side (left arm)."""
    aim = _unit(target - shoulder)
    offset = elbow - (shoulder + np.dot(elbow - shoulder, aim) * aim)
    return offset[1] < 0 and np.dot(offset, ik.ARM_POLE) > 0


targets = st.tuples(st.floats(-0.3, 0.9), st.floats(0.7, 2.0), st.floats(-0.3, 0.9)).map(np.array)
torso = st.one_of(st.just(Q.identity()), quats.map(lambda q: Q.slerp(Q.identity(), q, 0.3)))


@SETTINGS
@given(targets, torso, st.booleans())
def test_reach_on_the_humanoid(target, bend, to_tip):
    pose = {"vc7": bend, "l_wrist": Q.from_axis_angle((1, 0, 0), -0.4)}
    site = "l_hand_tip" if to_tip else None
    rots = ik.reach(H, pose, ik.LEFT_ARM, target, end_site=site)
    assert set(rots) == {"l_shoulder", "l_elbow"}
    pose.update(rots)
    pos = K.world_positions(H, pose)
    end = K.site_position(H, pose, site) if to_tip else pos["l_wrist"]
    u = np.linalg.norm(H.joints["l_elbow"].center - H.joints["l_shoulder"].center)
    rest_pose = {"l_wrist": pose["l_wrist"]}
    rest_end = K.site_position(H, rest_pose, site) if to_tip else H.joints["l_wrist"].center
    f = np.linalg.norm(rest_end - H.joints["l_elbow"].center)
    d = np.linalg.norm(target - pos["l_shoulder"])
    if abs(u - f) <= d <= u + f:
        assert np.linalg.norm(end - target) < 0.01
    elif d > u + f:
        assert _deg(end - pos["l_shoulder"], target - pos["l_shoulder"]) < 1.0


@pytest.mark.parametrize(
    "chain, target",
    [(ik.LEFT_ARM, (0.2, 1.4, 0.4)), (ik.LEFT_ARM, (0.0, 1.2, 0.3)), (ik.LEFT_ARM, (0.35, 1.0, 0.2)),
     (ik.RIGHT_ARM, (-0.2, 1.4, 0.4)), (ik.RIGHT_ARM, (0.05, 1.5, 0.3))],
)
def test_reach_drops_the_elbow_down_and_out(chain, target):
    pose = ik.reach(H, {}, chain, np.array(target))
    pos = K.world_positions(H, pose)
    sign = 1 if chain is ik.LEFT_ARM else -1
    mirror = np.array([sign, 1, 1])
    assert np.linalg.norm(pos[chain[2]] - target) < 1e-6
    assert _left_pole_ok(pos[chain[1]] * mirror, pos[chain[0]] * mirror, np.array(target) * mirror)


def test_reach_needs_a_target():
    with pytest.raises(ValueError):
        ik.reach(H, {})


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
