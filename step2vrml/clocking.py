"""A build's rotation channels and their reduced pieces in; shared clocks (time warps) and the tracks re-keyed on them out (`--clocks shared`).

Why: an eased turn sampled at 30 Hz needs a key almost every sample, and
every joint moving in the same segment repeats the same easing in its own
keys. A clock (`motion.tracks.Clock`, a ScalarInterpolator between the
TimeSensor and the interpolators) plays the warped time tau(t) instead.

The warp, in units of tau (not seconds). Over a *warped piece* (an eased
segment's start s, cut c, end e and path part) tau(t) = T + P(t), where T is
the tau the piece starts at and P = eased_part(u) / eased_part(u_c) is the
segment's eased progress scaled to reach 1 at the cut: each eased move is
one unit of tau. A track whose segment has exactly those s, c, e, part plays
slerp(from, value at cut, P), which is linear in tau: two keys, its ends, at
whole numbers, and no error of its own. Between pieces the clock is linear:
at the clip's pace (a second of tau a second) over a gap where some channel
keeps its own keys (a linear run, an instant change: they play as in real
time, their key times as precise as before), standing still over a gap
where every channel holds (the clock stands still, and the two keys of each
hold, at one tau, become one). A piece on which no track turns by more than
its tolerance (a jump is within it) takes no tau either. tau starts at 0 and
never falls; its end is the clip's count of units.

Grouping (greedy, in channel order): a channel with at least one eased piece
joins the first clock on which each of its eased pieces is either one of the
clock's warped pieces or overlaps none of them nor any of the clock's
identity spans, and each of its other pieces (a run of linear gait keys, an
instant change) overlaps no warped piece (those keep their own keys, which
need a linear clock); else it starts a new clock. A clock left with one
channel is dropped (it would cost about what it saves) and the channel
keeps its real-time keys; so do channels with no eased piece.

The clock's keys: each warped piece's P at the segment's own 30 Hz samples
(the polyline the tracks' keys are held to), fitted in a tolerance tube
(`motion/tube.py`: the key values free within it, so the chords cross the
curve; keys on a GRID_S grid when they can, two decimals to write). A
progress error dP turns a joint whose move on that piece is the angle theta
by theta dP (slerp has constant angular speed), so the piece's tolerance in
P is the smallest, over its tracks, of the track's interpolation tolerance
(metres at its chain reach, or radians with no lever, as `Reduction` gives)
over its lever (reach x theta, or theta): every track stays within its
tolerance. The values are written with the fewest decimals whose rounding
takes at most a quarter of it (`_decimals`), the times to CLOCK_DECIMALS;
both roundings come off the tolerance first (at most half of it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .motion import quat
from .motion.reduce import SAME_INSTANT_S as EPS_T
from .motion.reduce import SAMPLES_PER_SECOND, sample_times
from .motion.timing import eased_part
from .motion.tracks import CLOCK_DECIMALS, CLOCK_RESOLUTION_S
from .motion.tube import tube_fit

GRID_S = 0.01  # seconds: a clock key inside a piece goes on this grid when it can (two decimals to write)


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
    """What `share` makes: the clocks and, per channel target put on one, its keys in the clock's tau."""

    clocks: dict[str, tuple[np.ndarray, np.ndarray, int]]  # name -> (times (n,) s, tau (n,), tracks)
    tracks: dict[str, tuple[np.ndarray, np.ndarray, str]]  # target -> (tau (m,), quats (m, 4), clock)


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
    clocks, tracks = {}, {}
    for i, group in enumerate([g for g in groups if len(g.members) > 1], 1):
        name = f"Clock{i}"
        times, values = _clock_keys(group, _tolerances(group, reducer), duration)
        clocks[name] = (times, values, len(group.members))
        on = _OnClock(reducer, group.warped)
        for ch in group.members:
            t, v, _ = ch.keys(duration, on)
            tracks[ch.target] = (*_on_tau(np.interp(t, times, values), v), name)
    return Shared(clocks, tracks)


