"""Dense keyframes in, the indices of the few keys that reproduce them within a tolerance out; plus the dense eased samplers.

The evaluator samples every eased turn or move densely (`sample_eased_*`),
concatenates the samples into a track, and `reduce_*_keys` then keeps only
the keys a player needs: between two kept keys the player's interpolation
(slerp for OrientationInterpolator, linear for PositionInterpolator) stays
within the tolerance of every dropped sample. The reduction is Douglas-Peucker
on the interpolation error: split a span at its worst sample until every span
is within tolerance. Every span of one depth, over all the tracks given
together (`reduce_*_tracks`), is split in one vectorised pass, so the total is
O(n * depth) arithmetic in about depth numpy passes.

Rotation error: the angle between slerp and sample (`angle` mode, the same
tolerance for every joint), or the chord that angle sweeps at the joint's
reach, in metres (`reduce_reach_tracks`, `mm` mode: 0.5 degrees is 0.2 mm on
a 2 cm finger bone but 6 mm on the whole arm). The reach (`chain_reach`) is
the farthest the joint's chain can be from its centre, its segment and every
segment below it end to end: a shoulder's error moves the fingertips, not
only the elbow, and a hip's the toes (with the upper leg alone as the lever,
a walk's planted feet slid 15 mm). `Reduction` names the mode and splits its
tolerance between the interpolation (80 %) and the rounding of the written
numbers (20 %, `Reduction.rounding_m`, used by the emitters).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import quat
from .clockmodes import DEFAULT_CLOCKS
from .timing import eased_part


def _spans(times: np.ndarray, i: np.ndarray, j: np.ndarray):
    """The inner samples of every span (i[s], j[s]) at once: (sample index (m,), span of each (m,), params u (m,)).

    u is the interpolation parameter of each sample in its span (0 on a zero-length span).
    """
    lengths = j - i - 1
    span = np.repeat(np.arange(len(i)), lengths)
    starts = np.cumsum(lengths) - lengths
    inner = i[span] + 1 + (np.arange(len(span)) - starts[span])
    dt = (times[j] - times[i])[span]
    safe = np.where(dt > 0, dt, 1.0)
    u = np.where(dt > 0, (times[inner] - times[i][span]) / safe, 0.0)
    return inner, span, u


def _unit_rows(q: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length, as `quat.normalize` does, without its validation (the inputs are checked once)."""
    return q / quat.norms(q, True)


_CONJ = np.array([1.0, -1.0, -1.0, -1.0])
SAMPLES_PER_SECOND = 30.0  # the dense samples of an eased segment, for its keys (timeline) and its clock (clocking)
SAME_INSTANT_S = 1e-9  # seconds: times closer than this are the same instant
# Rows of (n, k) arrays are gathered with .take(idx, axis=0): the same rows as a[idx], ten times faster here.


def _rotation_errors(times, once, twice, i, j):
    """(errors (m,), span of each (m,)): angle between the slerp of each span's ends and each inner sample.

    The slerp is `quat.slerp` written out per span (short way, normalised lerp when the ends
    are nearly equal) and the angle `quat.angles_between`, all spans in one pass. `once` and
    `twice` are the samples normalised once and twice, the values those two functions saw.
    """
    inner, span, u = _spans(times, i, j)
    a, b = twice.take(i, axis=0), twice.take(j, axis=0)  # the ends slerp normalises: rows of `twice`
    d = np.einsum("ij,ij->i", a, b)
    b = np.where((d < 0)[:, None], -b, b)
    d = np.abs(d)
    near = d > 1.0 - 1e-10
    theta = np.arccos(np.minimum(d, 1.0))
    s = np.where(near, 1.0, np.sin(theta))
    th, sn, nr = theta[span], s[span], near[span]
    wa = np.where(nr, 1 - u, np.sin((1 - u) * th) / sn)
    wb = np.where(nr, u, np.sin(u * th) / sn)
    interp = _unit_rows(_unit_rows(wa[:, None] * a.take(span, axis=0) + wb[:, None] * b.take(span, axis=0)))
    # quat.mul(quat.conj(interp), twice[inner]) written out: the same products and sums, column by column
    aw, ax, ay, az = (interp * _CONJ).T
    bw, bx, by, bz = twice.take(inner, axis=0).T
    vector = np.column_stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                              aw * bz + ax * by - ay * bx + az * bw])
    w = aw * bw - ax * bx - ay * by - az * bz
    return 2.0 * np.arctan2(quat.norms(vector), np.abs(w)), span


