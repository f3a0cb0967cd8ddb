"""Keyframe tracks and the Animation value the evaluator hands to the emitters.

Conventions fixed here for every stage after the evaluator:
times are seconds from the clip's start, non-decreasing, within [0, duration];
rotations are unit quaternions in (w, x, y, z) order with neighbouring keys in
one hemisphere; positions are metres. Each track checks these invariants when
it is built, so a broken track fails where it is made, not in a player.
Conversion to VRML axis-angle happens only in the emitters.

Shared clocks (`--clocks shared`, `clocking.py`): a `Clock` warps the clip's
time into tau (one unit per eased move, standing still where its tracks
all hold: `clocking.py`), and a track with `clock` set has its times in that
clock's tau, so an eased move is two keys (its ends, whole numbers) and the
easing lives once in the clock. Emitters that route (VRML97, X3D, X3DOM) write the clock as a
ScalarInterpolator between the TimeSensor and the track's interpolator; the
others play `Animation.baked()`, the same motion in real time.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..diagnostics import Diagnostic, Span
from . import quat
from .sample import sample_rotations

MAX_KEYS_PER_TRACK = 100_000
CLOCK_DECIMALS = 4  # a clock's keys (seconds) and values (tau), and its tracks' keys (tau), written to 4 decimals...
CLOCK_RESOLUTION_S = 0.5 * 10.0 ** -CLOCK_DECIMALS  # ...so each is within this of its time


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
    clock: str | None = None  # None: times are the clip's seconds; else a Clock's name: its tau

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


@dataclass(frozen=True, eq=False)
class Clock:
    """A warp of the clip's time, tau(t): piecewise linear between its keys, continuous, non-decreasing,
    tau(0) = 0 (the Animation checks that it spans the clip, and that its tracks end within its tau);
    played as a ScalarInterpolator from the clip's seconds (key = times, keyValue = values, each to at most
    CLOCK_DECIMALS)."""

    name: str  # [A-Za-z0-9_], unique within the Animation
    times: np.ndarray  # (n,) float seconds of the clip, n >= 2, strictly increasing, times[0] = 0
    values: np.ndarray  # (n,) float tau(times) (units: `clocking.py`), non-decreasing, values[0] = 0
    tracks: int = 0  # how many tracks it drives, for the figures

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        values = np.asarray(self.values, dtype=float)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)
        if times.ndim != 1 or len(times) < 2 or values.shape != times.shape:
            raise ValueError(f"clock {self.name}: times and values must be (n,) with n >= 2")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
            raise ValueError(f"clock {self.name}: times and values must be finite")
        if np.any(np.diff(times) <= 0) or np.any(np.diff(values) < 0):
            raise ValueError(f"clock {self.name}: times must increase and values must not decrease")
        if times[0] != 0.0 or values[0] != 0.0:
            raise ValueError(f"clock {self.name}: must start at (0, 0)")

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def warp(self, t) -> np.ndarray:
        """(m,) tau at the (m,) clip times t (held after the end)."""
        return np.interp(np.asarray(t, dtype=float), self.times, self.values)

    def unwarp(self, tau) -> np.ndarray:
        """(m,) the earliest clip time at which the clock reaches each of the (m,) warped times tau."""
        tau = np.asarray(tau, dtype=float)
        i = np.clip(np.searchsorted(self.values, tau, side="left"), 1, len(self.values) - 1)
        v0, v1, t0, t1 = self.values[i - 1], self.values[i], self.times[i - 1], self.times[i]
        rise = v1 - v0
        return np.where(rise > 0, t0 + (tau - v0) / np.where(rise > 0, rise, 1.0) * (t1 - t0), t0)


def bake(track: RotationTrack, clock: Clock) -> RotationTrack:
    """The track in the clip's seconds, playing exactly what the clock-driven one plays: keys at its own
    keys' real times and at every clock key (between those both are linear, so slerp in t is exact)."""
    own = clock.unwarp(track.times)
    extra = clock.times[~np.isin(clock.times, own)]
    times = np.concatenate([own, extra])
    rotations = np.vstack([track.rotations, sample_rotations(track.times, track.rotations, clock.warp(extra))])
    order = np.argsort(times, kind="stable")  # a step's two keys keep their order
    times = np.clip(times[order], 0.0, clock.duration)
    rotations = rotations[order]
    same = np.einsum("ij,ij->i", rotations[1:], rotations[:-1]) < 0
    rotations[1:][np.cumsum(same) % 2 == 1] *= -1  # neighbours in one hemisphere, as the invariant wants
    return RotationTrack(track.target, times, rotations, track.resolution)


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
    # Shared clocks: name -> Clock; a track whose `clock` names one has its times in its tau.
    clocks: dict[str, Clock] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (self.duration > 0 and np.isfinite(self.duration)):
            raise ValueError("animation duration must be a positive number of seconds")
        for what, tracks in (("track", self.tracks), ("object", self.objects)):
            for name, track in tracks.items():
                if track.target != name:
                    raise ValueError(f"{what} {name!r} is keyed under another name ({track.target!r})")
                if getattr(track, "clock", None) is None and track.times[-1] > self.duration + 1e-6:
                    raise ValueError(f"{what} {name!r} runs past the clip's end")
        for name, clock in self.clocks.items():
            if clock.name != name or abs(clock.duration - self.duration) > 1e-9:
                raise ValueError(f"clock {name!r} is keyed under another name or does not span the clip")
        for name, track in self.tracks.items():
            if track.clock is not None and track.clock not in self.clocks:
                raise ValueError(f"track {name!r} follows the clock {track.clock!r}, which the clip lacks")
            if track.clock is not None and track.times[-1] > self.clocks[track.clock].values[-1] + 1e-6:
                raise ValueError(f"track {name!r} runs past the end of its clock {track.clock!r}")

    def baked(self) -> "Animation":
        """This clip with every track in the clip's own seconds (for formats that cannot route a clock):
        itself when it has no clocks, else a copy whose clocked tracks are `bake`d."""
        if not self.clocks:
            return self
        tracks = {n: bake(t, self.clocks[t.clock]) if t.clock else t for n, t in self.tracks.items()}
        return dataclasses.replace(self, tracks=tracks, clocks={})