def _on_tau(tau: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A track's keys moved to the clock's tau: a key at the tau of the one before with its value goes
    (the two ends of a hold where the clock stands still), and so do the keys that only hold its last
    value to the end (an interpolator holds its last key)."""
    held = np.all(np.abs(np.diff(values, axis=0)) <= 1e-12, axis=1)
    keep = np.concatenate([[True], ~(held & (np.diff(tau) <= EPS_T))])
    end = len(held) - int(np.argmin(held[::-1])) if not held.all() else 0  # past the last move: held anyway
    keep[end + 1:] = False
    return tau[keep], values[keep]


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


def _tolerances(group: _Group, reducer) -> dict[tuple, float]:
    """Warped piece key -> the smallest progress error its moves allow, over the group's channels."""
    tol = {key: np.inf for key in group.warped}
    for ch in group.members:
        for first, last in reducer.runs(ch):
            key = _key(ch, first, last)
            if not ch.segments[first].linear and key in tol:
                tol[key] = min(tol[key], _tolerance(ch, first, reducer))
    return tol


def _decimals(tol: float) -> int:
    """The fewest decimals (2..CLOCK_DECIMALS) whose rounding takes at most a quarter of the tolerance."""
    return next((d for d in range(2, CLOCK_DECIMALS) if 0.5 * 10.0 ** -d <= 0.25 * tol), CLOCK_DECIMALS)


def _fitted(s: float, c: float, e: float, part, tol: float) -> tuple[np.ndarray, np.ndarray, int]:
    """(times (k,) s, P (k,), decimals) of a warped piece's clock keys: P within `tol` of the eased
    progress at the segment's 30 Hz samples (as the tracks' keys are), after the keys are written."""
    ts, p = _progress(s, c, e, part)
    decimals = _decimals(tol)
    slope = float(np.max(np.diff(p) / np.diff(ts))) * (c - s)  # the steepest dP/du: a key time's rounding
    rounding = 0.5 * 10.0 ** -decimals + slope * CLOCK_RESOLUTION_S / (c - s)
    room = max(0.5 * tol, tol - rounding)
    grid = GRID_S * np.arange(math.floor(s / GRID_S) + 1, math.ceil(c / GRID_S))
    grid = grid[(grid > s + GRID_S / 4) & (grid < c - GRID_S / 4)]  # not a hair from either end
    xs = np.union1d(ts, grid)
    kt, kp = tube_fit(xs, np.interp(xs, ts, p), room, rising=True, prefer=np.isin(xs, grid))
    return np.round(kt, CLOCK_DECIMALS), kp, decimals


def _busy(a: float, b: float, identity) -> bool:
    """Whether some channel of the clock keeps its own keys between a and b (the clock must run there)."""
    return any(x <= b + EPS_T and y >= a - EPS_T for x, y in identity)


def _clock_keys(group: _Group, tol: dict[tuple, float], duration: float) -> tuple[np.ndarray, np.ndarray]:
    """The clock's (times (n,) s, tau (n,)): tau 0 at 0; each warped piece plays its ease over one unit of
    tau (none when a jump is within every track's tolerance); a gap between pieces where some channel keeps
    its own keys runs at the clip's pace; any other gap (every channel holds) stands still."""
    out_t, out_v, now, done = [0.0], [0.0], 0.0, 0.0
    for key, (s, c, e, part) in sorted(group.warped.items(), key=lambda kv: kv[1][0]):
        if s > done + EPS_T:
            now += s - done if _busy(done, s, group.identity) else 0.0
            out_t.append(s)
            out_v.append(now)
        if tol[key] < 1.0:  # else no track turns far enough on it to show: it takes no tau, a jump
            kt, kp, decimals = _fitted(s, c, e, part, tol[key])
            out_t.extend(kt[1:-1])
            out_v.extend(np.round(now + kp[1:-1], decimals))
            now += 1.0
        out_t.append(c)
        out_v.append(now)
        done = c
    if duration > done + EPS_T:
        out_t.append(duration)
        out_v.append(now + (duration - done if _busy(done, duration, group.identity) else 0.0))
    out_t[-1] = duration
    times, values = np.array(out_t), np.maximum.accumulate(np.array(out_v))
    level = np.diff(values) == 0.0
    inner = np.concatenate([[False], level[:-1] & level[1:], [False]])  # inside a stand-still: no key
    return times[~inner], values[~inner]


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
