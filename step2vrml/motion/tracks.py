"""Keyframe tracks and the Animation value the evaluator hands to the emitters.

Conventions fixed here for every stage after the evaluator:
times are seconds from the clip's start, non-decreasing, within [0, duration];
rotations are unit quaternions in (w, x, y, z) order with neighbouring keys in
one hemisphere; positions are metres. Each track checks these invariants when
it is built, so a broken track fails where it is made, not in a player.
Conversion to VRML axis-angle happens only in the emitters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..diagnostics import Diagnostic, Span
from . import quat

MAX_KEYS_PER_TRACK = 100_000


def _check_times(times: np.ndarray, what: str) -> None:
    if times.ndim != 1 or len(times) == 0:
        raise ValueError(f"{what}: times must be a non-empty 1-D array")
    if not np.all(np.isfinite(times)):
        raise ValueError(f"{what}: times must be finite")
    if np.any(np.diff(times) < 0):
        raise ValueError(f"{what}: times must be non-decreasing")
    if times[0] < -1e-9:
        raise ValueError(f"{what}: times must start at or after 0")
    if len(times) > MAX_KEYS_PER_TRACK:
        raise ValueError(f"{what}: more than {MAX_KEYS_PER_TRACK} keys")


@dataclass(frozen=True, eq=False)
class RotationTrack:
    """Rotation keys of one joint (or of the whole body)."""

    target: str  # joint `name` as in the avatar file, or "body"
    times: np.ndarray  # (n,) float seconds, non-decreasing
    rotations: np.ndarray  # (n, 4) float, w x y z, unit, neighbours in one hemisphere
    resolution: float | None = None  # radians: the rounding error a written key may have; None: the emitters' own

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        rots = np.asarray(self.rotations, dtype=float)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "rotations", rots)
        _check_times(times, self.target)
        if rots.shape != (len(times), 4):
            raise ValueError(f"{self.target}: rotations must be (n, 4), got {rots.shape}")
        # np.allclose(norms, 1.0, atol=1e-6) written out (its rtol 1e-5 at 1.0; NaN and inf fail): faster
        if not np.all(np.abs(quat.norms(rots) - 1.0) <= 1e-6 + 1e-5 * 1.0):
            raise ValueError(f"{self.target}: rotations must be unit quaternions")
        if len(rots) > 1 and np.any(np.einsum("ij,ij->i", rots[1:], rots[:-1]) < -1e-9):
            raise ValueError(f"{self.target}: neighbouring keys must be in one hemisphere")


@dataclass(frozen=True, eq=False)
class PositionTrack:
    """Translation keys (HumanoidRoot within the body frame, the body in the scene, or a world object)."""

    target: str  # "root" (HumanoidRoot.translation), "body" (Humanoid.translation) or an object's name
    times: np.ndarray  # (n,) float seconds, non-decreasing
    positions: np.ndarray  # (n, 3) float metres

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        pos = np.asarray(self.positions, dtype=float)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", pos)
        _check_times(times, self.target)
        if pos.shape != (len(times), 3) or not np.all(np.isfinite(pos)):
            raise ValueError(f"{self.target}: positions must be finite (n, 3), got {pos.shape}")


@dataclass(frozen=True)
class Caption:
    """A `speak`/`say` line shown from `start` to `end` seconds."""

    start: float
    end: float
    text: str
    span: Span | None = None


@dataclass(eq=False)
class Animation:
    """One evaluated clip: everything an emitter needs besides the avatar."""

    duration: float  # seconds, > 0
    tracks: dict[str, RotationTrack]  # joint `name` (as in the file) -> rotation keys
    translation: PositionTrack | None = None  # body travel (Humanoid node), metres
    root_translation: PositionTrack | None = None  # HumanoidRoot offset within the body frame
    body_rotation: RotationTrack | None = None  # turn_body: the Humanoid node's rotation
    captions: list[Caption] = field(default_factory=list)
    warnings: list[Diagnostic] = field(default_factory=list)
    name: str = "clip"  # clip name (TimeSensor DEF suffix), [A-Za-z0-9_]
    keys_before_reduction: int = 0  # total keys sampled before reduce(), for the figures
    # World objects: name -> position over the clip, metres, in the frame the body travels in
    # (the Humanoid node's parent); one key at t=0 for a static object, steps where setPosition moved it.
    objects: dict[str, PositionTrack] = field(default_factory=dict)
    # Several humanoids (avatar/cast.py): member name -> that member's tracks, body tracks (in world
    # coordinates) and nothing else, as one Animation each; this Animation's own tracks are then empty
    # and it keeps what the clip shares: duration, name, captions, objects, warnings.
    cast: dict[str, "Animation"] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (self.duration > 0 and np.isfinite(self.duration)):
            raise ValueError("animation duration must be a positive number of seconds")
        for what, tracks in (("track", self.tracks), ("object", self.objects)):
            for name, track in tracks.items():
                if track.target != name:
                    raise ValueError(f"{what} {name!r} is keyed under another name ({track.target!r})")
                if track.times[-1] > self.duration + 1e-6:
                    raise ValueError(f"{what} {name!r} runs past the clip's end")
