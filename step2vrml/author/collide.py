"""An evaluated animation and its avatar in; warnings where a forearm or hand passes through the torso out.

The torso is a capsule from sacroiliac up to the midpoint of the shoulders,
its radius TORSO_RADIUS_SHARE of the half shoulder width; each forearm
(elbow to wrist) and hand (wrist to the middle finger's base, else a hand's
length on) is a capsule of LIMB_RADIUS_M. Poses are taken at every key time
of the clip in its seconds (tracks on shared clocks baked back to them, so
every clock key counts; at most MAX_SAMPLES of them, evenly picked), by forward
kinematics on the joints of the arm chains only. The rest pose, arms hanging
beside the body, never touches by this measure.
"""

from __future__ import annotations

import numpy as np

from ..diagnostics import Diagnostic, warning
from ..motion import quat

TORSO_RADIUS_SHARE = 0.6  # of half the distance between the shoulder joints
LIMB_RADIUS_M = 0.035  # forearm and hand capsule radius, metres
MAX_SAMPLES = 600  # key times examined per clip
SIDES = {"r": "right", "l": "left"}


def _segment_distance(p1, q1, p2, q2) -> float:
    """The shortest distance between segments p1-q1 and p2-q2 (closest points, clamped)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    c, b = d1 @ r, d1 @ d2
    denom = a * e - b * b
    s = np.clip((b * f - c * e) / denom, 0.0, 1.0) if denom > 1e-12 else 0.0
    t = (b * s + f) / e if e > 1e-12 else 0.0
    if t < 0.0 or t > 1.0:
        t = float(np.clip(t, 0.0, 1.0))
        s = float(np.clip((b * t - c) / a, 0.0, 1.0)) if a > 1e-12 else 0.0
    return float(np.linalg.norm((p1 + d1 * s) - (p2 + d2 * t)))


def _sample(track, t: float) -> np.ndarray:
    times, rots = track.times, track.rotations
    i = int(np.searchsorted(times, t, side="right"))
    if i <= 0:
        return rots[0]
    if i >= len(times):
        return rots[-1]
    span = times[i] - times[i - 1]
    return quat.slerp(rots[i - 1], rots[i], (t - times[i - 1]) / span if span > 0 else 1.0)


class _Chains:
    """Forward kinematics restricted to a few joints and their ancestors."""

    def __init__(self, humanoid, names) -> None:
        self.h = humanoid
        order: list[str] = []
        for name in names:
            chain, n = [], name
            while n is not None and n not in order:
                chain.append(n)
                n = humanoid.joints[n].parent
            order.extend(reversed(chain))
        self.order = order

    def positions(self, pose: dict) -> dict[str, np.ndarray]:
        rot, pos = {}, {}
        for n in self.order:
            j = self.h.joints[n]
            local = pose.get(n, quat.identity())
            c = np.asarray(j.center, dtype=float)
            if j.parent is None:
                rot[n], pos[n] = local, c
            else:
                pc = np.asarray(self.h.joints[j.parent].center, dtype=float)
                pos[n] = pos[j.parent] + quat.rotate(rot[j.parent], c - pc)
                rot[n] = quat.mul(rot[j.parent], local)
        return pos


def body_passes(humanoid, animation) -> list[Diagnostic]:
    """One warning per forearm or hand that enters the torso capsule, at the first key time it does."""
    need = ["sacroiliac", "l_shoulder", "r_shoulder"]
    names = {n: humanoid.joint(n) for n in need + [f"{s}_{p}" for s in SIDES for p in ("elbow", "wrist", "middle1")]}
    if any(names[n] is None for n in need + ["l_elbow", "l_wrist", "r_elbow", "r_wrist"]):
        return []
    real = {k: j.name for k, j in names.items() if j is not None}
    chains = _Chains(humanoid, list(real.values()))
    # in the clip's seconds: a track on a shared clock keys warped seconds, and the baked one keys every clock key
    tracks = {n: tr for n, tr in animation.baked().tracks.items() if n in chains.order}
    if not tracks:
        return []
    times = np.unique(np.concatenate([tr.times for tr in tracks.values()]))
    if len(times) > MAX_SAMPLES:
        times = times[np.linspace(0, len(times) - 1, MAX_SAMPLES).astype(int)]
    rest = chains.positions({})
    half = float(np.linalg.norm(rest[real["l_shoulder"]] - rest[real["r_shoulder"]])) / 2.0
    reach = TORSO_RADIUS_SHARE * half + LIMB_RADIUS_M
    out: list[Diagnostic] = []
    seen: set[str] = set()
    for t in times:
        p = chains.positions({n: _sample(tr, float(t)) for n, tr in tracks.items()})
        base, top = p[real["sacroiliac"]], (p[real["l_shoulder"]] + p[real["r_shoulder"]]) / 2.0
        for s, side in SIDES.items():
            elbow, wrist = p[real[f"{s}_elbow"]], p[real[f"{s}_wrist"]]
            tip = p[real[f"{s}_middle1"]] if f"{s}_middle1" in real else wrist + 0.5 * (wrist - elbow)
            for part, (a, b) in (("forearm", (elbow, wrist)), ("hand", (wrist, tip))):
                key = f"{side} {part}"
                if key not in seen and _segment_distance(a, b, base, top) < reach:
                    seen.add(key)
                    out.append(warning(f"at {t:.2f} s the {key} passes through the torso",
                                       hint="turn the arm less far across the body, or bend it in front"))
    return out
