"""The simulated timeline: scheduled motion segments in (joint or body, start, end, target), the value of any channel at any time and finished keyframe tracks out.

Channels: one per animated quantity (a joint's rotation, the body's rotation
or translation, HumanoidRoot's translation, an object's position), each the
ordered `Segment`s that `turn`/`move` schedule and how overlaps resolve
(`channels.py`).

Undo: every change is recorded in a log; `mark()` / `rollback(mark)` take
back everything done after the mark (the evaluator does this for a failed
branch of `disjunct`).

Tracks: each segment of a channel is sampled densely (30 samples per
second, the exact eased curve: `motion.reduce.sample_eased_*`) and reduced
to the fewest keys that keep the player's interpolation close to the
samples (`motion.reduce.reduce_*_tracks`, all segments of a build in one
batch): by default every point of each joint's chain within 2 mm (its
`chain_reach`, 80 % of it for the interpolation, the rest left to the
written numbers: `Built.resolutions`), and tracks that never move that far
left out (`Reduction`; angle mode: 0.5 degrees for every joint), positions
within 1 mm. A run of linear segments (a gait's solved keys) is one piece,
its keys the samples. The pieces are joined with a key at 0 (the initial
value), holds between segments and a key at the clip's end, and the keys
inside a hold (equal to both neighbours) dropped. Reducing per segment keeps
every segment's start and end, which a hold needs anyway, and lets a
repeated motion be reduced once.

World objects and the built-ins that read and change this state from a script
are in `world_state.py`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .channels import POSITION, ROTATION, Channel, Segment
from .clocking import share
from .diagnostics import Diagnostic, Span, fail, warning
from .motion import quat
from .motion.reduce import (
    SAMPLES_PER_SECOND,
    Reduction,
    reduce_position_tracks,
    reduce_reach_tracks,
    reduce_rotation_tracks,
)
from .step.syntax import NOT_XML

POSITION_TOL_M = 0.001

class Reducer:
    """Per-segment sampling and key reduction, cached: a repeated motion (a walk cycle) is done once."""

    def __init__(self, reduction: Reduction = Reduction(), reaches: dict[str, float] | None = None) -> None:
        self._cache: dict[tuple, tuple[np.ndarray, np.ndarray, int]] = {}
        self._runs: dict[int, tuple[Channel, list[tuple[int, int]]]] = {}
        self._keys: dict[tuple[int, int, int], tuple[Channel, tuple]] = {}  # (id(channel), first, last)
        self._dense: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray]] = {}  # the same -> run_samples
        self.reduction = reduction
        self.reaches = (reaches or {}) if reduction.mode == "mm" else {}  # channel target -> metres (chain_reach)

    def runs(self, ch: Channel) -> list[tuple[int, int]]:
        """ch.runs(), worked out once: a Reducer lives for one build, when no segment changes."""
        if id(ch) not in self._runs:
            self._runs[id(ch)] = (ch, ch.runs())  # the channel is held so its id stays its own
        return self._runs[id(ch)][1]

    def _lever(self, ch: Channel):
        return ch.target if ch.kind == ROTATION and ch.target in self.reaches else None

    def _key(self, ch: Channel, first: int, last: int) -> tuple:
        """What a piece's reduced keys depend on: an eased segment by its ends and timing (so a repeated
        motion is reduced once), a linear run by its samples. Worked out once per piece: `prepare` and
        `piece` both ask, and a run's key holds all its samples."""
        where = (id(ch), first, last)
        if where not in self._keys:
            self._keys[where] = (ch, self._work_key(ch, first, last))  # held, so its id stays its own
        return self._keys[where][1]

    def _work_key(self, ch: Channel, first: int, last: int) -> tuple:
        seg = ch.segments[first]
        if seg.linear:
            ts, vs = self._samples(ch, first, last)
            return (ch.kind, "run", (ts - seg.start).tobytes(), vs.tobytes(), self._lever(ch))
        return (ch.kind, ch._froms[first].tobytes(), seg.target.tobytes(), round(seg.end - seg.start, 9),
                round(ch.cut(first) - seg.start, 9), seg.part, self._lever(ch))

    def _samples(self, ch: Channel, first: int, last: int) -> tuple[np.ndarray, np.ndarray]:
        """ch.run_samples(first, last), worked out once per build (a linear run's key and its reduction both need them)."""
        where = (id(ch), first, last)
        if where not in self._dense:
            self._dense[where] = ch.run_samples(first, last)  # the channel is held by self._keys' entry
        return self._dense[where]

    def resolution(self, target: str) -> float | None:
        """Radians a written key of the channel may be off (mm mode, a joint with a reach): the angle
        whose chord at the reach is the rounding share of the tolerance; None: the emitters' own."""
        if target not in self.reaches:
            return None
        return 2.0 * math.asin(min(1.0, self.reduction.rounding_m() / (2.0 * self.reaches[target])))

    def still(self, ch: Channel, values: np.ndarray) -> bool:
        """Whether, in mm mode, a rotation track never leaves the channel's initial value by more than
        the tolerance (so it can be left out: the joint stays where the avatar has it)."""
        if self.reduction.mode != "mm" or ch.kind != ROTATION:
            return False
        if ch.target in self.reaches:
            moved = 2.0 * self.reaches[ch.target] * np.sin(0.5 * quat.angles_between(ch.initial, values))
            return bool(np.all(moved <= self.reduction.tol / 1000.0))
        angles = quat.angles_between(ch.initial, values)
        return bool(np.all(np.degrees(angles) <= self.reduction.fallback_deg()))

    def prepare(self, channels) -> None:
        """Sample every piece (`Channel.runs`) of the channels not yet cached and reduce them all in one
        batch (one vectorised pass per split depth, over every track, instead of one per track)."""
        pending: dict[tuple, tuple[np.ndarray, np.ndarray, float]] = {}
        for ch in channels:
            if ch.segments:
                ch._resolve(len(ch.segments) - 1)
            for first, last in self.runs(ch):
                key = self._key(ch, first, last)
                if key not in self._cache and key not in pending:
                    pending[key] = (*self._samples(ch, first, last), ch.segments[first].start)
        angle = [k for k in pending if k[0] == ROTATION and k[-1] is None]
        lever = [k for k in pending if k[0] == ROTATION and k[-1] is not None]
        moves = [k for k in pending if k[0] == POSITION]
        done = [(angle, reduce_rotation_tracks([pending[k][:2] for k in angle], self.reduction.fallback_deg())),
                (moves, reduce_position_tracks([pending[k][:2] for k in moves], POSITION_TOL_M))]
        if lever:
            done.append((lever, reduce_reach_tracks([pending[k][:2] for k in lever],
                                                    [self.reaches[k[-1]] for k in lever],
                                                    self.reduction.interpolation_m())))
        for keys, kept in done:
            for key, keep in zip(keys, kept):
                ts, vs, start = pending[key]
                self._cache[key] = (ts[keep] - start, vs[keep], len(ts))

    def piece(self, ch: Channel, first: int, last: int) -> tuple[np.ndarray, np.ndarray, int]:
        """(kept times relative to the piece's start, kept values, dense sample count) of segments first..last."""
        key = self._key(ch, first, last)
        if key not in self._cache:
            self.prepare([ch])
        return self._cache[key]


