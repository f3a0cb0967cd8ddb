"""Sampled tracks on one time grid in, the sample indices each keeps (Douglas-Peucker within a tolerance) out.

All tracks are thinned together, one recursion level at a time: every open
span of every track is measured in one vectorised pass, so the Python loop
runs about log2(keys) times instead of once per kept key. Each span's
arithmetic is the same as thinning it alone (the same elementwise operations
on the same rows), so the kept indices do not depend on how many tracks
share the pass.

Rotation tracks ((n, 4) w x y z, unit, one hemisphere) are measured against
the normalised linear interpolation of the span's ends, which for spans this
short (well under 10 degrees) is the player's slerp to a few thousandths of a
degree; the error is the angle to each sample. Other tracks ((n, d)) are
measured by the Euclidean distance to the linear interpolation.
"""

from __future__ import annotations

import numpy as np

from .quat import norms


def thin(times: np.ndarray, tracks: list[np.ndarray], tol: float, rotation: bool) -> list[np.ndarray]:
    """For each (n, d) track sampled at times (n,), seconds: the sorted indices to keep.

    tol is radians for rotation tracks, the track's own unit otherwise. The
    first and last samples are always kept; a span is split at its worst
    sample (the first of equal worst ones) while that error exceeds tol.
    """
    n = len(times)
    if not tracks:
        return []
    values = np.concatenate(tracks)  # track t's sample s is row t*n + s
    flat_times = np.tile(times, len(tracks))
    keep = np.zeros(len(values), dtype=bool)
    starts = np.arange(len(tracks)) * n
    keep[starts] = keep[starts + n - 1] = True
    lo, hi = starts, starts + n - 1
    while True:
        open_ = hi - lo >= 2
        lo, hi = lo[open_], hi[open_]
        if not len(lo):
            break
        inner = hi - lo - 1  # samples strictly inside each span
        span = np.repeat(np.arange(len(lo)), inner)
        first = np.cumsum(inner) - inner  # where each span's samples start in the pass
        rows = lo[span] + 1 + (np.arange(len(span)) - first[span])
        t0, t1 = flat_times[lo][span], flat_times[hi][span]
        u = ((flat_times[rows] - t0) / np.maximum(t1 - t0, 1e-12))[:, None]
        # rows gathered with .take: the same rows as values[idx], ten times faster
        interp = values.take(lo[span], axis=0) * (1.0 - u) + values.take(hi[span], axis=0) * u
        if rotation:
            interp /= norms(interp, True)
            dots = np.abs(np.einsum("ij,ij->i", interp, values.take(rows, axis=0)))
            err = 2.0 * np.arccos(np.minimum(1.0, dots))
        else:
            err = norms(interp - values.take(rows, axis=0))
        err = np.where(np.isnan(err), -np.inf, err)  # a degenerate sample never splits a span
        worst = np.maximum.reduceat(err, first)
        # the first sample of each span at its span's worst error (every span has one: its max)
        at_worst = np.flatnonzero(err == worst[span])
        at = span[at_worst]
        pick = at_worst[np.concatenate(([True], at[1:] != at[:-1]))]
        split = worst > tol
        k = rows[pick][split]
        keep[k] = True
        lo, hi = np.concatenate([lo[split], k]), np.concatenate([k, hi[split]])
    return [np.flatnonzero(keep[s:s + n]) for s in starts]