def _reach_errors(times, once, twice, reaches, i, j):
    """(errors (m,) metres, span of each (m,)): the chord 2 R sin(angle / 2) that each span's slerp
    error turns a point at the track's `reaches` row (metres) through: the most any point of the
    joint's chain moves, whatever the axis of the error and the pose of the joints below."""
    angles, span = _rotation_errors(times, once, twice, i, j)
    return 2.0 * reaches[i][span] * np.sin(0.5 * angles), span


def _position_errors(times, positions, i, j):
    """(errors (m,), span of each (m,)): distance from the line between each span's ends to each inner sample."""
    inner, span, u = _spans(times, i, j)
    u = u[:, None]
    interp = positions.take(i[span], axis=0) * (1.0 - u) + positions.take(j[span], axis=0) * u
    return quat.norms(interp - positions.take(inner, axis=0)), span


# Errors are compared on a grid of 1e-9 of the tolerance. A symmetric ease gives two samples
# exactly equal errors, and another machine's SIMD sin/arccos may differ in the last bit: on
# the grid both round to the same step, so argmax's first-index rule picks the same sample
# everywhere (and the tolerance test gets the same margin), instead of a 1-ulp coin toss.
_GRID = 1e-9


def _quantised(err: np.ndarray, tol: float) -> np.ndarray:
    """Errors as whole steps of _GRID * tol (unchanged when tol is 0)."""
    return np.round(err / (_GRID * tol)) if tol > 0 else err