@dataclass
class CaptionEntry:
    start: float
    text: str
    span: Span | None


@dataclass
class Built:
    """The reduced tracks of every channel that moves, with the figures."""

    rotations: dict[str, tuple[np.ndarray, np.ndarray]]  # channel target -> (times, quats)
    positions: dict[str, tuple[np.ndarray, np.ndarray]]  # "body" / "root" -> (times, positions)
    keys_before: int  # dense samples over all tracks
    keys_after: int  # kept keys over all tracks
    warnings: list[Diagnostic] = field(default_factory=list)
    resolutions: dict[str, float] = field(default_factory=dict)  # channel target -> radians a written key may be off
    # --clocks shared: clock name -> (times (n,) s, tau (n,), tracks it drives), and channel target ->
    # its clock's name (its rotations' times are then in that clock's tau)
    clocks: dict[str, tuple[np.ndarray, np.ndarray, int]] = field(default_factory=dict)
    on_clock: dict[str, str] = field(default_factory=dict)


class Timeline:
    """Every channel, the captions, and the undo log."""

    def __init__(self, max_keys: int = 1_000_000, reduction: Reduction = Reduction(),
                 reaches: dict[str, float] | None = None) -> None:
        self.reduction = reduction  # how rotation tracks are reduced
        self.reaches = reaches or {}  # channel target -> metres, the joint's chain_reach (mm mode)
        self.channels: dict[str, Channel] = {}
        self.captions: list[CaptionEntry] = []
        self.max_keys = max_keys
        self._log: list[Callable[[], None]] = []
        self._order = itertools.count()
        self._estimated_keys = 0

    def channel(self, key: str, kind: str, initial: np.ndarray, target: str) -> Channel:
        ch = self.channels.get(key)
        if ch is None:
            ch = self.channels[key] = Channel(kind, initial, target)
        return ch

    def mark(self) -> int:
        return len(self._log)

    def rollback(self, mark: int) -> None:
        while len(self._log) > mark:
            self._log.pop()()

    def on_undo(self, undo: Callable[[], None]) -> None:
        """Record how to take back a change made outside the timeline (world objects, tempo)."""
        self._log.append(undo)

    def schedule(self, ch: Channel, start: float, end: float, target, span: Span | None, label: str,
                 linear: bool = False, part: tuple[float, float] | None = None) -> Segment:
        estimate = 2 if linear else int((end - start) * SAMPLES_PER_SECOND) + 2
        if self._estimated_keys + estimate > self.max_keys:
            raise fail(f"the animation needs more than {self.max_keys} keyframes (the limit)", span)
        seg = Segment(start, end, np.asarray(target, dtype=float), span, label, next(self._order), linear, part)
        ch.insert(seg)
        self._estimated_keys += estimate

        def undo() -> None:
            ch.remove(seg)
            self._estimated_keys -= estimate

        self._log.append(undo)
        return seg

    def schedule_run(self, ch: Channel, times: np.ndarray, targets: np.ndarray, span: Span | None,
                     label: str) -> None:
        """The linear segments times[i-1]..times[i] to targets[i], i = 1..n-1 ((n,) seconds, (n, k) values),
        each as `schedule(..., linear=True)` would put it, in one go (one undo takes them all back)."""
        count = len(times) - 1
        room = (self.max_keys - self._estimated_keys) // 2  # each linear segment is estimated at 2 keys
        fit = max(0, min(count, room))
        starts, ends = times[:-1].tolist(), times[1:].tolist()
        orders = itertools.islice(self._order, fit)  # the next `fit` numbers, as one next() each would take
        segs = [Segment(a, b, target, span, label, order, True)
                for a, b, target, order in zip(starts, ends, list(targets[1:fit + 1]), orders)]
        if segs:
            ch.insert_many(segs)
            estimate = 2 * fit
            self._estimated_keys += estimate

            def undo() -> None:
                ch.remove_many(segs)
                self._estimated_keys -= estimate

            self._log.append(undo)
        if fit < count:
            raise fail(f"the animation needs more than {self.max_keys} keyframes (the limit)", span)

    def caption(self, start: float, text: str, span: Span | None) -> None:
        bad = NOT_XML.search(text)
        if bad is not None:  # built at run time (char_code...): the parser refuses the written ones
            raise fail(f"the caption holds the control character U+{ord(bad.group()):04X}, which X3D (XML) "
                       f"cannot hold", span)
        self.captions.append(CaptionEntry(start, text, span))
        self._log.append(self.captions.pop)

    def build(self, duration: float, clocks: bool = False) -> Built:
        """Sample, check overlaps and reduce every channel that has segments; `clocks`: put the joints'
        eased moves on shared clocks when the Reduction asks for them (`clocking.py`)."""
        rotations: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        positions: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        before = after = 0
        warnings = []
        reducer = Reducer(self.reduction, self.reaches)
        reducer.prepare(self.channels.values())
        for ch in self.channels.values():
            if not ch.segments:
                continue
            warnings.extend(_overlap_warnings(ch))
            times, values, dense = ch.keys(duration, reducer)
            before += dense
            if reducer.still(ch, values):
                continue
            (rotations if ch.kind == ROTATION else positions)[ch.target] = (times, values)
            after += len(times)
        resolutions = {t: r for t in rotations if (r := reducer.resolution(t)) is not None}
        built = Built(rotations, positions, before, after, warnings, resolutions)
        if clocks and self.reduction.clocks == "shared":
            joints = [ch for ch in self.channels.values()
                      if ch.kind == ROTATION and ch.target in rotations and ch.target != "body"]
            shared = share(joints, reducer, duration)
            for target, (times, values, clock) in shared.tracks.items():
                built.keys_after += len(times) - len(rotations[target][0])
                rotations[target] = (times, values)
                built.on_clock[target] = clock
            built.clocks = shared.clocks
        return built


def _line(span: Span | None) -> str:
    return f"line {span.line}" if span is not None else "an unknown line"


def _overlap_warnings(ch: Channel) -> list[Diagnostic]:
    out = []
    seen: set[tuple] = set()
    for a, b in ch.overlaps():
        key = (a.span, b.span)
        if key in seen:
            continue  # a repeated pair (inside repeat/until) is reported once
        seen.add(key)
        what = "the body" if ch.target in ("body", "root") else f"'{ch.target}'"
        out.append(warning(
            f"{what} is driven by two actions at once: {a.label} ({_line(a.span)}, from {a.start:.2f} s) "
            f"and {b.label} ({_line(b.span)}, from {b.start:.2f} s); the later-started one wins",
            b.span,
        ))
    return out
