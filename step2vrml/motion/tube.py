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


_END, _NO_ROOM, _WINDOW = 0, 1, 2  # how _reach found a row's next key: the last point, i + 1, a window


def _reach(x: np.ndarray, y: np.ndarray, i: int, values: list[float], tol: float, rising: bool,
           prefer: np.ndarray) -> tuple[list[int], list[int], np.ndarray, np.ndarray, np.ndarray]:
    """(j, how, dx, low, high) for each start value (x[i], v): the farthest j > i (or a preferred point
    just before it) for which chords to (x[j], v + s dx), low <= s <= high, keep every point i+1..j
    within tol (and do not fall, nor rise above y[-1], when `rising`); how: _END (j is the last point,
    reached at y[-1]), _NO_ROOM (j is i + 1) or _WINDOW. Rows of one pass over the points, element by
    element the arithmetic of one value at a time."""
    dx = x[i + 1:] - x[i]
    v = np.array(values, dtype=float)[:, None]
    low = np.maximum.accumulate((y[i + 1:] - tol - v) / dx, axis=1)  # slopes the chord may have to reach j
    high = np.minimum.accumulate((y[i + 1:] + tol - v) / dx, axis=1)
    if rising:
        low, high = np.maximum(low, 0.0), np.minimum(high, (y[-1] - v) / dx)
    ok = low <= high  # True, then False: the feasible slopes only shrink as j grows
    last = (y[-1] - v[:, 0]) / dx[-1]
    ends = ok[:, -1] & (low[:, -1] <= last) & (last <= high[:, -1])
    ok[:, -1] = False
    some = ok.any(axis=1)
    final = ok.shape[1] - 1 - np.argmax(ok[:, ::-1], axis=1)  # each row's last True
    js, hows = [], []
    for r in range(len(values)):
        if ends[r] or not some[r]:
            js.append(len(x) - 1 if ends[r] else i + 1)
            hows.append(_END if ends[r] else _NO_ROOM)
            continue
        j = int(final[r])
        if not prefer[i + 1 + j]:
            back = np.flatnonzero(prefer[i + 1:i + 1 + j])
            if len(back) and not np.any(~prefer[i + 2 + back[-1]:i + 1 + j]):
                j = int(back[-1])
        js.append(i + 1 + j)
        hows.append(_WINDOW)
    return js, hows, dx, low, high


def _farthest(x: np.ndarray, y: np.ndarray, i: int, value: float, tol: float, rising: bool,
              prefer: np.ndarray) -> tuple[int, float, float]:
    """(j, lo, hi): _reach's j from (x[i], value) and the window of values at x[j]. The last point's
    window is y[-1] alone; with no room at all, j is i + 1 and its window the one value closest to
    y[i + 1] that does not fall."""
    (j,), (how,), dx, low, high = _reach(x, y, i, [value], tol, rising, prefer)
    if how == _END:
        return j, float(y[-1]), float(y[-1])
    if how == _NO_ROOM:  # level from above y[i + 1] when rising: still within tol of it (y rises)
        v = max(value, float(y[i + 1])) if rising else float(y[i + 1])
        return j, v, v
    k = j - i - 1
    return j, value + low[0, k] * dx[k], value + high[0, k] * dx[k]


def _digits(value: float) -> int:
    """How many decimals `value` needs (at most _MAX_DECIMALS)."""
    value = float(value)  # Python's round: numpy's scalar one costs ~10x, and this runs ~36 times a key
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
        reach = [len(x)] * len(options) if j == len(x) - 1 else _reach(x, y, j, options, tol, rising, prefer)[0]
        keys.append(j)
        values.append(options[max(range(len(options)), key=lambda k: (reach[k], -_digits(options[k])))])
    return x[keys], np.array(values)
