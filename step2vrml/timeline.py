"""The simulated timeline: scheduled motion segments in (joint or body, start, end, target), the value of any channel at any time and finished keyframe tracks out.

A *channel* is one animated quantity: a joint's rotation, the body's
rotation or translation, HumanoidRoot's translation, or an object's
position. Every `turn`/`move` schedules one `Segment` on its channel: from
the channel's value at the segment's start to an absolute target, with the
ease-in/ease-out profile (`motion.timing.ease`; a `path_part` duration
plays its slice of one ease over a whole path, `timing.eased_part`), slerp
for rotations and a straight line for positions; a `linear` segment (the
gait's solved keys, `gait.py`) has no easing: the player's own
interpolation between its ends is the motion, and a run of them is reduced
as one track of its ends.

Overlaps: a channel's segments are ordered by start time (ties: the one
scheduled later). Where a segment starts before the previous one has ended,
the later-started one wins from its start; the earlier one is cut there and
the build reports it (a warning naming both lines). Each segment starts
from the channel's actual value at its start (the value of whatever was
playing then), so an overridden motion never jumps. Queries during
evaluation (`value_at`) and the finished tracks use this same resolution.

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

import bisect
import itertools
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .clocking import share
from .diagnostics import Diagnostic, Span, fail, warning
from .motion import quat
from .motion.reduce import (
    SAME_INSTANT_S,
    SAMPLES_PER_SECOND,
    Reduction,
    reduce_position_tracks,
    reduce_reach_tracks,
    reduce_rotation_tracks,
    sample_eased_position,
    sample_eased_rotation,
)
from .motion.timing import eased_part
from .step.syntax import NOT_XML

POSITION_TOL_M = 0.001
_EPS_T = SAME_INSTANT_S

ROTATION = "rotation"
POSITION = "position"
OBJECT_PREFIX = "object:"  # channel key and target of a world object's position


@dataclass(eq=False, slots=True)
class Segment:
    """One scheduled motion of one channel (slots: a gait schedules hundreds)."""

    start: float  # seconds from the clip's start
    end: float  # seconds, >= start (equal: an instant change)
    target: np.ndarray  # (4,) unit quaternion w x y z, or (3,) metres
    span: Span | None  # the action that scheduled it
    label: str  # the action as written, for warnings
    order: int  # global scheduling order: breaks ties between equal starts
    linear: bool = False  # True: no easing (a gait's densely solved keys), played as the player interpolates
    part: tuple[float, float] | None = None  # (a, b): plays that slice of a whole path's ease (path_part)


def _interp(kind: str, a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    if kind == ROTATION:
        return quat.slerp(a, b, u)
    return a + (b - a) * u


class Channel:
    """The segments of one animated quantity, ordered by (start, order)."""

    def __init__(self, kind: str, initial: np.ndarray, target: str) -> None:
        self.kind = kind  # ROTATION or POSITION
        self.initial = np.asarray(initial, dtype=float)
        self.target = target  # track target name: joint `name`, "body" or "root"
        self.segments: list[Segment] = []
        self._keys: list[tuple[float, int]] = []
        self._froms: list[np.ndarray] = []  # resolved start value of each segment
        self._valid = 0  # _froms[:_valid] are up to date

    def insert(self, seg: Segment) -> None:
        i = bisect.bisect_right(self._keys, (seg.start, seg.order))
        self._keys.insert(i, (seg.start, seg.order))
        self.segments.insert(i, seg)
        self._froms.insert(i, self.initial)
        self._valid = min(self._valid, i)

    def insert_many(self, segs: list[Segment]) -> None:
        """`insert` each of segs, ordered by (start, order) among themselves and each ordered after every
        segment already here (a later `order`), in one merge instead of a bisect and a list insert each."""
        keys = [(seg.start, seg.order) for seg in segs]
        in_order = all(a <= b for a, b in itertools.pairwise(keys))
        if in_order and (not self._keys or self._keys[-1][0] <= keys[0][0]):  # all after the last one here
            at = len(self._keys)
            self._keys.extend(keys)
            self.segments.extend(segs)
            self._froms.extend([self.initial] * len(segs))
            self._valid = min(self._valid, at)
            return
        for seg in segs:
            self.insert(seg)

    def remove(self, seg: Segment) -> None:
        i = next(k for k in range(len(self.segments) - 1, -1, -1) if self.segments[k] is seg)
        del self.segments[i], self._keys[i], self._froms[i]
        self._valid = min(self._valid, i)

    def remove_many(self, segs: list[Segment]) -> None:
        """`remove` each of segs (the last first, as an undo log would)."""
        n = len(segs)
        if n <= len(self.segments) and all(a is b for a, b in zip(self.segments[-n:], segs)):
            at = len(self.segments) - n
            del self.segments[at:], self._keys[at:], self._froms[at:]
            self._valid = min(self._valid, at)
            return
        for seg in reversed(segs):
            self.remove(seg)

    def cut(self, i: int) -> float:
        """Seconds: where segment i stops playing: its end, or the next segment's start if that is earlier."""
        seg = self.segments[i]
        if i + 1 < len(self.segments):
            return min(seg.end, self.segments[i + 1].start)
        return seg.end

    def start_value(self, i: int) -> np.ndarray:
        """Segment i's start value (what the segments before it leave at its start), resolved."""
        self._resolve(i)
        return self._froms[i]

    def curve(self, i: int, t: float) -> np.ndarray:
        """Segment i's value at t seconds (its eased or linear path from `start_value(i)` to its target;
        the target from its end on), whatever segment plays at t."""
        self._resolve(i)
        return self._curve(i, t)

    def _curve(self, i: int, t: float) -> np.ndarray:  # curve() with segment i's start value resolved
        seg = self.segments[i]
        if t >= seg.end or seg.end - seg.start <= _EPS_T:
            return seg.target
        u = (t - seg.start) / (seg.end - seg.start)
        return _interp(self.kind, self._froms[i], seg.target, u if seg.linear else eased_part(u, seg.part))

    def _resolve(self, upto: int) -> None:
        segs, froms = self.segments, self._froms
        for i in range(self._valid, upto + 1):
            if i == 0:
                froms[0] = self.initial
                continue
            prev = segs[i - 1]
            cut = min(prev.end, segs[i].start)  # cut(i - 1), written out: a gait has hundreds of segments
            # _curve's first case (the previous one played to its end: a gait's keys) without the call
            froms[i] = prev.target if cut >= prev.end or prev.end - prev.start <= _EPS_T else self._curve(i - 1, cut)
        self._valid = max(self._valid, upto + 1)

    def value_at(self, t: float) -> np.ndarray:
        """The channel's value at time t given everything scheduled so far (latest start <= t wins)."""
        i = bisect.bisect_right(self._keys, (t + _EPS_T, float("inf"))) - 1
        if i < 0:
            return self.initial.copy()
        self._resolve(i)
        return np.array(self._curve(i, t), dtype=float)

    def overlaps(self) -> list[tuple[Segment, Segment]]:
        """(earlier, later) pairs where the later starts before the earlier has ended."""
        out = []
        for a, b in itertools.pairwise(self.segments):
            if b.start < a.end - _EPS_T:
                out.append((a, b))
        return out

    def _piece(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Dense samples of segment i's eased curve, cut where the next segment takes over."""
        seg = self.segments[i]
        if seg.linear:  # the player's own interpolation between the two ends is the motion
            ts, vs = np.array([seg.start, seg.end]), np.vstack([self._froms[i], seg.target])
        else:
            sampler = sample_eased_rotation if self.kind == ROTATION else sample_eased_position
            ts, vs = sampler(self._froms[i], seg.target, seg.start, seg.end, SAMPLES_PER_SECOND, seg.part)
        cut = self.cut(i)
        if cut < seg.end - _EPS_T:
            keep = ts < cut - _EPS_T
            ts = np.append(ts[keep], cut)
            vs = np.vstack([vs[keep], self._curve(i, cut)[None, :]])
        return ts, vs

    def runs(self) -> list[tuple[int, int]]:
        """(first, last) segment indices of each piece reduced as one: an eased segment alone, or a
        run of linear segments (a gait's keys) each starting where the previous one stops."""
        out: list[tuple[int, int]] = []
        prev = None
        for i, seg in enumerate(self.segments):
            # joined end to start, the earlier one not cut (min(...) is cut(i - 1), written out: a gait has
            # hundreds of these)
            if prev is not None and prev.linear and seg.linear and abs(seg.start - prev.end) <= _EPS_T \
                    and min(prev.end, seg.start) >= prev.end - _EPS_T:
                out[-1] = (out[-1][0], i)
            else:
                out.append((i, i))
            prev = seg
        return out

    def run_samples(self, first: int, last: int) -> tuple[np.ndarray, np.ndarray]:
        """The dense samples of segments first..last (`runs`): each segment's piece, the shared joins once."""
        segs = self.segments[first:last + 1]
        if segs[0].linear and self.cut(last) >= segs[-1].end - _EPS_T:
            # a run of uncut linear segments: its pieces are the ends, so the samples are the keys themselves
            return (np.array([segs[0].start] + [s.end for s in segs]),
                    np.array([self._froms[first]] + [s.target for s in segs]))  # rows: vstack's values, faster
        ts, vs = self._piece(first)
        parts_t, parts_v = [ts], [vs]
        for i in range(first + 1, last + 1):
            t, v = self._piece(i)
            parts_t.append(t[1:])
            parts_v.append(v[1:])
        return np.concatenate(parts_t), np.vstack(parts_v)

    def keys(self, duration: float, reducer: "Reducer") -> tuple[np.ndarray, np.ndarray, int]:
        """(times, values, dense sample count): the reduced track from 0 to `duration`.

        Each segment's dense samples are reduced on their own (the segment's
        ends are kept, so holds and joins are exact) and the pieces are
        joined; an initial key at 0 and a hold key at the clip's end are added.
        """
        if self.segments:
            self._resolve(len(self.segments) - 1)
        times: list[np.ndarray] = [np.zeros(1)]
        values: list[np.ndarray] = [self.initial.reshape(1, -1)]
        dense = 1
        last = 0.0
        for first, final in reducer.runs(self):
            rel, vs, n = reducer.piece(self, first, final)
            dense += n
            ts = self.segments[first].start + rel
            keep = slice(1, None) if ts[0] <= last + _EPS_T else slice(None)
            if len(ts[keep]):  # the first key is dropped when the previous one already holds it
                times.append(ts[keep])
                values.append(vs[keep])
                last = float(ts[-1])
        if duration > last + _EPS_T:
            times.append(np.array([duration]))
            values.append(values[-1][-1:])
        t = np.concatenate(times)
        v = np.vstack(values)
        if self.kind == ROTATION:
            v = quat.same_hemisphere(quat.normalize(v))
        inner = _held(v)
        return t[~inner], v[~inner], dense


# Keys closer than this in every component are one value: a hold's two ends come from the same
# target, equal or a few ulps apart, while any motion a player shows differs by far more.
_SAME_VALUE = 1e-12


def _held(values: np.ndarray) -> np.ndarray:
    """(n,) bool: the keys inside a hold (the same value as both neighbours), which interpolation
    between the neighbours reproduces exactly, so they can go."""
    out = np.zeros(len(values), dtype=bool)
    if len(values) > 2:
        same = np.all(np.abs(np.diff(values, axis=0)) <= _SAME_VALUE, axis=1)
        out[1:-1] = same[:-1] & same[1:]
    return out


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
