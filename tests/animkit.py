"""Reading evaluated Animations the way a player does: a pose at a time, angles between vectors."""

from __future__ import annotations

import math

import numpy as np

from step2vrml.motion import quat


def value_at(times, values, t: float, rotation: bool):
    i = int(np.searchsorted(times, t, side="right")) - 1
    if i < 0:
        return values[0]
    if i >= len(times) - 1 or times[i + 1] == times[i]:
        return values[min(i, len(values) - 1)] if i < len(times) - 1 else values[-1]
    u = (t - times[i]) / (times[i + 1] - times[i])
    return quat.slerp(values[i], values[i + 1], u) if rotation else values[i] + (values[i + 1] - values[i]) * u


def state_at(anim, t: float):
    """(pose, body translation, body rotation) the tracks give at time t (the player's interpolation)."""
    pose = {n: value_at(tr.times, tr.rotations, t, True) for n, tr in anim.tracks.items()}
    trans = value_at(anim.translation.times, anim.translation.positions, t, False) if anim.translation else np.zeros(3)
    rot = value_at(anim.body_rotation.times, anim.body_rotation.rotations, t, True) if anim.body_rotation else None
    return pose, trans, rot


def deg(u, v) -> float:
    u, v = np.asarray(u, float), np.asarray(v, float)
    c = float(np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v)))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def held_pose_at(anim, t: float) -> dict:
    """Each track's last key at or before t (for clips that hold their poses, that is the held value)."""
    pose = {}
    for name, track in anim.tracks.items():
        i = int(np.searchsorted(track.times, t + 1e-6, side="right")) - 1
        pose[name] = track.rotations[max(0, i)]
    return pose
