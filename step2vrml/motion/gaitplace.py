"""The gait's first pass, vectorised: the solver's plants and style and the (n,) sample times in, every sample's pelvis rotation, feet, hips and body offset (at the highest height the legs allow) out.

The per-sample rules are gait.py's (its module docstring says what they
do); here each branch of them is a mask over all samples. Every value is
the same expression, in the same order, as evaluating the rule for one
sample in Python floats, so no decision flips on a last-bit difference:
sin, cos and pow go through `math` (libm, as the scalar rule did: numpy's
own vectorised ones need not round alike), `max(a, b)` / `min(a, b)` are
`np.where(b > a, b, a)` / `np.where(b < a, b, a)` (Python's tie and NaN
behaviour), and the hips are rotated by one batched matmul, which calls the
same BLAS routine per sample as `quat.rotate` does for one.
tests/test_gait_place.py compares it bit for bit with the per-sample code's
recorded output.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import quat

if TYPE_CHECKING:
    from .gait import Leg, Plant, Style, _Solver

SWING_SLACK = 0.15  # how much a swinging leg may lack of reaching its ankle target, times the leg length


@dataclass(frozen=True, eq=False)
class Foot:
    """One foot at every sample (walking frame, metres and radians)."""

    ankle: np.ndarray  # (n, 3) ankle position
    pitch: np.ndarray  # (n,) foot pitch about +X
    toe: np.ndarray  # (n,) toe joint angle (0 without a toe joint)
    planted: np.ndarray  # (n,) bool: standing on a plant (else swinging)
    swing: np.ndarray  # (n,) how far through its swing, 0..1 (0 where planted)


@dataclass(frozen=True, eq=False)
class Placed:
    """The first pass at every sample."""

    env: np.ndarray  # (n,) how much of the gait's swing is on, 0..1
    phase: np.ndarray  # (n,) radians: pi per step time from the first landing
    bent: np.ndarray | None  # (n,) share of the held elbow angle while braking, NaN before; None: no braking
    pelvis: np.ndarray  # (n, 4) w x y z sacroiliac rotation
    feet: dict[str, Foot]  # 'l', 'r'
    hips: dict[str, np.ndarray]  # (n, 3) hip centers, pelvis turned, before the body offset
    offset: np.ndarray  # (n, 3) body offset: sway, the highest height the legs allow, advance


def libm(fn: Callable[[float], float], xs: np.ndarray) -> np.ndarray:
    """fn (a `math` function) on each element of (n,) xs: libm's results, as the per-sample rule had them."""
    return np.array(list(map(fn, xs.tolist())), dtype=float)


def _pow(xs: np.ndarray, p: float) -> np.ndarray:
    return np.array([x ** p for x in xs.tolist()], dtype=float)


def pymax(a, b):
    """Python's max(a, b) elementwise: b only where b > a."""
    return np.where(b > a, b, a)


def pymin(a, b):
    """Python's min(a, b) elementwise: b only where b < a."""
    return np.where(b < a, b, a)


def rx(angles: np.ndarray) -> np.ndarray:
    """(n, 4) w x y z turns about +X by (n,) angles (libm's cos and sin of the half angles)."""
    half = 0.5 * angles
    zero = np.zeros(len(angles))
    return np.column_stack([libm(math.cos, half), libm(math.sin, half), zero, zero])


def ease(u: np.ndarray) -> np.ndarray:
    """timing.ease on (n,) u (smootherstep, clipped to [0, 1]), in the per-sample rule's operations."""
    u = pymin(1.0, pymax(0.0, u))
    return u * u * u * (u * (6.0 * u - 15.0) + 10.0)


