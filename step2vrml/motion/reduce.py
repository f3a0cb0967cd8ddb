"""Dense keyframes in, the indices of the few keys that reproduce them within a tolerance out; plus the dense eased samplers.

The evaluator samples every eased turn or move densely (`sample_eased_*`),
concatenates the samples into a track, and `reduce_*_keys` then keeps only
the keys a player needs: between two kept keys the player's interpolation
(slerp for OrientationInterpolator, linear for PositionInterpolator) stays
within the tolerance of every dropped sample. The reduction is Douglas-Peucker
on the interpolation error: split a span at its worst sample until every span
is within tolerance. Each split costs one vectorised pass over its span, so
the total is O(n * depth), at most O(n * k) for k kept keys.
"""

from __future__ import annotations

import math

import numpy as np

from . import quat
from .timing import ease


def _params(times: np.ndarray, i: int, j: int) -> np.ndarray:
    """Interpolation parameters of samples i+1 .. j-1 in the span (i, j); zero-length spans give 0."""
    dt = times[j] - times[i]
    inner = times[i + 1 : j]
    if dt <= 0:
        return np.zeros(len(inner))
    return (inner - times[i]) / dt


def _slerp_rows(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(m, 4) slerp from a to b (short way) at parameters u (m,)."""
    return quat.slerp(a, b, u) if len(u) else np.empty((0, 4))


def _rotation_errors(times, quats, i, j) -> np.ndarray:
    u = _params(times, i, j)
    interp = _slerp_rows(quats[i], quats[j], u)
    return quat.angles_between(interp, quats[i + 1 : j])


def _position_errors(times, positions, i, j) -> np.ndarray:
    u = _params(times, i, j)[:, None]
    interp = positions[i] * (1.0 - u) + positions[j] * u
    return np.linalg.norm(interp - positions[i + 1 : j], axis=1)


# Errors are compared on a grid of 1e-9 of the tolerance. A symmetric ease gives two samples
# exactly equal errors, and another machine's SIMD sin/arccos may differ in the last bit: on
# the grid both round to the same step, so argmax's first-index rule picks the same sample
# everywhere (and the tolerance test gets the same margin), instead of a 1-ulp coin toss.
_GRID = 1e-9


def _quantised(err: np.ndarray, tol: float) -> np.ndarray:
    """Errors as whole steps of _GRID * tol (unchanged when tol is 0)."""
    return np.round(err / (_GRID * tol)) if tol > 0 else err


def _douglas_peucker(n: int, errors, tol: float) -> np.ndarray:
    """Sorted kept indices (0 and n-1 always) so that errors(i, j) <= tol (to 1e-9 tol) on every kept span."""
    if n <= 2:
        return np.arange(n)
    limit = _quantised(np.array([tol]), tol)[0]
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[n - 1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        err = _quantised(errors(i, j), tol)
        worst = int(np.argmax(err))  # on a tie, the first (lowest index): a fixed rule
        if err[worst] > limit:
            k = i + 1 + worst
            keep[k] = True
            stack.append((k, j))
            stack.append((i, k))
    return np.flatnonzero(keep)


def _check(times, values, width: int, what: str) -> tuple[np.ndarray, np.ndarray]:
    times = np.asarray(times, dtype=float).reshape(-1)
    values = np.asarray(values, dtype=float)
    if values.shape != (len(times), width):
        raise ValueError(f"{what}: expected ({len(times)}, {width}) values, got {values.shape}")
    if len(times) > 1 and np.any(np.diff(times) < 0):
        raise ValueError(f"{what}: times must be non-decreasing")
    return times, values


def reduce_rotation_keys(times, quats, tol_deg: float = 0.5) -> np.ndarray:
    """Indices of the rotation keys to keep: slerp between kept keys is within tol_deg of every sample."""
    times, quats = _check(times, quats, 4, "rotation keys")
    quats = quat.normalize(quats) if len(quats) else quats
    tol = math.radians(tol_deg)
    return _douglas_peucker(len(times), lambda i, j: _rotation_errors(times, quats, i, j), tol)


def reduce_position_keys(times, positions, tol_m: float = 0.001) -> np.ndarray:
    """Indices of the position keys to keep: linear interpolation is within tol_m metres of every sample."""
    times, positions = _check(times, positions, 3, "position keys")
    return _douglas_peucker(len(times), lambda i, j: _position_errors(times, positions, i, j), tol_m)


def sample_times(t0: float, t1: float, samples_per_second: float = 30.0) -> np.ndarray:
    """Uniform times from t0 to t1 inclusive, at most 1/samples_per_second apart; t1 == t0 gives [t0, t0]."""
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 >= t0):
        raise ValueError(f"sampling needs finite t0 <= t1, got {t0}, {t1}")
    if samples_per_second <= 0:
        raise ValueError("samples_per_second must be positive")
    n = max(2, int(math.ceil((t1 - t0) * samples_per_second - 1e-9)) + 1)
    out = np.linspace(t0, t1, n)
    out[-1] = t1  # exact end, so the next segment joins without a gap
    return out


def _progress(times: np.ndarray, t0: float, t1: float) -> np.ndarray:
    if t1 <= t0:
        return np.array([0.0, 1.0])  # an instant change: a jump from the start to the end value
    return ease((times - t0) / (t1 - t0))


def sample_eased_rotation(q0, q1, t0: float, t1: float, samples_per_second: float = 30.0):
    """(times (n,), quats (n, 4)) of the eased slerp from q0 at t0 to q1 at t1, in q0's hemisphere."""
    times = sample_times(t0, t1, samples_per_second)
    # slerp starts exactly at q0 and takes the short way, so the keys share q0's hemisphere.
    return times, quat.slerp(q0, q1, _progress(times, t0, t1))


def sample_eased_position(p0, p1, t0: float, t1: float, samples_per_second: float = 30.0):
    """(times (n,), positions (n, 3)) of the eased straight-line move from p0 at t0 to p1 at t1."""
    times = sample_times(t0, t1, samples_per_second)
    p0 = np.asarray(p0, dtype=float).reshape(3)
    p1 = np.asarray(p1, dtype=float).reshape(3)
    u = _progress(times, t0, t1)[:, None]
    return times, p0 * (1.0 - u) + p1 * u
