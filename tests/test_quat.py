"""Quaternion algebra: round trips, product order, shortest arcs, slerp and hemispheres."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from step2vrml.motion import quat as Q

finite = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(finite, finite, finite).map(np.array).filter(lambda v: np.linalg.norm(v) > 1e-3)
quats = st.tuples(finite, finite, finite, finite).map(np.array).filter(lambda q: np.linalg.norm(q) > 1e-3).map(Q.normalize)
angles = st.floats(0.0, math.pi, allow_nan=False)
SETTINGS = settings(max_examples=150, deadline=None)


def _rodrigues(axis, angle, v):
    """Independent reference: Rodrigues' rotation formula."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    v = np.asarray(v, float)
    return v * math.cos(angle) + np.cross(k, v) * math.sin(angle) + k * np.dot(k, v) * (1 - math.cos(angle))


def _same_rotation(a, b, atol=1e-9):
    return np.allclose(a, b, atol=atol) or np.allclose(a, -b, atol=atol)


@pytest.mark.parametrize(
    "axis, angle, v, expected",
    [
        ((1, 0, 0), math.pi / 2, (0, 1, 0), (0, 0, 1)),  # the thesis's rotation(1,0,0,1.57): +Y to +Z
        ((0, 1, 0), math.pi / 2, (0, 0, 1), (1, 0, 0)),  # front to left about up
        ((0, 0, 1), math.pi / 2, (1, 0, 0), (0, 1, 0)),
        ((0, 0, 5), math.pi, (1, 0, 0), (-1, 0, 0)),  # axis need not be unit
    ],
)
def test_right_hand_rule(axis, angle, v, expected):
    assert np.allclose(Q.rotate(Q.from_axis_angle(axis, angle), v), expected, atol=1e-12)


def test_identity_and_degenerate_axis_angle():
    assert np.array_equal(Q.identity(), [1, 0, 0, 0])
    assert np.array_equal(Q.from_axis_angle((0, 0, 0), 1.0), Q.identity())
    assert np.array_equal(Q.from_axis_angle((1, 2, 3), 0.0), Q.identity())
    axis, angle = Q.to_axis_angle(Q.identity())
    assert axis.tolist() == [0.0, 0.0, 1.0] and angle == 0.0
    with pytest.raises(ValueError):
        Q.normalize([0, 0, 0, 0])


@SETTINGS
@given(vectors, angles)
def test_axis_angle_round_trip(axis, angle):
    q = Q.from_axis_angle(axis, angle)
    a, t = Q.to_axis_angle(q)
    assert 0.0 <= t <= math.pi + 1e-12
    assert _same_rotation(Q.from_axis_angle(a, t), q)
    row = Q.to_axis_angle_array(q[None, :])[0]
    assert np.allclose(row[3], t) and (t < 1e-9 or np.allclose(row[:3], a))


@SETTINGS
@given(vectors, angles, vectors)
def test_rotate_matches_rodrigues(axis, angle, v):
    q = Q.from_axis_angle(axis, angle)
    assert np.allclose(Q.rotate(q, v), _rodrigues(axis, angle, v), atol=1e-9)
    assert np.allclose(Q.to_matrix(q) @ v, _rodrigues(axis, angle, v), atol=1e-9)


@SETTINGS
@given(quats)
def test_matrix_round_trip(q):
    m = Q.to_matrix(q)
    assert np.allclose(m @ m.T, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(m), 1.0)
    back = Q.from_matrix(m)
    assert back[0] >= 0 and _same_rotation(back, q)


@pytest.mark.parametrize("angle", [0.0, 1e-8, math.pi / 2, math.pi - 1e-9, math.pi])
@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, -2, 0.5)])
def test_matrix_round_trip_edge_angles(axis, angle):
    q = Q.from_axis_angle(axis, angle)
    assert _same_rotation(Q.from_matrix(Q.to_matrix(q)), q, atol=1e-7)


@SETTINGS
@given(quats, quats, vectors)
def test_mul_rotates_by_b_then_a(a, b, v):
    assert np.allclose(Q.rotate(Q.mul(a, b), v), Q.rotate(a, Q.rotate(b, v)), atol=1e-9)
    assert np.allclose(Q.mul(Q.conj(a), a), Q.identity(), atol=1e-12)


def test_mul_order_is_not_commutative():
    x = Q.from_axis_angle((1, 0, 0), math.pi / 2)
    y = Q.from_axis_angle((0, 1, 0), math.pi / 2)
    # y first then x: +Z -> +X (about Y) -> +X (about X leaves it)
    assert np.allclose(Q.rotate(Q.mul(x, y), (0, 0, 1)), (1, 0, 0), atol=1e-12)
    assert np.allclose(Q.rotate(Q.mul(y, x), (0, 0, 1)), (0, -1, 0), atol=1e-12)


