"""One animated quantity's scheduled motion segments in, its value at any time and its reduced keyframe track out: the timeline's channels.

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

`Channel.keys` joins the pieces a `Reducer` (timeline.py) makes of its runs
of segments into one track; the timeline (timeline.py) owns the channels,
their undo log and the build.
"""

from __future__ import annotations

import bisect
import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .diagnostics import Span
from .motion import quat
from .motion.reduce import SAME_INSTANT_S, SAMPLES_PER_SECOND, sample_eased_position, sample_eased_rotation
from .motion.timing import eased_part

if TYPE_CHECKING:
    from .timeline import Reducer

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
