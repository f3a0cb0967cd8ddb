"""STEP durations (speed words, beats, explicit units) and tempo in, seconds and the easing profile out.

Time has VRML's base, seconds (thesis 2.3.1.3). Speed words and `beat` are
tempo-relative: a beat lasts 60/tempo seconds, 60 bpm by default, so changing
the tempo re-times every relative duration; explicit units (`time(2, second)`)
do not follow the tempo.
"""

from __future__ import annotations

import functools
import math

import numpy as np

DEFAULT_TEMPO_BPM = 60.0  # beats per minute: one beat is one second

# Length of a speed word in beats. The thesis fixes fast = 1 and slow = 3; the
# GUI's very fast / very slow and the `intermedium`/`normal` middle are ours.
SPEED_BEATS: dict[str, float] = {
    "very_fast": 0.5,
    "fast": 1.0,
    "intermedium": 2.0,
    "normal": 2.0,
    "slow": 3.0,
    "very_slow": 5.0,
}

BEAT_WORDS = ("beat", "beats")  # `time(N, beat)`: N beats at the current tempo

# Explicit units: seconds per unit, independent of the tempo.
UNIT_SECONDS: dict[str, float] = {
    "second": 1.0,
    "seconds": 1.0,
    "sec": 1.0,
    "s": 1.0,
    "millisecond": 0.001,
    "milliseconds": 0.001,
    "ms": 0.001,
    "minute": 60.0,
    "minutes": 60.0,
    "min": 60.0,
}

# Every word `duration_seconds` understands, for did-you-mean.
DURATION_WORDS: tuple[str, ...] = tuple(SPEED_BEATS) + BEAT_WORDS + tuple(UNIT_SECONDS)


def beats_to_seconds(beats: float, tempo_bpm: float = DEFAULT_TEMPO_BPM) -> float:
    """Seconds taken by `beats` beats at `tempo_bpm` beats per minute (tempo must be > 0)."""
    if not (tempo_bpm > 0 and math.isfinite(tempo_bpm)):
        raise ValueError(f"tempo must be a positive number of beats per minute, got {tempo_bpm}")
    return float(beats) * 60.0 / float(tempo_bpm)


def duration_seconds(kind: str, amount: float | None, tempo_bpm: float = DEFAULT_TEMPO_BPM) -> float | None:
    """Seconds for a duration, or None when `kind` is not a duration word.

    - a speed word (`fast`): SPEED_BEATS[kind] beats at the tempo; an `amount`
      multiplies it (amount 2 with `fast` is two fast beats' worth);
    - `beat`/`beats`: `amount` beats at the tempo (`time(N, beat)`);
    - a unit (`second`, `ms`, ...): `amount` units, tempo ignored.
    A missing amount counts as 1. Checking the sign of the result is the
    caller's job (it has the span to report).
    """
    n = 1.0 if amount is None else float(amount)
    if kind in SPEED_BEATS:
        return beats_to_seconds(SPEED_BEATS[kind] * n, tempo_bpm)
    if kind in BEAT_WORDS:
        return beats_to_seconds(n, tempo_bpm)
    if kind in UNIT_SECONDS:
        return UNIT_SECONDS[kind] * n
    return None


def ease(u):
    """Ease-in/ease-out progress for normalised time u in [0, 1] (scalar or array; clipped).

    Smootherstep 6u^5 - 15u^4 + 10u^3: monotone, ease(0) = 0, ease(1) = 1,
    and both velocity and acceleration vanish at the ends, so consecutive
    turns join without a visible jerk.
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    out = u * u * u * (u * (6.0 * u - 15.0) + 10.0)
    return float(out) if out.ndim == 0 else out


def ease_velocity(u):
    """d ease / du = 30 u^2 (1 - u)^2 (zero at both ends); scalar or array."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    out = 30.0 * u * u * (1.0 - u) * (1.0 - u)
    return float(out) if out.ndim == 0 else out


# A path of N keys shares one ease over its whole duration: `path_part(T, K, N)` is key K (0-based) of
# such a path lasting T in all. The keys are taken as equally spaced along the path (paths.py puts
# them so), so key K covers progress K/N .. (K+1)/N and starts when the whole path's ease reaches K/N:
# at time fraction ease_inverse(K/N). Its segment plays that slice of the one ease, rescaled to 0..1,
# so the speed runs on across every join and is zero only at the path's two ends.
MAX_PATH_KEYS = 1_000_000  # more keys than this is a mistake; (K+1)/N keeps its precision below it


def ease_inverse(s: float) -> float:
    """The u in [0, 1] with ease(u) = s (s clipped to [0, 1]): bisection, exact to the last bit, and
    symmetric (ease_inverse(1 - s) = 1 - ease_inverse(s), as ease is), so a path's parts mirror."""
    s = min(1.0, max(0.0, float(s)))
    if s > 0.5:
        return 1.0 - ease_inverse(1.0 - s)
    lo, hi = 0.0, 0.5
    for _ in range(60):  # 2**-60 < one ulp of 0.5: the interval closes on the float
        mid = 0.5 * (lo + hi)
        if mid * mid * mid * (mid * (6.0 * mid - 15.0) + 10.0) < s:  # ease(mid), as ease computes it
            lo = mid
        else:
            hi = mid
    return hi if s > 0.0 else 0.0


def path_part(k: int, n: int) -> tuple[float, float]:
    """(a, b), 0 <= a < b <= 1: the time fractions of a whole path (one ease) that key k of n plays.
    Consecutive keys share their joins exactly (b of k is a of k + 1); key 0 starts at 0, key n-1 ends at 1."""
    if not (isinstance(k, int) and isinstance(n, int) and 1 <= n <= MAX_PATH_KEYS and 0 <= k < n):
        raise ValueError(f"a path part is key k of n with 0 <= k < n <= {MAX_PATH_KEYS}, got {k} of {n}")
    return _part_bounds(k, n)


@functools.lru_cache(maxsize=4096)  # a sign's keys ask for the same few parts, three joints each
def _part_bounds(k: int, n: int) -> tuple[float, float]:
    return (ease_inverse(k / n) if k else 0.0, ease_inverse((k + 1) / n) if k + 1 < n else 1.0)


def eased_part(u, part: tuple[float, float] | None):
    """The eased progress 0..1 of a segment at normalised time u (scalar or array, clipped): ease(u)
    alone, or for a path part (a, b) its slice of the whole path's ease, rescaled:
    (ease(a + (b - a) u) - ease(a)) / (ease(b) - ease(a)), exactly 0 at u = 0 and 1 at u = 1."""
    if part is None:
        return ease(u)
    a, b = part
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    ea, eb = ease(a), ease(b)
    out = (ease(a + (b - a) * u) - ea) / (eb - ea)
    out = np.where(u >= 1.0, 1.0, np.where(u <= 0.0, 0.0, out))  # the joins exact, not within an ulp
    return float(out) if out.ndim == 0 else out
