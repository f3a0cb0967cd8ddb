"""motion/tube.py: a polyline and a tolerance in, keys out that stay within the tolerance of it everywhere (ends exact), fewer than Douglas-Peucker keeps."""

from __future__ import annotations

import numpy as np
import pytest

from step2vrml.motion.reduce import reduce_position_keys
from step2vrml.motion.timing import ease
from step2vrml.motion.tube import tube_fit


def _worst(x, y, kx, ky) -> float:
    at = np.union1d(np.linspace(x[0], x[-1], 4001), x)
    return float(np.max(np.abs(np.interp(at, kx, ky) - np.interp(at, x, y))))


@pytest.mark.parametrize("tol", [0.0, 0.001, 0.005, 0.02, 0.3])
def test_an_eased_ramp_is_fitted_within_the_tolerance_rising_and_with_exact_ends(tol):
    x = np.linspace(2.25, 3.05, 25)
    y = ease((x - x[0]) / (x[-1] - x[0]))
    kx, ky = tube_fit(x, y, tol, rising=True)
    assert kx[0] == x[0] and kx[-1] == x[-1] and ky[0] == 0.0 and ky[-1] == 1.0
    assert np.all(np.isin(kx, x)) and np.all(np.diff(kx) > 0)
    assert np.all(np.diff(ky) >= 0) and ky.min() >= 0.0 and ky.max() <= 1.0
    assert _worst(x, y, kx, ky) <= tol + 1e-12
    if tol == 0.0:
        assert len(kx) == len(x)


def test_it_needs_fewer_keys_than_douglas_peucker_on_the_same_tolerance():
    x = np.linspace(0.0, 0.8, 25)
    y = ease(x / 0.8)
    kept = reduce_position_keys(x, np.column_stack([y, 0 * y, 0 * y]), 0.005)
    kx, ky = tube_fit(x, y, 0.005, rising=True)
    assert _worst(x, y, kx, ky) <= 0.005 + 1e-12
    assert len(kx) < 0.8 * len(kept)


def test_a_wiggly_polyline_and_preferred_points():
    rng = np.random.default_rng(7)
    x = np.sort(rng.uniform(0, 10, 200))
    y = np.cumsum(rng.normal(0, 0.3, 200))
    prefer = np.zeros(200, dtype=bool)
    prefer[::3] = True
    for tol in (0.05, 0.4, 2.0):
        kx, ky = tube_fit(x, y, tol, prefer=prefer)
        assert _worst(x, y, kx, ky) <= tol + 1e-9
        assert ky[0] == y[0] and ky[-1] == y[-1]
