"""A polyline (a curve's dense samples) and a tolerance in, the keys of a piecewise-linear function that stays within the tolerance of it everywhere out (its ends exact).

Douglas-Peucker (`reduce.py`) keeps a subset of the samples, each exactly on
the curve, so between two kept samples the chord is off the curve by up to
the tolerance on one side only. Here a key's value is free within the
tolerance: the chord can cross the curve, off by up to the tolerance on both
sides, and a smooth curve needs about 1/sqrt(2) as many keys (a shared
clock's ease, `clocking.py`, is most of what is left of a signed clip).

Greedy, one forward pass: from the last key (fixed), the next key goes on
the farthest point from which some value keeps every point in between within
the tolerance (or on a nearer `prefer`red point, whose time is shorter to
write, when no other point lies between the two), and its value is, of a
few in the window that do, the one from which the key after reaches
farthest, then the one with the fewest decimals. Both the function and the
polyline are linear between their vertices, so the error is largest at a
vertex of one of them: checking each point, and each key against the
polyline, bounds it everywhere.
"""

from __future__ import annotations

import numpy as np

_TRIED = (0.5, 0.25, 0.75, 0.0, 1.0)  # where in a key's window of values the values tried lie
_MAX_DECIMALS = 6


def _farthest(x: np.ndarray, y: np.ndarray, i: int, value: float, tol: float, rising: bool,
              prefer: np.ndarray) -> tuple[int, float, float]:
    """(j, lo, hi): the farthest j > i (or a preferred point just before it) for which the chords from
    (x[i], value) to (x[j], v), v in [lo, hi], keep every point i+1..j within tol (and do not fall, nor
    rise above y[-1], when `rising`). The last point's window is y[-1] alone; with no room at all, j is
    i + 1 and its window the one value closest to y[i + 1] that does not fall."""
    dx = x[i + 1:] - x[i]
    low = np.maximum.accumulate((y[i + 1:] - tol - value) / dx)  # slopes the chord may have to reach j
    high = np.minimum.accumulate((y[i + 1:] + tol - value) / dx)
    if rising:
        low, high = np.maximum(low, 0.0), np.minimum(high, (y[-1] - value) / dx)
    ok = low <= high  # True, then False: the feasible slopes only shrink as j grows
    last = (y[-1] - value) / dx[-1]
    if ok[-1] and low[-1] <= last <= high[-1]:
        return len(x) - 1, float(y[-1]), float(y[-1])
    ok[-1] = False
    if not ok.any():  # level from above y[i + 1] when rising: still within tol of it (y rises)
        v = max(value, float(y[i + 1])) if rising else float(y[i + 1])
        return i + 1, v, v
    j = int(np.flatnonzero(ok)[-1])
    if not prefer[i + 1 + j]:
        back = np.flatnonzero(prefer[i + 1:i + 1 + j])
        if len(back) and not np.any(~prefer[i + 2 + back[-1]:i + 1 + j]):
            j = int(back[-1])
    return i + 1 + j, value + low[j] * dx[j], value + high[j] * dx[j]


def _digits(value: float) -> int:
    """How many decimals `value` needs (at most _MAX_DECIMALS)."""
    return next((d for d in range(_MAX_DECIMALS) if abs(round(value, d) - value) < 1e-12), _MAX_DECIMALS)


def _shortest(lo: float, hi: float) -> float:
    """A number in [lo, hi] with the fewest decimals: the middle rounded to them."""
    mid = 0.5 * (lo + hi)
    return next((v for d in range(_MAX_DECIMALS) if lo <= (v := round(mid, d)) <= hi), mid)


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
        j, lo, hi = _farthest(x, y, keys[-1], values[-1], tol, rising, prefer)
        options = [_shortest(lo, hi)] + [lo + f * (hi - lo) for f in _TRIED]

        def reach(v: float, j: int = j) -> int:
            return len(x) if j == len(x) - 1 else _farthest(x, y, j, v, tol, rising, prefer)[0]

        keys.append(j)
        values.append(max(options, key=lambda v: (reach(v), -_digits(v))))
    return x[keys], np.array(values)
