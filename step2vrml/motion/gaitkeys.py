"""A solved gait (motion/gait.py's Gait) in, its keys thinned for a player's interpolation out: per joint (times, quaternions) and the body's offsets.

Kept apart from the synthesis so gait.py stays about what the legs do; the
thinning itself (Douglas-Peucker over all tracks at once) is motion/thin.py.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .thin import thin

if TYPE_CHECKING:
    from .gait import Gait

ROTATION_TOL_DEG = 0.4  # key reduction: a little finer than the timeline's, the feet must not slide
POSITION_TOL_M = 0.0005


def reduced(gait: Gait) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], tuple[np.ndarray, np.ndarray]]:
    """The gait's keys thinned for a player's interpolation: per joint (times, quats), and the body's offsets."""
    names = list(gait.rotations)
    kept = thin(gait.times, [gait.rotations[n] for n in names], math.radians(ROTATION_TOL_DEG), True)
    joints = {name: (gait.times[keep], gait.rotations[name][keep]) for name, keep in zip(names, kept)}
    (keep,) = thin(gait.times, [gait.offsets], POSITION_TOL_M, False)
    return joints, (gait.times[keep], gait.offsets[keep])
