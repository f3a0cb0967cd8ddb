"""Joint limits: a turn the avatar's llimit/ulimit forbid reaches the nearest allowed direction, and the warning says so in degrees."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from step2vrml.avatar.loader import load_avatar
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.directions import direction
from step2vrml.motion.kinematics import rest_direction
from step2vrml.motion.limits import JointLimits, euler_xyz, nearest_allowed
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

# a left shoulder that may raise the arm sideways (Z) and swing it forward (Y) freely, but lift it
# about X only 29 degrees: the Euler clamp of front_up (a 135-degree turn about X alone) leaves the
# arm low in front, while sideways-then-forward-then-up reaches 16 degrees below front_up
LOW, HIGH = (-0.5, -1.6, -0.3), (0.5, 1.6, 1.6)


def limited(joint: str = "l_shoulder", low=LOW, high=HIGH):
    h = load_avatar("default")[1][0]
    h.joint(joint).llimit, h.joint(joint).ulimit = low, high
    return h


def run(text: str, h, filename: str = "limits.step"):
    return evaluate(parse(text, filename), h, library=stdlib_programs())


def angle(u, v) -> float:
    return math.degrees(math.acos(np.clip(np.dot(u, v) / np.linalg.norm(u) / np.linalg.norm(v), -1, 1)))


def test_euler_angles_round_trip_through_the_limit_frame_search():
    lim = JointLimits(np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0]), quat.identity())
    q = quat.normalize(quat.mul(quat.from_axis_angle((1, 0, 0), 0.3), quat.from_axis_angle((0, 1, 0), -0.2)))
    assert nearest_allowed(lim, q) is None  # inside the box: left alone
    assert np.allclose(euler_xyz(q), (0.3, -0.2, 0.0), atol=1e-9)


def test_a_forbidden_direction_reaches_the_nearest_allowed_one_not_a_clamped_euler_angle():
    h = limited()
    joint = h.joint("l_shoulder")
    anim = run("turn(h, l_shoulder, front_up, fast).", h)
    rest = rest_direction(h, joint.name)[0]
    reached = quat.rotate(anim.tracks[joint.name].rotations[-1], rest)
    off = angle(reached, direction("front_up"))
    # brute force over the allowed box (3-degree steps): nothing allowed points nearer
    axes = [np.arange(lo, hi + 1e-9, math.radians(3.0)) for lo, hi in zip(LOW, HIGH)]
    a, b, c = (g.ravel() for g in np.meshgrid(*axes, indexing="ij"))
    cos, sin = np.cos, np.sin
    v = np.stack([rest[0] * cos(c) - rest[1] * sin(c), rest[0] * sin(c) + rest[1] * cos(c),
                  np.full(c.shape, rest[2])], axis=1)  # Rz(c) rest, then Ry(b), then Rx(a)
    v = np.stack([cos(b) * v[:, 0] + sin(b) * v[:, 2], v[:, 1], -sin(b) * v[:, 0] + cos(b) * v[:, 2]], axis=1)
    v = np.stack([v[:, 0], cos(a) * v[:, 1] - sin(a) * v[:, 2], sin(a) * v[:, 1] + cos(a) * v[:, 2]], axis=1)
    best = math.degrees(float(np.min(np.arccos(np.clip(v @ direction("front_up"), -1, 1)))))
    assert off <= best + 0.5, (off, best)
    assert 10 < off < 25, off
    # the Euler clamp of the asked rotation points farther off
    from step2vrml.motion.kinematics import local_rotation_for_direction
    asked = local_rotation_for_direction(h, joint.name, direction("front_up"))
    angles = np.clip(euler_xyz(asked), LOW, HIGH)
    clamped = quat.mul(quat.mul(quat.from_axis_angle((1, 0, 0), angles[0]), quat.from_axis_angle((0, 1, 0), angles[1])),
                       quat.from_axis_angle((0, 0, 1), angles[2]))
    assert angle(quat.rotate(clamped, rest), direction("front_up")) > off + 60
    (w,) = [w for w in anim.warnings if "asked" in w.message]
    m = re.fullmatch(r"l_shoulder: asked front_up \(elevation \+45 deg, azimuth \+0 deg\), reached elevation "
                     r"[+-]\d+ deg, azimuth [+-]\d+ deg \((\d+) degrees off; the avatar's joint limits allow no "
                     r"nearer\)", w.message)
    assert m, w.message
    assert int(m.group(1)) == round(off)
    assert (w.span.file, w.span.line) == ("limits.step", 1)


def test_a_library_script_warns_at_the_users_line_with_values_not_engine_variables():
    h = limited("r_shoulder", (-0.6, -0.3, -0.3), (0.5, 0.3, 0.3))
    anim = run("say(hello),\nplace(h, right, chin, up_back, 1).", h, "phrase.step")
    found = [w for w in anim.warnings if w.message.startswith("r_shoulder: asked")]
    assert found
    for w in found:
        assert "#" not in w.message and "rotation(" in w.message and "degrees off" in w.message
        assert (w.span.file, w.span.line) == ("phrase.step", 2)


@pytest.mark.parametrize("asked", [(1.0, 0.0, 0.0, -2.0), (0.3, 0.9, 0.1, 2.6), (0.0, 0.0, 1.0, -1.2)])
def test_a_forbidden_rotation_reaches_the_nearest_allowed_rotation(asked):
    lim = JointLimits(np.array(LOW), np.array(HIGH), quat.from_axis_angle((0, 1, 0), 0.4))
    q = quat.from_axis_angle(asked[:3], asked[3])
    got = nearest_allowed(lim, q)
    a, b, c = euler_xyz(quat.mul(quat.conj(lim.frame), quat.mul(got, lim.frame)))
    wrap = lambda x: (x + math.pi) % (2 * math.pi) - math.pi
    assert any(np.all(t >= lim.low - 1e-6) and np.all(t <= lim.high + 1e-6)  # either X-Y-Z triple
               for t in (np.array([a, b, c]), wrap(np.array([a + math.pi, math.pi - b, c + math.pi]))))
    clamp = np.clip(euler_xyz(quat.mul(quat.conj(lim.frame), quat.mul(q, lim.frame))), lim.low, lim.high)
    e = quat.identity()
    for axis, a in zip(np.eye(3), clamp):
        e = quat.mul(e, quat.from_axis_angle(axis, a))
    clamped = quat.mul(lim.frame, quat.mul(e, quat.conj(lim.frame)))
    assert quat.angle_between(got, q) <= quat.angle_between(clamped, q) + 1e-6
    assert nearest_allowed(lim, q).tobytes() == got.tobytes()  # deterministic
