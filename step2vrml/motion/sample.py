"""Keyframe tracks and sample times in; the values a player shows at those times out (linear positions, shortest-arc slerp rotations), for formats that store frames (BVH).

A time before the first key holds the first value and one after the last
holds the last; of two keys at the same time (a step) the later one wins,
as in the VRML interpolators.
"""

from __future__ import annotations

import numpy as np


def _segments(times: np.ndarray, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each sample time: the index i of the key segment [i, i+1] and the fraction within it."""
    last = len(times) - 1
    i = np.clip(np.searchsorted(times, at, side="right") - 1, 0, max(last - 1, 0))
    if last == 0:
        return i, np.zeros(len(at))
    span = times[i + 1] - times[i]
    u = np.where(span > 0, (at - times[i]) / np.where(span > 0, span, 1.0), 1.0)
    return i, np.clip(u, 0.0, 1.0)


def sample_positions(times, positions, at) -> np.ndarray:
    """(m, 3) positions at the (m,) times `at`."""
    times, positions, at = (np.asarray(a, dtype=float) for a in (times, positions, at))
    if len(times) == 1:
        return np.repeat(positions[:1], len(at), axis=0)
    i, u = _segments(times, at)
    return positions[i] + (positions[i + 1] - positions[i]) * u[:, None]


def sample_rotations(times, rotations, at) -> np.ndarray:
    """(m, 4) unit quaternions (w x y z) at the (m,) times `at`, by slerp between neighbouring keys."""
    times, rotations, at = (np.asarray(a, dtype=float) for a in (times, rotations, at))
    if len(times) == 1:
        return np.repeat(rotations[:1], len(at), axis=0)
    i, u = _segments(times, at)
    a, b = rotations[i], rotations[i + 1]
    dot = np.einsum("ij,ij->i", a, b)
    b = np.where(dot[:, None] < 0, -b, b)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    near = theta < 1e-6
    s = np.where(near, 1.0, np.sin(theta))
    wa = np.where(near, 1.0 - u, np.sin((1.0 - u) * theta) / s)
    wb = np.where(near, u, np.sin(u * theta) / s)
    out = wa[:, None] * a + wb[:, None] * b
    return out / np.linalg.norm(out, axis=1, keepdims=True)
