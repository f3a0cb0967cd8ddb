"""A solved gait (motion/gait.py's Gait) in, its keys thinned for a player's interpolation out: per joint (times, quaternions) and the body's offsets.

Kept apart from the synthesis so gait.py stays about what the legs do.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .gait import Gait

ROTATION_TOL_DEG = 0.4  # key reduction: a little finer than the timeline's, the feet must not slide
POSITION_TOL_M = 0.0005


def _thin(times: np.ndarray, values: np.ndarray, tol: float, rotation: bool) -> np.ndarray:
    """Kept indices (Douglas-Peucker) so interpolating between them stays within tol of every sample.

    The error of a rotation span is measured against the normalised linear
    interpolation, which for spans this short (well under 10 degrees) is the
    player's slerp to a few thousandths of a degree; one vectorised pass per split.
    """
    n = len(times)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        u = ((times[i + 1:j] - times[i]) / max(times[j] - times[i], 1e-12))[:, None]
        interp = values[i] * (1.0 - u) + values[j] * u
        if rotation:
            interp /= np.linalg.norm(interp, axis=1)[:, None]
            dots = np.abs(np.einsum("ij,ij->i", interp, values[i + 1:j]))
            err = 2.0 * np.arccos(np.minimum(1.0, dots))
        else:
            err = np.linalg.norm(interp - values[i + 1:j], axis=1)
        worst = int(np.argmax(err))
        if err[worst] > tol:
            k = i + 1 + worst
            keep[k] = True
            stack += [(i, k), (k, j)]
    return np.flatnonzero(keep)


def reduced(gait: Gait) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], tuple[np.ndarray, np.ndarray]]:
    """The gait's keys thinned for a player's interpolation: per joint (times, quats), and the body's offsets."""
    joints = {}
    for name, qs in gait.rotations.items():
        keep = _thin(gait.times, qs, math.radians(ROTATION_TOL_DEG), True)
        joints[name] = (gait.times[keep], qs[keep])
    keep = _thin(gait.times, gait.offsets, POSITION_TOL_M, False)
    return joints, (gait.times[keep], gait.offsets[keep])
