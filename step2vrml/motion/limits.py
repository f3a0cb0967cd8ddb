"""A joint's limits (llimit/ulimit, X-Y-Z angles in the limitOrientation frame) and an asked local rotation in, the nearest rotation the limits allow out.

The nearest is not the asked rotation with each Euler angle clamped: that
can swing a segment far from where it was asked to point (clamping one
angle of a shoulder turned forward and up leaves the arm held out sideways).
Instead the allowed box of Euler angles is searched for the rotation that
points the joint's segment closest to the asked direction (for a named
direction; the twist about the segment is then free and goes to the one
nearest the asked rotation), or that is closest to the asked rotation
itself (for `rotation(...)`). The search is a fixed grid over the box, then
a pattern search with a halving step from its best point: bounded
(GRID ** 3 + REFINE_STEPS * 6 evaluations) and deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import quat

GRID = 9  # grid points per Euler angle over the allowed box
REFINE_STEPS = 60  # at most this many pattern-search rounds after the grid
TOLERANCE_RAD = math.radians(0.1)  # an asked rotation this close to the box is inside it
TWIST_WEIGHT = 1e-3  # for a named direction: how much the distance to the asked rotation breaks ties


@dataclass(frozen=True)
class JointLimits:
    """Allowed local rotations of a joint: low <= (a, b, c) <= high for R = F Rx(a) Ry(b) Rz(c) F^-1."""

    low: np.ndarray  # (3,) radians
    high: np.ndarray  # (3,) radians
    frame: np.ndarray  # (4,) w x y z, unit: the limitOrientation F

    @classmethod
    def of(cls, joint) -> "JointLimits | None":
        """The joint's limits, or None when it does not give both llimit and ulimit with three values each."""
        if not joint.llimit or not joint.ulimit or len(joint.llimit) != 3 or len(joint.ulimit) != 3:
            return None
        lo, hi = np.asarray(joint.llimit, dtype=float), np.asarray(joint.ulimit, dtype=float)
        axis, angle = joint.limit_orientation[:3], joint.limit_orientation[3]
        return cls(np.minimum(lo, hi), np.maximum(lo, hi), quat.from_axis_angle(axis, angle))


def euler_xyz(q: np.ndarray) -> np.ndarray:
    """Angles (a, b, c) with q = Rx(a) Ry(b) Rz(c)."""
    m = quat.to_matrix(q)
    b = math.asin(max(-1.0, min(1.0, m[0, 2])))
    return np.array([math.atan2(-m[1, 2], m[2, 2]), b, math.atan2(-m[0, 1], m[0, 0])])


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + math.pi) % (2 * math.pi) - math.pi


def decompositions(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both X-Y-Z angle triples of q: (a, b, c) with |b| <= 90 degrees, and (a + pi, pi - b, c + pi) wrapped."""
    a, b, c = euler_xyz(q)
    return np.array([a, b, c]), _wrap(np.array([a + math.pi, math.pi - b, c + math.pi]))


def allowed(limits: JointLimits, q: np.ndarray, tolerance: float = TOLERANCE_RAD) -> bool:
    """Whether the local rotation q ((4,) w x y z) has an angle triple inside the limits."""
    local = quat.mul(quat.conj(limits.frame), quat.mul(q, limits.frame))
    return any(bool(np.all(t >= limits.low - tolerance) and np.all(t <= limits.high + tolerance))
               for t in decompositions(local))


def _matrices(angles: np.ndarray) -> np.ndarray:
    """(n, 3, 3) Rx(a) Ry(b) Rz(c) for (n, 3) angles."""
    a, b, c = angles[:, 0], angles[:, 1], angles[:, 2]
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    m = np.empty((len(angles), 3, 3))
    m[:, 0] = np.stack([cb * cc, -cb * sc, sb], axis=1)
    m[:, 1] = np.stack([sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb], axis=1)
    m[:, 2] = np.stack([-ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb], axis=1)
    return m


def _angle(cosine: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip(cosine, -1.0, 1.0))


class _Objective:
    """Radians off the asked direction (or rotation) for Euler angles in the limit frame."""

    def __init__(self, limits: JointLimits, asked: np.ndarray, rest_dir: np.ndarray | None):
        self.f = quat.to_matrix(limits.frame)
        self.asked = quat.to_matrix(asked)
        self.rest = None if rest_dir is None else np.asarray(rest_dir, dtype=float)

    def rotations(self, angles: np.ndarray) -> np.ndarray:
        return self.f @ _matrices(angles) @ self.f.T

    def __call__(self, angles: np.ndarray) -> np.ndarray:
        r = self.rotations(angles)
        rot_off = _angle((np.einsum("ij,nij->n", self.asked, r) - 1.0) / 2.0)  # trace(A^T R) = cos term
        if self.rest is None:
            return rot_off
        want = self.asked @ self.rest
        return _angle(r @ self.rest @ want) + TWIST_WEIGHT * rot_off


def nearest_allowed(limits: JointLimits, asked: np.ndarray, rest_dir=None) -> np.ndarray | None:
    """The allowed local rotation nearest `asked` ((4,) w x y z), or None when `asked` is allowed.

    With `rest_dir` (the segment's rest direction, (3,)) nearness is the
    angle between the segment directions; without it, between the rotations.
    """
    if allowed(limits, asked):
        return None
    angles = euler_xyz(quat.mul(quat.conj(limits.frame), quat.mul(asked, limits.frame)))
    cost = _Objective(limits, asked, rest_dir)
    axes = [np.linspace(lo, hi, GRID) for lo, hi in zip(limits.low, limits.high)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    grid = np.vstack([np.clip(angles, limits.low, limits.high)[None, :], grid])  # the clamp is a candidate too
    values = cost(grid)
    best = int(np.argmin(values))
    point, value = grid[best], float(values[best])
    step = (limits.high - limits.low) / (GRID - 1)
    moves = np.vstack([np.eye(3), -np.eye(3)])
    for _ in range(REFINE_STEPS):
        if float(np.max(step)) < 1e-5:
            break
        tries = np.clip(point + moves * step, limits.low, limits.high)
        tried = cost(tries)
        k = int(np.argmin(tried))
        if float(tried[k]) < value - 1e-12:
            point, value = tries[k], float(tried[k])
        else:
            step = step / 2.0
    return quat.normalize(quat.from_matrix(cost.rotations(point[None, :])[0]))


def describe_direction(v) -> str:
    """'elevation +45 deg, azimuth -30 deg': up from the horizontal, and from front (+Z) toward the left (+X)."""
    v = np.asarray(v, dtype=float)
    v = v / np.linalg.norm(v)
    elevation = math.degrees(math.asin(max(-1.0, min(1.0, float(v[1])))))
    if math.hypot(v[0], v[2]) < 1e-6:
        return f"elevation {elevation:+.0f} deg"
    azimuth = math.degrees(math.atan2(float(v[0]), float(v[2])))
    return f"elevation {elevation:+.0f} deg, azimuth {azimuth:+.0f} deg"


def describe_rotation(q) -> str:
    """'rotation(0 0 1, 90 deg)': axis to 2 decimals, angle in whole degrees."""
    axis, angle = quat.to_axis_angle(q)
    return f"rotation({' '.join(f'{c:.2f}' for c in axis)}, {math.degrees(angle):.0f} deg)"