def _worst(err: np.ndarray, span: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(largest error of each span (count,), offset of its first occurrence in the span (count,))."""
    lengths = np.bincount(span, minlength=count)
    starts = np.cumsum(lengths) - lengths
    top = np.maximum.reduceat(err, starts)
    hits = np.flatnonzero(err == top[span])
    at = span[hits]
    first = hits[np.concatenate(([True], at[1:] != at[:-1]))]  # on a tie, the lowest index: a fixed rule
    return top, first - starts


def _douglas_peucker(lengths: list[int], errors, tol: float) -> list[np.ndarray]:
    """Per track of the concatenated samples, its sorted kept indices (its first and last always)
    so that errors(i, j) <= tol (to 1e-9 tol) on every kept span.

    Every span of one depth, over all tracks, is split in the same vectorised pass; a span's
    split depends on that span alone, so the kept set is the one a span-by-span recursion finds.
    """
    starts = np.cumsum([0, *lengths])
    keep = np.zeros(int(starts[-1]), dtype=bool)
    firsts = np.array([o for o, n in zip(starts, lengths) if n], dtype=int)
    lasts = np.array([o + n - 1 for o, n in zip(starts, lengths) if n], dtype=int)
    keep[firsts] = keep[lasts] = True
    limit = _quantised(np.array([tol]), tol)[0]
    i, j = firsts, lasts
    while len(i):
        wide = j - i >= 2
        i, j = i[wide], j[wide]
        if not len(i):
            break
        err, span = errors(i, j)
        top, worst = _worst(_quantised(err, tol), span, len(i))
        split = top > limit
        k = i[split] + 1 + worst[split]
        keep[k] = True
        i, j = np.concatenate([i[split], k]), np.concatenate([k, j[split]])
    return [np.flatnonzero(keep[o : o + n]) for o, n in zip(starts, lengths)]


def _check(times, values, width: int, what: str) -> tuple[np.ndarray, np.ndarray]:
    times = np.asarray(times, dtype=float).reshape(-1)
    values = np.asarray(values, dtype=float)
    if values.shape != (len(times), width):
        raise ValueError(f"{what}: expected ({len(times)}, {width}) values, got {values.shape}")
    if len(times) > 1 and np.any(np.diff(times) < 0):
        raise ValueError(f"{what}: times must be non-decreasing")
    return times, values


def _joined(tracks, width: int, what: str) -> tuple[list[int], np.ndarray, np.ndarray]:
    """(length of each track, all times (n,), all values (n, width)) of checked (times, values) tracks."""
    checked = [_check(t, v, width, what) for t, v in tracks]
    lengths = [len(t) for t, _ in checked]
    times = np.concatenate([np.zeros(0), *(t for t, _ in checked)])
    values = np.concatenate([np.zeros((0, width)), *(v for _, v in checked)])
    return lengths, times, values


def reduce_rotation_tracks(tracks, tol_deg: float = 0.5) -> list[np.ndarray]:
    """`reduce_rotation_keys` of every (times, quats) track, all reduced together in one set of passes."""
    lengths, times, quats = _joined(tracks, 4, "rotation keys")
    once = quat.normalize(quats) if len(quats) else quats
    twice = _unit_rows(once) if len(quats) else quats
    tol = math.radians(tol_deg)
    return _douglas_peucker(lengths, lambda i, j: _rotation_errors(times, once, twice, i, j), tol)


def reduce_reach_tracks(tracks, reaches, tol_m: float = 0.002) -> list[np.ndarray]:
    """Like `reduce_rotation_tracks`, but the error is the chord, in metres, that the angle error
    sweeps at each track's reach: `reaches` (k,) float, metres (`chain_reach`)."""
    lengths, times, quats = _joined(tracks, 4, "rotation keys")
    rows = np.repeat(np.asarray(reaches, dtype=float).reshape(len(lengths)), lengths)
    once = quat.normalize(quats) if len(quats) else quats
    twice = _unit_rows(once) if len(quats) else quats
    return _douglas_peucker(lengths, lambda i, j: _reach_errors(times, once, twice, rows, i, j), tol_m)


def chain_reach(joints) -> dict[str, float]:
    """Joint name -> metres: the farthest any point of the joint's chain (its segment's far end and
    every joint below with theirs) can be from its centre, the lengths along the chain added (the
    most a bent chain can reach), for the joints with some geometry below them.

    `joints`: name -> avatar Joint (center, children, segment_length, rest_direction)."""
    out: dict[str, float] = {}

    def reach(name: str) -> float:
        if name not in out:
            joint = joints[name]
            best = float(joint.segment_length or 0.0)
            for child in joint.children:
                if child in joints:
                    gap = float(np.linalg.norm(np.asarray(joints[child].center, float) - np.asarray(joint.center, float)))
                    best = max(best, gap + reach(child))
            out[name] = best
        return out[name]

    for name in joints:
        reach(name)
    return {name: r for name, r in out.items() if r > 0.0}


@dataclass(frozen=True)
class Reduction:
    """How rotation tracks are reduced: `angle` (tol degrees, the same for every joint) or `mm`
    (tol millimetres at each joint's chain reach, interpolation and rounding together; a joint
    with no reach, and the body, is held to the angle a point LEVER_FALLBACK_M from it turns
    through for tol mm); and whether joint tracks share clocks (`--clocks`)."""

    mode: str = "mm"  # "mm" or "angle"
    tol: float = 2.0  # millimetres (mm) or degrees (angle)
    clocks: str = "none"  # "none": every track on the clip's TimeSensor; "shared": eased moves on clocks (clocking.py)

    @classmethod
    def clocked(cls, command: str, clocks: str | None = None) -> "Reduction":
        """The default reduction with `clocks` (one of CLOCK_MODES), or `command`'s default when None."""
        return cls(clocks=DEFAULT_CLOCKS[command] if clocks is None else clocks)

    @classmethod
    def parse(cls, text: str) -> "Reduction":
        """`angle:0.5` or `mm:2` (a bare mode takes its default tolerance); ValueError otherwise."""
        mode, _, tol = text.strip().partition(":")
        if mode not in ("angle", "mm"):
            raise ValueError(f"--reduce: unknown mode {mode!r} (angle:DEGREES or mm:MILLIMETRES)")
        try:
            value = float(tol) if tol else (0.5 if mode == "angle" else 2.0)
        except ValueError:
            raise ValueError(f"--reduce: {tol!r} is not a number") from None
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"--reduce: the tolerance must be a positive number, not {tol}")
        return cls(mode, value)

    def interpolation_m(self) -> float:
        """mm mode: metres the interpolation between kept keys may be off (the rest is rounding's)."""
        return (1.0 - ROUNDING_SHARE) * self.tol / 1000.0

    def rounding_m(self) -> float:
        """mm mode: metres the written (rounded) keys may add at a chain's reach."""
        return ROUNDING_SHARE * self.tol / 1000.0

    def fallback_deg(self) -> float:
        """The angle tolerance, degrees, for tracks with no lever."""
        return self.tol if self.mode == "angle" else math.degrees(self.tol / 1000.0 / LEVER_FALLBACK_M)


