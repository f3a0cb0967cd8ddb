"""A polyline (a curve's dense samples) and a tolerance in, the keys of a piecewise-linear function that stays within the tolerance of it everywhere out (its ends exact).

Douglas-Peucker (`reduce.py`) keeps a subset of the samples, each exactly on
the curve, so between two kept samples the chord is off the curve by up to
the tolerance on one side only. Here a key's value is free within the
tolerance: the chord can cross the curve, off by up to the tolerance on both
sides, and a smooth curve needs about 1/sqrt(2) as many keys (a shared
clock's ease, `clocking.py`, is most of what is left of a signed clip).

Greedy, one forward pass: from the last key (fixed), the next key is the
farthest sample time from which some value keeps every sample in between
within the tolerance, and its value is the middle of the values that do.
Both the function and the polyline are linear between their vertices, so
the error is largest at a vertex of one of them: checking each sample, and
each key against the polyline, bounds it everywhere.
"""

from __future__ import annotations

import numpy as np


def _farthest(x: np.ndarray, y: np.ndarray, i: int, value: float, tol: float, rising: bool,
              prefer: np.ndarray) -> tuple[int, float]:
    """(j, v): the farthest j > i for which a chord from (x[i], value) to (x[j], v) keeps every point
    i+1..j within tol (and does not fall, and stays at or below y[-1], when `rising`), and the v in the
    middle of those that do; the last point's v is y[-1] exactly. A `prefer`red point wins over
    farther ones that are not, when one fits."""
    dx = x[i + 1:] - x[i]
    low = np.maximum.accumulate((y[i + 1:] - tol - value) / dx)  # slopes the chord may have to reach j
    high = np.minimum.accumulate((y[i + 1:] + tol - value) / dx)
    if rising:
        low, high = np.maximum(low, 0.0), np.minimum(high, (y[-1] - value) / dx)
    ok = low <= high
    last = (y[-1] - value) / dx[-1]
    if ok[-1] and low[-1] <= last <= high[-1]:
        return len(x) - 1, float(y[-1])
    ok[-1] = False
    if (ok & prefer[i + 1:]).any():
        ok &= prefer[i + 1:]
    j = int(np.flatnonzero(ok)[-1]) if ok.any() else 0  # feasible slopes only shrink as j grows
    if not ok.any():  # no room at all: the next point, exact (or level, rising from above it: within tol)
        return i + 1, max(value, float(y[i + 1])) if rising else float(y[i + 1])
    return i + 1 + j, value + 0.5 * (low[j] + high[j]) * dx[j]


def tube_fit(x: np.ndarray, y: np.ndarray, tol: float, rising: bool = False,
             prefer: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(key x (k,), key y (k,)), k >= 2, a subset of x with its first and last, and y[0], y[-1] exact: the
    linear interpolation of the keys is within tol of the polyline (x, y) at every x in [x[0], x[-1]].
    x (n,) strictly increasing, n >= 2; tol >= 0 (0, or no room anywhere, keeps every point). `rising`
    (y non-decreasing): the keys do not fall and stay within y[0]..y[-1], as a clock's warp must.
    `prefer` (n,) bool: the points a key should rather go on (shorter numbers to write), when it can."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    prefer = np.ones(len(x), dtype=bool) if prefer is None else np.asarray(prefer, dtype=bool)
    keys, values = [0], [float(y[0])]
    while keys[-1] < len(x) - 1:
        j, v = _farthest(x, y, keys[-1], values[-1], tol, rising, prefer)
        keys.append(j)
        values.append(v)
    return x[keys], np.array(values)
