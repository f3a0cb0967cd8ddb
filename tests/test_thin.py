"""motion/thin.py: the level-at-a-time Douglas-Peucker keeps what thinning each track alone keeps."""

from __future__ import annotations

import numpy as np
import pytest

from step2vrml.motion import quat
from step2vrml.motion.thin import thin


def one_track(times, values, tol, rotation):
    """The plain recursion, one span at a time (the reference)."""
    keep = {0, len(times) - 1}
    stack = [(0, len(times) - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        u = ((times[i + 1:j] - times[i]) / max(times[j] - times[i], 1e-12))[:, None]
        interp = values[i] * (1.0 - u) + values[j] * u
        if rotation:
            interp /= np.linalg.norm(interp, axis=1)[:, None]
            err = 2.0 * np.arccos(np.minimum(1.0, np.abs(np.einsum("ij,ij->i", interp, values[i + 1:j]))))
        else:
            err = np.linalg.norm(interp - values[i + 1:j], axis=1)
        worst = int(np.argmax(err))
        if err[worst] > tol:
            keep.add(i + 1 + worst)
            stack += [(i, i + 1 + worst), (i + 1 + worst, j)]
    return np.array(sorted(keep))


def smooth_rotations(rng, n):
    axis = rng.normal(size=3)
    angles = np.cumsum(rng.normal(scale=0.05, size=n))
    return quat.same_hemisphere(np.array([quat.from_axis_angle(axis, a) for a in angles]))


@pytest.mark.parametrize("seed", range(6))
def test_many_tracks_keep_what_each_alone_keeps(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 300))
    times = np.sort(rng.uniform(0, 10, n))
    rotations = [smooth_rotations(rng, n) for _ in range(int(rng.integers(1, 8)))]
    positions = [np.cumsum(rng.normal(scale=0.01, size=(n, 3)), axis=0) for _ in range(2)]
    tol = np.radians(0.4)
    for got, track in zip(thin(times, rotations, tol, True), rotations):
        np.testing.assert_array_equal(got, one_track(times, track, tol, True))
    for got, track in zip(thin(times, positions, 0.0005, False), positions):
        np.testing.assert_array_equal(got, one_track(times, track, 0.0005, False))


def test_every_sample_stays_within_the_tolerance():
    rng = np.random.default_rng(7)
    times = np.linspace(0, 4, 161)
    (track,) = [np.cumsum(rng.normal(scale=0.01, size=(161, 2)), axis=0)]
    (keep,) = thin(times, [track], 0.002, False)
    rebuilt = np.column_stack([np.interp(times, times[keep], track[keep, d]) for d in range(2)])
    assert np.max(np.linalg.norm(rebuilt - track, axis=1)) <= 0.002
    assert keep[0] == 0 and keep[-1] == 160 and 2 < len(keep) < 161
    assert thin(times, [], 0.1, False) == []
