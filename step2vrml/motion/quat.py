"""Unit quaternions as numpy float64 arrays (w, x, y, z) in, rotations, matrices and interpolants out.

Conventions, fixed for the whole motion stage:
- a quaternion is a (4,) array ordered w, x, y, z; batches are (n, 4);
- `mul(a, b)` is the Hamilton product a*b: applied to a vector it rotates by
  b first, then by a (so a parent's world rotation goes on the left);
- rotations follow the right-hand rule, as VRML's axis-angle does:
  `from_axis_angle((1, 0, 0), pi/2)` takes +Y to +Z;
- functions that return one quaternion normalise it and do not pick a sign,
  except `to_axis_angle`/`from_matrix`, which return the w >= 0 representative.
"""

from __future__ import annotations

import numpy as np

EPS = 1e-12  # below this a vector or quaternion part counts as zero
PARALLEL_DOT = 1.0 - 1e-12  # |cos| above this: directions are (anti-)parallel
# Preferred halfway directions for a half-turn (see `perpendicular`): front,
# then up, then left, so a limb flipped end to end swings through the front.
_HALFWAY_PREFERENCE = (
    np.array([0.0, 0.0, 1.0]),
    np.array([0.0, 1.0, 0.0]),
    np.array([1.0, 0.0, 0.0]),
)


def identity() -> np.ndarray:
    """The no-rotation quaternion (1, 0, 0, 0)."""
    return np.array([1.0, 0.0, 0.0, 0.0])


def _unit3(v, what: str = "vector") -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(3)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < EPS:
        raise ValueError(f"{what} must be a finite non-zero 3-vector, got {v.tolist()}")
    return v / n


def norms(v: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """np.linalg.norm(v, axis=-1) of a real float array: the very sum of squares and sqrt it does
    for one axis, without its argument handling (normalize runs for every joint of every pose)."""
    return np.sqrt(np.add.reduce(v * v, axis=-1, keepdims=keepdims))


def normalize(q) -> np.ndarray:
    """q scaled to unit length; works row-wise on (n, 4). A zero quaternion is an error."""
    q = np.asarray(q, dtype=float)
    n = norms(q, keepdims=True)
    # One min and one max instead of four array tests: this runs for every joint of every pose.
    # A NaN norm fails `low >= EPS`; an infinite one fails `high < inf`.
    if n.size == 1:
        low = high = float(n.flat[0])
    else:
        low, high = (float(n.min()), float(n.max())) if n.size else (EPS, 0.0)
    if not (low >= EPS and high < np.inf):
        raise ValueError("cannot normalise a zero or non-finite quaternion")
    return q / n


def from_axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation by `angle` radians about `axis` (any length); zero axis or angle -> identity."""
    axis = np.asarray(axis, dtype=float).reshape(3)
    n = float(np.linalg.norm(axis))
    if n < EPS or angle == 0.0:
        return identity()
    half = 0.5 * float(angle)
    return np.concatenate(([np.cos(half)], np.sin(half) * axis / n))


def to_axis_angle(q) -> tuple[np.ndarray, float]:
    """(unit axis, angle in [0, pi]) of q; no rotation gives ((0, 0, 1), 0.0) as VRML writes it."""
    q = normalize(q)
    if q[0] < 0:
        q = -q
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-15:
        return np.array([0.0, 0.0, 1.0]), 0.0
    return q[1:] / s, 2.0 * float(np.arctan2(s, q[0]))


def to_axis_angle_array(qs) -> np.ndarray:
    """(n, 4) rows (x, y, z, angle) for (n, 4) quaternions: `to_axis_angle` vectorised, for emitters."""
    qs = normalize(np.atleast_2d(qs))
    qs = np.where(qs[:, :1] < 0, -qs, qs)
    s = np.linalg.norm(qs[:, 1:], axis=1)
    angle = 2.0 * np.arctan2(s, qs[:, 0])
    none = s < 1e-15
    axis = np.where(none[:, None], [0.0, 0.0, 1.0], qs[:, 1:] / np.where(none, 1.0, s)[:, None])
    return np.column_stack([axis, np.where(none, 0.0, angle)])


def mul(a, b) -> np.ndarray:
    """Hamilton product a*b (rotate by b, then by a); broadcasts over leading axes."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape == (4,) and b.shape == (4,):  # the common case, in Python floats: the same IEEE sums, 5x faster
        aw, ax, ay, az = a.tolist()
        bw, bx, by, bz = b.tolist()
        return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                         aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))  # filled column by column: np.stack's values, faster
    out[..., 0] = aw * bw - ax * bx - ay * by - az * bz
    out[..., 1] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 2] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 3] = aw * bz + ax * by - ay * bx + az * bw
    return out


