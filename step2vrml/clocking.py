"""A build's rotation channels and their reduced pieces in; shared clocks (time warps) and the tracks re-keyed on them out (`--clocks shared`).

Why: an eased turn sampled at 30 Hz needs a key almost every sample, and
every joint moving in the same segment repeats the same easing in its own
keys. A clock (`motion.tracks.Clock`, a ScalarInterpolator between the
TimeSensor and the interpolators) plays the warped time tau(t) instead.

The warp. Outside its pieces a clock is the identity, tau = t. Over a
*warped piece* (an eased segment's start s, cut c, end e and path part)
tau(t) = s + (c - s) P(t), where P = eased_part(u) / eased_part(u_c) is the
segment's eased progress scaled to reach 1 at the cut: tau is continuous,
non-decreasing, and each piece spans its own duration in tau. A track whose
segment has exactly those s, c, e, part plays slerp(from, value at cut, P),
which is linear in tau: two keys, its ends, and no error of its own.

Grouping (greedy, in channel order): a channel with at least one eased piece
joins the first clock on which each of its eased pieces is either one of the
clock's warped pieces or overlaps none of them nor any of the clock's
identity spans, and each of its other pieces (a run of linear gait keys, an
instant change) overlaps no warped piece (those keep their own keys, which
need tau = t); else it starts a new clock. A clock left with one channel is
dropped (it would cost about what it saves) and the channel keeps its
real-time keys; so do channels with no eased piece.

The clock's keys: each warped piece's tau sampled at the segment's own
30 Hz samples and reduced by Douglas-Peucker on P. A progress error dP
turns a joint whose move on that piece is the angle theta by theta dP
(slerp has constant angular speed), so the piece's tolerance in P is the
smallest, over its tracks, of the track's interpolation tolerance (metres at
its chain reach, or radians with no lever, as `Reduction` gives) over its
lever (reach x theta, or theta): every track stays within its tolerance.
The written clock values may be CLOCK_RESOLUTION_S off (`Clock.decimals`),
a progress error of that over the piece's length: it comes off the
piece's tolerance first (at most half of it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .motion import quat
from .motion.reduce import SAME_INSTANT_S as EPS_T
from .motion.reduce import SAMPLES_PER_SECOND, reduce_position_tracks, sample_times
from .motion.timing import eased_part
from .motion.tracks import CLOCK_RESOLUTION_S


@dataclass
class _Group:
    """One clock being grouped: its warped pieces and identity spans (seconds), and its channels."""

    warped: dict[tuple, tuple[float, float, float, tuple | None]] = field(default_factory=dict)  # key -> s, c, e, part
    identity: list[tuple[float, float]] = field(default_factory=list)  # (from, to) where tau must be t
    members: list = field(default_factory=list)  # the channels

    def _crosses(self, a: float, b: float, spans) -> bool:
        return any(a < d - EPS_T and c < b - EPS_T for c, d in spans)

    def fits(self, pieces) -> bool:
        warped = [(s, c) for s, c, _, _ in self.warped.values()]
        for kind, key, (a, b) in pieces:
            if kind == "eased":
                if key not in self.warped and (self._crosses(a, b, warped) or self._crosses(a, b, self.identity)):
                    return False
            elif self._crosses(a, b, warped):
                return False
        return True

    def join(self, ch, pieces, timings) -> None:
        self.members.append(ch)
        for kind, key, (a, b) in pieces:
            if kind == "eased":
                self.warped.setdefault(key, timings[key])
            else:
                self.identity.append((a, b))


def _pieces(ch, runs) -> tuple[list[tuple[str, tuple | None, tuple[float, float]]], dict[tuple, tuple]]:
    """Per run of the channel: ("eased", key, (s, c)) for an eased segment that plays for a while, else
    ("identity", None, (from, to)) for what keeps its own keys (a linear run, an instant change); and
    key -> (s, c, e, part) of the eased ones (the key is that timing rounded to 1e-9 s, as the reducer's)."""
    pieces, timings = [], {}
    for first, last in runs:
        seg = ch.segments[first]
        cut = ch.cut(last)
        if not seg.linear and cut - seg.start > EPS_T:
            key = _key(ch, first, last)
            timings[key] = (seg.start, cut, seg.end, seg.part)
            pieces.append(("eased", key, (seg.start, cut)))
        else:
            pieces.append(("identity", None, (seg.start, max(seg.start, min(cut, ch.segments[last].end)))))
    return pieces, timings


def _key(ch, first: int, last: int) -> tuple:
    seg = ch.segments[first]
    return (round(seg.start, 9), round(ch.cut(last), 9), round(seg.end, 9), seg.part)


def _progress(s: float, c: float, e: float, part) -> tuple[np.ndarray, np.ndarray]:
    """(times (n,), P (n,)) of a warped piece at the segment's own sample times, P 0 at s and 1 at c."""
    ts = sample_times(s, e, SAMPLES_PER_SECOND)  # the tracks' samples: the same error rule
    ts = np.append(ts[ts < c - EPS_T], c)
    p = eased_part((ts - s) / (e - s), part) / eased_part((c - s) / (e - s), part)
    p[0], p[-1] = 0.0, 1.0
    return ts, p


@dataclass
class Shared:
    """What `share` makes: the clocks and, per channel target put on one, its keys in warped seconds."""

    clocks: dict[str, tuple[np.ndarray, np.ndarray, int]]  # name -> (times (n,) s, tau (n,) s, tracks)
    tracks: dict[str, tuple[np.ndarray, np.ndarray, str]]  # target -> (tau times (m,), quats (m, 4), clock)


def share(channels, reducer, duration: float) -> Shared:
    """Group the moving rotation `channels` onto clocks and re-key them (module docstring)."""
    groups: list[_Group] = []
    for ch in channels:
        pieces, timings = _pieces(ch, reducer.runs(ch))
        if not timings:
            continue
        group = next((g for g in groups if g.fits(pieces)), None)
        if group is None:
            group = _Group()
            groups.append(group)
        group.join(ch, pieces, timings)
    groups = [g for g in groups if len(g.members) > 1]
    curves = _clock_curves(groups, reducer)
    clocks, tracks = {}, {}
    for i, (group, (ts, tau)) in enumerate(zip(groups, curves), 1):
        name = f"Clock{i}"
        times, values = _joined(ts, tau, duration)
        clocks[name] = (times, values, len(group.members))
        on = _OnClock(reducer, group.warped)
        for ch in group.members:
            t, v, _ = ch.keys(duration, on)
            tracks[ch.target] = (t, v, name)
    return Shared(clocks, tracks)


def _tolerance(ch, first: int, reducer) -> float:
    """The progress error the channel's move over piece `first` allows (inf when it does not turn)."""
    cut = ch.cut(first)
    theta = quat.angle_between(ch.start_value(first), ch.curve(first, cut))
    if theta <= 0.0:
        return np.inf
    reach = reducer.reaches.get(ch.target)
    if reach is not None:
        return reducer.reduction.interpolation_m() / (reach * theta)
    return np.radians(reducer.reduction.fallback_deg()) / theta


def _clock_curves(groups, reducer) -> list[tuple[list[np.ndarray], list[np.ndarray]]]:
    """Per group: the kept (times, tau) of each of its warped pieces, all reduced in one batch."""
    todo = []  # (group index, times, tau, P scaled by its tolerance)
    for gi, group in enumerate(groups):
        tol = {key: np.inf for key in group.warped}
        for ch in group.members:
            for first, last in reducer.runs(ch):
                key = _key(ch, first, last)
                if not ch.segments[first].linear and key in tol:
                    tol[key] = min(tol[key], _tolerance(ch, first, reducer))
        for key, (s, c, e, part) in sorted(group.warped.items(), key=lambda kv: kv[1][0]):
            ts, p = _progress(s, c, e, part)
            tau = s + (c - s) * p
            tau[0], tau[-1] = s, c
            room = max(0.5 * tol[key], tol[key] - CLOCK_RESOLUTION_S / (c - s))  # inf stays inf
            scaled = np.zeros_like(p) if np.isinf(room) else p / room
            todo.append((gi, ts, tau, np.column_stack([scaled, np.zeros((len(p), 2))])))
    kept = reduce_position_tracks([(ts, v) for _, ts, _, v in todo], 1.0)
    out = [([], []) for _ in groups]
    for (gi, ts, tau, _), keep in zip(todo, kept):
        out[gi][0].append(ts[keep])
        out[gi][1].append(tau[keep])
    return out


def _joined(ts: list[np.ndarray], tau: list[np.ndarray], duration: float) -> tuple[np.ndarray, np.ndarray]:
    """One clock's keys: (0, 0), its pieces' keys in time order, (duration, duration); a key within
    EPS_T of the one before goes (two pieces that touch share their join, where tau = t)."""
    times = np.concatenate([[0.0], *ts])
    values = np.concatenate([[0.0], *tau])
    order = np.argsort(times, kind="stable")
    out_t, out_v = [0.0], [0.0]
    for t, v in zip(times[order][1:], values[order][1:]):
        if t > out_t[-1] + EPS_T and t < duration - EPS_T:
            out_t.append(float(t))
            out_v.append(max(out_v[-1], min(float(v), duration)))
    return np.array(out_t + [duration]), np.array(out_v + [duration])


class _OnClock:
    """A stand-in for the timeline's Reducer in `Channel.keys`: a warped piece is its two ends (linear in
    tau); every other piece keeps the reducer's keys (tau = t there)."""

    def __init__(self, reducer, warped) -> None:
        self.reducer = reducer
        self.warped = warped

    def runs(self, ch):
        return self.reducer.runs(ch)

    def piece(self, ch, first: int, last: int):
        rel, vs, n = self.reducer.piece(ch, first, last)
        if ch.segments[first].linear or _key(ch, first, last) not in self.warped or len(rel) < 2:
            return rel, vs, n
        return rel[[0, -1]], vs[[0, -1]], n