def _turned(v: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(n, 3) v (or (3,)) turned about +X by the angles whose cosines and sines are c, s (n,)."""
    v = np.broadcast_to(v, (len(c), 3))
    return np.column_stack([v[:, 0], c * v[:, 1] - s * v[:, 2], s * v[:, 1] + c * v[:, 2]])


def _about(pivot: np.ndarray, point: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(point turned about pivot by pitch, cos, sin); pivot and point (n, 3)."""
    c, s = libm(math.cos, pitch), libm(math.sin, pitch)
    return pivot + _turned(point - pivot, c, s), c, s


def stance(leg: Leg, z: np.ndarray, land: np.ndarray, lift: np.ndarray, t: np.ndarray, T: float,
           style: Style) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ankle (n, 3), pitch, toe angle) of a foot planted at z from land to lift (each (n,)) at times t."""
    m = len(t)
    shift = np.column_stack([np.zeros(m), np.full(m, style.hover), z])
    roll, rise = style.roll * T, style.rise * T
    ankle_at = leg.ankle_c + shift
    ankle, pitch, toe = ankle_at.copy(), np.zeros(m), np.zeros(m)
    heel = t < land + roll
    off = ~heel & (t > lift - rise)
    if heel.any():
        p = -style.heel_strike * (1.0 - ease((t[heel] - land[heel]) / roll))
        ankle[heel] = _about(leg.heel + shift[heel], ankle_at[heel], p)[0]
        pitch[heel] = p
    if off.any():
        p = style.toe_off * ease((t[off] - (lift[off] - rise)) / rise)
        a, c, s = _about(leg.ball + shift[off], ankle_at[off], p)
        if len(leg.sole):  # the sole curves under the ball: lift the foot so none of it dips below the floor
            rel = leg.sole - leg.ankle_c
            lowest = np.min(c[:, None] * rel[:, 1] - s[:, None] * rel[:, 2], axis=1) + a[:, 1]
            up = pymax(0.0, float(leg.ball[1]) - lowest)
            a = a + np.column_stack([np.zeros(len(p)), up, np.zeros(len(p))])
        ankle[off], pitch[off] = a, p
        if leg.toe:
            toe[off] = -p
    return ankle, pitch, toe


def _lowest(leg: Leg, pitch: np.ndarray, toe: np.ndarray) -> np.ndarray:
    """(n,) height of the foot's lowest point above the ankle (negative) for each pitch and toe angle."""
    c, s = libm(math.cos, pitch), libm(math.sin, pitch)

    def y(v: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
        return c * v[1] - s * v[2]

    ys = [y(p - leg.ankle_c, c, s) for p in (leg.heel, leg.ball)]
    if leg.toe is not None:
        bent = pitch + toe
        ys.append(y(leg.toe_c - leg.ankle_c, c, s) + y(leg.tip - leg.toe_c, libm(math.cos, bent), libm(math.sin, bent)))
    else:
        ys.append(y(leg.tip - leg.ankle_c, c, s))
    out = ys[0]
    for v in ys[1:]:
        out = pymin(out, v)
    return out


def foot(leg: Leg, ps: list[Plant], t: np.ndarray, T: float, style: Style, leg_len: float) -> Foot:
    """One foot at times t: planted on the plant it stands on, else swinging from the last one to the next."""
    lands = np.array([p.land for p in ps])
    lifts = np.array([p.lift for p in ps])
    zs = np.array([p.z for p in ps])
    i = np.searchsorted(lifts, t, side="left")  # the first plant not yet lifted at t
    planted = t >= lands[i]
    n, m = len(t), len(ps) - 1
    ankle, pitch, toe, swing = np.zeros((n, 3)), np.zeros(n), np.zeros(n), np.zeros(n)
    # one pass (each row is its own): the planted samples, then every plant as it lifts (a swing's start)
    # and as it lands (a swing's end; the first plant stands from the start, the last to the end)
    k = i[planted]
    rows = (np.concatenate([zs[k], zs[:-1], zs[1:]]), np.concatenate([lands[k], lands[:-1], lands[1:]]),
            np.concatenate([lifts[k], lifts[:-1], lifts[1:]]), np.concatenate([t[planted], lifts[:-1], lands[1:]]))
    a3, p3, q3 = stance(leg, *rows, T, style)
    held = len(k)
    ankle[planted], pitch[planted], toe[planted] = a3[:held], p3[:held], q3[:held]
    lifting, landing = a3[held:held + m], a3[held + m:]
    flying = ~planted
    if flying.any():
        a, b = i[flying] - 1, i[flying]
        u = (t[flying] - lifts[a]) / (lands[b] - lifts[a])
        start, end = lifting[a], landing[b - 1]
        p = style.toe_off + (-style.heel_strike - style.toe_off) * ease(pymin(1.0, u / 0.85))
        q = -style.toe_off * (1.0 - ease(pymin(1.0, u / 0.3))) if leg.toe else np.zeros(len(u))
        lift = style.clearance * leg_len * libm(math.sin, math.pi * _pow(u, 0.75))
        floor = float(leg.heel[1]) + style.hover
        a3 = start + (end - start) * ease(u)[:, None]
        a3[:, 1] = floor - _lowest(leg, p, q) + lift
        ankle[flying], pitch[flying], toe[flying], swing[flying] = a3, p, q, u
    return Foot(ankle, pitch, toe, planted, swing)


def advance(solver: _Solver, t: np.ndarray) -> np.ndarray:
    """(n,) forward body offset: constant acceleration, the walking speed L/T, then a stop at N*L.

    The walk stops with a constant deceleration; a style with shortening
    strides (the run) eases its speed down to 0 over them (from solver.stop,
    gait.slowdown_start): the speed is v (1 - ease(u)), u going 0..1 to the
    end, so neither the speed nor the acceleration jumps, and the distance it
    covers, v times half that time, lands the body on N*L.
    """
    n, step, T, first, end, style = solver.n, solver.step, solver.T, solver.first, solver.end, solver.style
    total = n * step
    v = step / T
    tau0 = first - T + style.behind * T  # where the steady line crosses 0
    out = np.empty(len(t))
    if style.slowdown and n >= 2:
        start = solver.stop
        if tau0 <= 0 or start < 2.0 * tau0:
            return total * ease(t / end)
        early, steady = t < 2.0 * tau0, (t >= 2.0 * tau0) & (t <= start)
        late = ~(early | steady)
        span = end - start
        u = pymin(1.0, (t[late] - start) / span)
        # the integral of 1 - ease(u) = 1 - 10u^3 + 15u^4 - 6u^5 from 0 to u
        covered = u - _pow(u, 4) * (2.5 - 3.0 * u + u * u)
        out[late] = v * (start - tau0) + v * span * covered
    else:
        tau_e = end - tau0 - n * T
        decel = end - 2.0 * tau_e
        if tau0 <= 0 or tau_e <= 0 or decel < 2.0 * tau0:
            return total * ease(t / end)
        early = t < 2.0 * tau0
        late = ~early & (t > decel)
        steady = ~(early | late)
        out[late] = total - v * _pow(end - t[late], 2) / (4.0 * tau_e)
    out[early] = v * t[early] * t[early] / (4.0 * tau0)
    out[steady] = v * (t[steady] - tau0)
    return out


def envelope(t: np.ndarray, first: float, last: float, end: float, stop: float | None) -> np.ndarray:
    """(n,) how much of the gait's swing (arms, pelvis, sway, lean) is on: eased in over the first step,
    out over the settling, or, from `stop` (the eased stop's start), with the body's speed."""
    rise = ease(t / first)
    if stop is not None and stop < end:
        return rise * (1.0 - ease((t - stop) / (end - stop)))
    return rise * ease((end - t) / (1.3 * (end - last)))


def _pelvis(solver: _Solver, env: np.ndarray, phase: np.ndarray) -> np.ndarray:
    s, n = solver.style, len(env)
    if solver.sac is None:
        return np.tile(quat.identity(), (n, 1))
    yaw, roll = 0.5 * s.yaw * env * libm(math.cos, phase), -0.5 * s.list_ * env * libm(math.sin, phase)
    zero = np.zeros(n)
    return quat.mul(np.column_stack([libm(math.cos, yaw), zero, libm(math.sin, yaw), zero]),
                    np.column_stack([libm(math.cos, roll), zero, zero, libm(math.sin, roll)]))


def _matrices(qs: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices of (n, 4) qs, each quat.to_matrix(q), C-ordered as that one is."""
    w, x, y, z = quat.normalize(qs).T
    m = np.empty((len(qs), 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    m[:, 1, 0], m[:, 1, 1], m[:, 1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    m[:, 2, 0], m[:, 2, 1], m[:, 2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return m


def _rotated(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(n, 3): v (3,) rotated by each of `_matrices`' (n, 3, 3), as quat.rotate does for one: v @ M.T, the
    transposed view (not a transposed copy: BLAS is called on the same layout, so it rounds alike)."""
    return np.matmul(v, m.transpose(0, 2, 1))


def _height(solver: _Solver, t: np.ndarray, feet: dict[str, Foot], hips: dict[str, np.ndarray],
            offset: np.ndarray, env: np.ndarray) -> np.ndarray:
    """(n,) the highest body offset at which each hip is within reach of its ankle (and the run's bounce)."""
    s, leg_len = solver.style, solver.leg_len
    cap = np.zeros(len(t))
    if s.compression:
        for side in "lr":
            for p in solver.plants[side]:
                if math.isfinite(p.land) and math.isfinite(p.lift):
                    on = (p.land < t) & (t < p.lift)
                    cap[on] = cap[on] - s.compression * leg_len * libm(
                        math.sin, math.pi * (t[on] - p.land) / (p.lift - p.land))
        cap = cap - 0.3 * s.compression * leg_len * env
    best = cap
    for side in solver.legs:
        f, hip = feet[side], hips[side]
        reach = np.full(len(t), solver.reach[side])
        fly = ~f.planted  # a swinging leg constrains the height only near its lift and landing
        reach[fly] = reach[fly] + SWING_SLACK * leg_len * np.sqrt(libm(math.sin, math.pi * f.swing[fly]))
        dx, dz = f.ankle[:, 0] - offset[:, 0] - hip[:, 0], f.ankle[:, 2] - offset[:, 2] - hip[:, 2]
        flat = pymax(reach * reach - dx * dx - dz * dz, _pow(0.5 * reach, 2))
        best = pymin(best, f.ankle[:, 1] - hip[:, 1] + np.sqrt(flat))
    return best


def place(solver: _Solver, t: np.ndarray) -> Placed:
    """The first pass at times t (n,): pelvis rotation, feet, hips, body offset with its highest allowed height."""
    s, T = solver.style, solver.T
    env = envelope(t, solver.first, solver.last, solver.end, solver.stop)
    # braking, the elbows stay bent longer than the arms keep swinging (a runner slowing to a
    # stop holds them up until the last strides): the square root of the fading envelope
    bent = None if solver.stop is None else np.where(t > solver.stop, np.sqrt(env), np.nan)
    phase = math.pi * (t - solver.first) / T
    pelvis = _pelvis(solver, env, phase)
    sac_c = np.asarray(solver.sac.center, float) if solver.sac is not None else np.zeros(3)
    feet = {side: foot(leg, solver.plants[side], t, T, s, solver.leg_len) for side, leg in solver.legs.items()}
    turns = _matrices(pelvis)
    hips = {side: sac_c + _rotated(turns, leg.hip_c - sac_c) for side, leg in solver.legs.items()}
    offset = np.column_stack([-s.sway * solver.hip_width * env * libm(math.sin, phase), np.zeros(len(t)),
                              advance(solver, t)])
    offset[:, 1] = _height(solver, t, feet, hips, offset, env)
    return Placed(env, phase, bent, pelvis, feet, hips, offset)