def conj(q) -> np.ndarray:
    """The conjugate (w, -x, -y, -z): the inverse rotation of a unit quaternion."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def to_matrix(q) -> np.ndarray:
    """(3, 3) rotation matrix of q (column vectors: v' = M @ v)."""
    w, x, y, z = normalize(q).tolist()  # Python floats: the same IEEE arithmetic as numpy scalars, faster
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotate(q, v) -> np.ndarray:
    """v rotated by q; v is (3,) or (n, 3)."""
    return np.asarray(v, dtype=float) @ to_matrix(q).T


def from_matrix(m) -> np.ndarray:
    """Unit quaternion (w >= 0) of a (3, 3) rotation matrix, by Shepperd's method (stable for any angle)."""
    m = np.asarray(m, dtype=float).reshape(3, 3)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    # Divide by the largest of 4w^2, 4x^2, 4y^2, 4z^2 to avoid cancellation.
    cands = np.array([tr, m[0, 0], m[1, 1], m[2, 2]])
    k = int(np.argmax(cands))
    if k == 0:
        s = 2.0 * np.sqrt(max(1.0 + tr, 0.0))
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif k == 1:
        s = 2.0 * np.sqrt(max(1.0 + m[0, 0] - m[1, 1] - m[2, 2], 0.0))
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif k == 2:
        s = 2.0 * np.sqrt(max(1.0 + m[1, 1] - m[0, 0] - m[2, 2], 0.0))
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(max(1.0 + m[2, 2] - m[0, 0] - m[1, 1], 0.0))
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = normalize(np.array(q))
    return -q if q[0] < 0 else q


def perpendicular(u, hint=None) -> np.ndarray:
    """A unit direction perpendicular to u: `hint` made perpendicular, else the first usable of front, up, left.

    This is the halfway point of a half-turn away from u: `between(u, -u)`
    swings through it. With no usable hint, the choice is front (+Z), then up
    (+Y), then left (+X), the first not within ~25 degrees of u's line, so an
    arm flipped from down to up passes in front of the body.
    """
    u = _unit3(u, "direction")
    candidates = [] if hint is None else [np.asarray(hint, dtype=float).reshape(3)]
    for i, c in enumerate(candidates + list(_HALFWAY_PREFERENCE)):
        p = c - np.dot(c, u) * u
        n = float(np.linalg.norm(p))
        # A hint only needs to be off u's line; the built-ins must be clearly off it.
        if n > (1e-9 if (hint is not None and i == 0) else 0.42):
            return p / n
    raise AssertionError("three orthogonal axes cannot all be parallel to one direction")


def between(u, v, hint=None) -> np.ndarray:
    """Shortest-arc rotation taking direction u to direction v (lengths ignored).

    Anti-parallel u and v have no unique shortest arc: the half-turn then
    swings u through `perpendicular(u, hint)` (by default front, then up,
    then left), so the choice is stable and documented.
    """
    u = _unit3(u, "direction")
    v = _unit3(v, "direction")
    d = float(np.dot(u, v))
    if d < -PARALLEL_DOT:
        # Within ~1.4e-6 rad of anti-parallel, u x v is too small to trust as the axis: turn
        # half-way round through the documented side, then the short arc that is left from -u
        # to v, so the result takes u to v whichever side of the threshold d falls (the
        # half-turn alone missed v by up to 1.4e-6 rad).
        half = np.concatenate(([0.0], np.cross(u, perpendicular(u, hint))))
        rest = _short_arc(-u, v, -d)  # -u . v is -d to the last bit: negation is exact
        return half if not rest[1:].any() else normalize(mul(rest, half))
    return _short_arc(u, v, d)


def _short_arc(u: np.ndarray, v: np.ndarray, d: float) -> np.ndarray:
    """The shortest-arc rotation from unit u to unit v whose dot product is d (not near -1)."""
    # (1 + cos, sin * axis) is twice the half-angle quaternion, unnormalised.
    return normalize(np.concatenate(([1.0 + d], np.cross(u, v))))


def between_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """`between` for each row of (n, 3) u and v, as (n, 4); anti-parallel rows take its rule (hint: none)."""
    u = u / np.sqrt(np.sum(u * u, axis=1))[:, None]
    v = v / np.sqrt(np.sum(v * v, axis=1))[:, None]
    d = np.sum(u * v, axis=1)
    q = np.column_stack([1.0 + d, np.cross(u, v)])
    q /= np.sqrt(np.sum(q * q, axis=1))[:, None]
    for i in np.flatnonzero(d < -PARALLEL_DOT):
        q[i] = between(u[i], v[i])
    return q


def slerp(a, b, t):
    """Spherical interpolation from a (t=0) to b (t=1) the short way; t scalar -> (4,), array (n,) -> (n, 4)."""
    a = normalize(a)
    b = normalize(b)
    d = float(np.dot(a, b))
    if d < 0:
        b, d = -b, -d
    ts = np.atleast_1d(np.asarray(t, dtype=float))
    if d > 1.0 - 1e-10:
        # Nearly equal: the sine formula loses precision; a normalised lerp is exact enough.
        out = normalize(a[None, :] * (1 - ts)[:, None] + b[None, :] * ts[:, None])
    else:
        theta = np.arccos(min(d, 1.0))
        s = np.sin(theta)
        wa = np.sin((1 - ts) * theta) / s
        wb = np.sin(ts * theta) / s
        out = normalize(wa[:, None] * a[None, :] + wb[:, None] * b[None, :])
    return out[0] if np.ndim(t) == 0 else out


def angle_between(a, b) -> float:
    """Angle in radians, in [0, pi], of the rotation a^-1 b (the short way)."""
    r = mul(conj(normalize(a)), normalize(b))
    return 2.0 * float(np.arctan2(np.linalg.norm(r[1:]), abs(r[0])))


def angles_between(a, b) -> np.ndarray:
    """`angle_between` row-wise for (n, 4) batches (or one side (4,)): (n,) radians."""
    r = mul(conj(normalize(a)), normalize(b))
    return 2.0 * np.arctan2(norms(r[..., 1:]), np.abs(r[..., 0]))


def same_hemisphere(qs) -> np.ndarray:
    """(n, 4) copy with signs flipped so consecutive dot products are >= 0 (first key kept)."""
    qs = np.array(qs, dtype=float).reshape(-1, 4)
    if len(qs) < 2:
        return qs
    dots = np.einsum("ij,ij->i", qs[1:], qs[:-1])
    signs = np.concatenate(([1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))))
    return qs * signs[:, None]