LEVER_FALLBACK_M = 0.5
ROUNDING_SHARE = 0.2  # mm mode: the part of the tolerance left to the written numbers' rounding


def reduce_position_tracks(tracks, tol_m: float = 0.001) -> list[np.ndarray]:
    """`reduce_position_keys` of every (times, positions) track, all reduced together."""
    lengths, times, positions = _joined(tracks, 3, "position keys")
    return _douglas_peucker(lengths, lambda i, j: _position_errors(times, positions, i, j), tol_m)


def reduce_rotation_keys(times, quats, tol_deg: float = 0.5) -> np.ndarray:
    """Indices of the rotation keys to keep: slerp between kept keys is within tol_deg of every sample."""
    return reduce_rotation_tracks([(times, quats)], tol_deg)[0]


def reduce_position_keys(times, positions, tol_m: float = 0.001) -> np.ndarray:
    """Indices of the position keys to keep: linear interpolation is within tol_m metres of every sample."""
    return reduce_position_tracks([(times, positions)], tol_m)[0]


def sample_times(t0: float, t1: float, samples_per_second: float = 30.0) -> np.ndarray:
    """Uniform times from t0 to t1 inclusive, at most 1/samples_per_second apart; t1 == t0 gives [t0, t0]."""
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 >= t0):
        raise ValueError(f"sampling needs finite t0 <= t1, got {t0}, {t1}")
    if samples_per_second <= 0:
        raise ValueError("samples_per_second must be positive")
    n = max(2, int(math.ceil((t1 - t0) * samples_per_second - 1e-9)) + 1)
    out = np.linspace(t0, t1, n)
    out[-1] = t1  # exact end, so the next segment joins without a gap
    return out


def _progress(times: np.ndarray, t0: float, t1: float, part: tuple[float, float] | None) -> np.ndarray:
    if t1 <= t0:
        return np.array([0.0, 1.0])  # an instant change: a jump from the start to the end value
    return eased_part((times - t0) / (t1 - t0), part)


def sample_eased_rotation(q0, q1, t0: float, t1: float, samples_per_second: float = 30.0,
                          part: tuple[float, float] | None = None):
    """(times (n,), quats (n, 4)) of the eased slerp from q0 at t0 to q1 at t1, in q0's hemisphere;
    `part`: the segment plays that slice of a whole path's ease (`timing.eased_part`)."""
    times = sample_times(t0, t1, samples_per_second)
    # slerp starts exactly at q0 and takes the short way, so the keys share q0's hemisphere.
    return times, quat.slerp(q0, q1, _progress(times, t0, t1, part))


def sample_eased_position(p0, p1, t0: float, t1: float, samples_per_second: float = 30.0,
                          part: tuple[float, float] | None = None):
    """(times (n,), positions (n, 3)) of the eased straight-line move from p0 at t0 to p1 at t1 (`part`: as above)."""
    times = sample_times(t0, t1, samples_per_second)
    p0 = np.asarray(p0, dtype=float).reshape(3)
    p1 = np.asarray(p1, dtype=float).reshape(3)
    u = _progress(times, t0, t1, part)[:, None]
    return times, p0 * (1.0 - u) + p1 * u