@SETTINGS
@given(vectors, vectors)
@example(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1e-9, -0.5]))  # 2e-9 rad off anti-parallel: once a bare half-turn
def test_between_takes_u_to_v_the_short_way(u, v):
    q = Q.between(u, v)
    un, vn = u / np.linalg.norm(u), v / np.linalg.norm(v)
    assert np.allclose(Q.rotate(q, un), vn, atol=1e-9)
    # the shortest arc turns by exactly the angle between the directions
    assert math.isclose(Q.angle_between(Q.identity(), q), math.acos(np.clip(un @ vn, -1, 1)), abs_tol=1e-6)


@SETTINGS
@given(vectors)
def test_between_anti_parallel_is_a_half_turn_about_a_perpendicular(u):
    q = Q.between(u, -u)
    un = u / np.linalg.norm(u)
    axis, angle = Q.to_axis_angle(q)
    assert np.allclose(Q.rotate(q, un), -un, atol=1e-9)
    assert math.isclose(angle, math.pi, abs_tol=1e-9) and abs(axis @ un) < 1e-9


@pytest.mark.parametrize(
    "u, via",
    [((0, -1, 0), (0, 0, 1)), ((0, 1, 0), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((1, 0, 0), (0, 0, 1))],
)
def test_half_turn_swings_through_the_documented_side(u, via):
    halfway = Q.rotate(Q.slerp(Q.identity(), Q.between(u, np.negative(u)), 0.5), u)
    assert np.allclose(halfway, via, atol=1e-9)


def test_half_turn_follows_a_hint():
    halfway = Q.rotate(Q.slerp(Q.identity(), Q.between((0, -1, 0), (0, 1, 0), hint=(1, 0.3, 0)), 0.5), (0, -1, 0))
    assert np.allclose(halfway, (1, 0, 0), atol=1e-9)


@SETTINGS
@given(quats, quats)
def test_slerp_endpoints_and_short_way(a, b):
    assert _same_rotation(Q.slerp(a, b, 0.0), a)
    assert _same_rotation(Q.slerp(a, b, 1.0), b)
    path = Q.slerp(a, b, np.linspace(0, 1, 11))
    assert path.shape == (11, 4) and np.allclose(np.linalg.norm(path, axis=1), 1)
    steps = Q.angles_between(path[:-1], path[1:])
    total = Q.angle_between(a, b)
    assert total <= math.pi + 1e-9
    assert np.allclose(steps, total / 10, atol=1e-6)  # constant angular speed along the short arc


def test_slerp_flips_b_across_hemispheres():
    a = Q.from_axis_angle((0, 1, 0), 0.2)
    b = -Q.from_axis_angle((0, 1, 0), 0.4)
    mid = Q.slerp(a, b, 0.5)
    assert _same_rotation(mid, Q.from_axis_angle((0, 1, 0), 0.3))
    assert np.dot(mid, a) > 0


def test_angle_between_short_way():
    a = Q.from_axis_angle((0, 0, 1), 0.1)
    assert math.isclose(Q.angle_between(a, -a), 0.0, abs_tol=1e-7)
    assert math.isclose(Q.angle_between(Q.identity(), Q.from_axis_angle((0, 0, 1), 3 * math.pi / 2)), math.pi / 2)


@SETTINGS
@given(st.lists(quats, min_size=1, max_size=30), st.lists(st.booleans(), min_size=30, max_size=30))
def test_same_hemisphere(qs, flips):
    qs = np.array(qs) * np.where(flips[: len(qs)], -1.0, 1.0)[:, None]
    out = Q.same_hemisphere(qs)
    assert np.allclose(out[0], qs[0])
    assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) >= 0)
    assert all(_same_rotation(o, q) for o, q in zip(out, qs))


def _reference_normalize(q):
    """normalize() as first written, through np.linalg.norm: the fast path must match it bit for bit."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(~np.isfinite(n)) or np.any(n < Q.EPS):
        raise ValueError("cannot normalise a zero or non-finite quaternion")
    return q / n


def _reference_mul(a, b):
    aw, ax, ay, az = np.moveaxis(np.asarray(a, float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def test_fast_paths_give_the_same_bits():
    """The one-quaternion paths of normalize, mul and to_matrix (written for speed) change no output byte."""
    rng = np.random.default_rng(12)
    for _ in range(2_000):
        scale = 10.0 ** rng.integers(-5, 6)
        a, b = rng.normal(size=4) * scale, rng.normal(size=4)
        assert Q.normalize(a).tobytes() == _reference_normalize(a).tobytes()
        assert Q.mul(a, b).tobytes() == _reference_mul(a, b).tobytes()
        w, x, y, z = _reference_normalize(a)
        m = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        assert Q.to_matrix(a).tobytes() == m.tobytes()
    rows = rng.normal(size=(7, 4))
    assert Q.normalize(rows).tobytes() == _reference_normalize(rows).tobytes()
    assert Q.mul(rows, rows[0]).tobytes() == _reference_mul(rows, rows[0]).tobytes()
    for bad in ([0.0, 0, 0, 0], [np.nan, 1, 0, 0], [np.inf, 0, 0, 0], [[1.0, 0, 0, 0], [0.0, 0, 0, 0]]):
        with pytest.raises(ValueError, match="cannot normalise"):
            Q.normalize(bad)
