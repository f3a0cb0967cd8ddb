"""SiGML motions (directed, circular, wrist, finger play) and the avatar's scale in; key-frame paths of the hand's reference point and rotation out.

A `Path` is relative to where the hand is when it starts: a list of keys,
each a displacement from that start (metres, humanoid coordinates), an
optional extra rotation (world frame, applied on top of the hand's
rotation) and an optional finger bending, with its duration in beats.
`par` merges paths key by key; the mirrored hand takes `Path.mirrored`.

Sizes and durations are our documented defaults (DEFAULTS below; beats at
60 per minute are seconds); sizes are in units of the avatar's shoulder
width W, so a sign scales with the body.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..motion import quat

# Default timings (beats) and sizes (units of the shoulder width W).
DEFAULTS = {
    "transition": 0.5,   # from rest (or the previous sign) into the first posture
    "move": 0.5,         # one straight movement of normal size
    "circle": 0.9,       # one full circle
    "wrist": 0.6,        # one wrist nod / swing / twist (there and back)
    "fingerplay": 0.6,   # one wiggle of the fingers
    "change": 0.3,       # a handshape or orientation change without movement
    "hold": 0.3,         # the final posture held
    "rest": 0.5,         # back to the rest pose
}
SIZE = {"small": 0.6, None: 1.0, "big": 1.6, "large": 1.6}  # factor on the normal size and duration
MOVE_LENGTH = 0.33   # W: a normal straight movement (about 13 cm)
CIRCLE_RADIUS = 0.16  # W
CIRCLE_KEYS = 16  # a full circle: one ease over all of them (flows), so keys cost no stops; 16 sag 1 mm
ARC_BULGE = 0.25     # of the movement's length
ARC_KEYS = 8  # an arc: one ease over all of them (flows), so more keys cost no stops; 4 drew a tent
WRIST_ANGLE = math.radians(25)
# When a path's keys share one ease (`flows`): the hand stops at a key where its path turns more than
# this (a corner, a reversal: a signer stops there too) or its steps change length more than this
# factor (two movements, not one); a key moving the reference point less than STILL_M moves nothing.
FLOW_TURN_DEG = 80.0
FLOW_STEP_RATIO = 2.0
STILL_M = 1e-4


@dataclass(frozen=True)
class Key:
    """One key of a path: where the reference point is (from the path's start) and how long it takes to get there."""

    offset: np.ndarray  # (3,) metres from the path's start
    duration: float  # beats from the previous key
    turn: np.ndarray | None = None  # (4,) w x y z extra world rotation of the hand, from the start; None = unchanged
    bend: str | None = None  # a bending of the selected fingers (hamnosys.step), None = the handshape's own
    label: str = ""  # the movement this key ends ("hammoveu"), for the movement list


@dataclass(frozen=True)
class Path:
    keys: tuple[Key, ...] = ()

    @property
    def duration(self) -> float:
        return sum(k.duration for k in self.keys)

    @property
    def end(self) -> np.ndarray:
        return self.keys[-1].offset if self.keys else np.zeros(3)

    def then(self, other: Path) -> Path:
        """This path, then `other` starting where this one ends."""
        shift, turn = self.end, self.end_turn
        moved = [replace(k, offset=k.offset + shift,
                         turn=(k.turn if turn is None else quat.mul(k.turn, turn) if k.turn is not None else turn))
                 for k in other.keys]
        return Path(self.keys + tuple(moved))

    @property
    def end_turn(self) -> np.ndarray | None:
        for k in reversed(self.keys):
            if k.turn is not None:
                return k.turn
        return None

    def mirrored(self, axis: int = 0) -> Path:
        """The mirror image across the plane normal to `axis` (0: left-right)."""
        m = np.ones(3)
        m[axis] = -1.0

        def mq(q):
            if q is None:
                return None
            v = q[1:] * -m  # a reflection flips the rotation axis' components in the plane
            return np.array([q[0], *v])

        return Path(tuple(replace(k, offset=k.offset * m, turn=mq(k.turn)) for k in self.keys))

    def reversed_back(self) -> Path:
        """The path run backwards from its end to its start (as a continuation of it)."""
        if not self.keys:
            return self
        pts = [np.zeros(3)] + [k.offset for k in self.keys]
        keys = [Key(pts[i] - self.end, self.keys[i].duration) for i in range(len(self.keys) - 1, -1, -1)]
        label = next((k.label for k in reversed(self.keys) if k.label), "")
        keys[-1] = replace(keys[-1], label=label + "_back" if label else "")
        return Path(tuple(keys))

    def scaled_time(self, factor: float) -> Path:
        return Path(tuple(replace(k, duration=k.duration * factor) for k in self.keys))


def par(paths: list[Path]) -> Path:
    """Paths at the same time: displacements added key by key (resampled to the longest), the last turn and bend win."""
    paths = [p for p in paths if p.keys]
    if not paths:
        return Path()
    if len(paths) == 1:
        return paths[0]
    n = max(len(p.keys) for p in paths)
    total = max(p.duration for p in paths)
    keys = []
    for k in range(n):
        offset, turn, bend, labels = np.zeros(3), None, None, []
        for p in paths:
            j = min(len(p.keys) - 1, math.ceil((k + 1) * len(p.keys) / n) - 1)
            key = p.keys[j]
            offset = offset + key.offset
            turn = key.turn if key.turn is not None else turn
            bend = key.bend if key.bend is not None else bend
            if k == n - 1 and key.label:
                labels.append(key.label)
        keys.append(Key(offset, total / n, turn, bend, "+".join(labels)))
    return Path(tuple(keys))


def _perpendicular(v: np.ndarray, hint: np.ndarray) -> np.ndarray:
    p = hint - np.dot(hint, v) * v
    if np.linalg.norm(p) < 1e-6:
        p = quat.perpendicular(v)
    return p / np.linalg.norm(p)


def directed(vector: np.ndarray, size: str | None, width: float, label: str, *, curve: np.ndarray | None = None,
             curve_size: str | None = None, zigzag: str | None = None, factor: float = 1.0) -> Path:
    """A straight (or arced, or zigzag) movement along `vector` (unit); `curve_size` scales an arc's bulge."""
    s = SIZE.get(size, 1.0)
    length = MOVE_LENGTH * width * s
    duration = DEFAULTS["move"] * math.sqrt(s) * factor
    end = vector * length
    if curve is not None:
        bulge = _perpendicular(vector, curve) * ARC_BULGE * length * 2 * SIZE.get(curve_size, 1.0)
        pts = [end * s + bulge * math.sin(math.pi * s) for s in _equal_steps(end, bulge, ARC_KEYS)]
    elif zigzag:
        side = _perpendicular(vector, np.array([0.0, 1.0, 0.0]) if abs(vector[1]) < 0.9 else np.array([1.0, 0, 0]))
        n = 6
        amp = 0.12 * length
        pts = [end * (i / n) + side * amp * (0 if i == n else (1 if i % 2 else -1)) for i in range(1, n + 1)]
    else:
        pts = [end]
    keys = [Key(p, duration / len(pts)) for p in pts]
    keys[-1] = replace(keys[-1], label=label)
    return Path(tuple(keys))


def _equal_steps(end: np.ndarray, bulge: np.ndarray, n: int) -> list[float]:
    """The n curve parameters s (0 < s <= 1, the last exactly 1) that cut the arc s -> end s + bulge sin(pi s)
    into n pieces of equal length, so its keys are equally spaced, as one ease over the path wants (`flows`)."""
    s = np.linspace(0.0, 1.0, 257)
    pts = np.outer(s, end) + np.outer(np.sin(np.pi * s), bulge)
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    cuts = np.interp(length[-1] * np.arange(1, n) / n, length, s)
    return [float(c) for c in cuts] + [1.0]


CLOCK = {"u": 0, "ur": 1, "r": 2, "dr": 3, "d": 4, "dl": 5, "l": 6, "ul": 7}


def circular(axis: np.ndarray, size: str | None, width: float, label: str, *, start: str | None = None,
             end: str | None = None, clockplus: bool = False, factor: float = 1.0,
             ellipse: np.ndarray | None = None) -> Path:
    """A circle in the plane normal to `axis`, counterclockwise about it, through the hand's start point.

    The start point sits at clock position `start` of the circle (default: its bottom,
    for a vertical circle; its near side for a horizontal one); `end` stops it early.
    An `ellipse` direction stretches the circle 1.4 times along it and squeezes it
    to 0.6 across.
    """
    r = CIRCLE_RADIUS * width * SIZE.get(size, 1.0)
    up = _perpendicular(axis, np.array([0.0, 1.0, 0.0]) if abs(axis[1]) < 0.9 else np.array([0.0, 0.0, 1.0]))
    right = np.cross(up, axis)
    long = None
    if ellipse is not None:
        e = ellipse - np.dot(ellipse, axis) * axis
        long = e / np.linalg.norm(e) if np.linalg.norm(e) > 1e-6 else None

    def at(clock: float) -> np.ndarray:
        a = clock * math.pi / 4  # clockwise on the clock face seen along -axis: counterclockwise about axis
        v = up * math.cos(a) + right * math.sin(a)
        if long is not None:
            across = np.cross(axis, long)
            v = 1.4 * np.dot(v, long) * long + 0.6 * np.dot(v, across) * across
        return v
    c0 = CLOCK.get(start or "d", 4)
    sweep = 8.0
    if end is not None and end in CLOCK:
        sweep = (CLOCK[end] - c0) % 8 or 8.0
    if clockplus:
        sweep += 4.0
    n = max(2, round(CIRCLE_KEYS * sweep / 8))
    centre = -r * at(c0)
    duration = DEFAULTS["circle"] * (sweep / 8) * factor * math.sqrt(SIZE.get(size, 1.0))
    keys = [Key(centre + r * at(c0 + sweep * i / n), duration / n) for i in range(1, n + 1)]
    keys[-1] = replace(keys[-1], label=label)
    return Path(tuple(keys))


def wrist(kind: str, fingers: np.ndarray, palm: np.ndarray, size: str | None, label: str,
          factor: float = 1.0) -> Path | None:
    """A wrist motion as turns of the hand: nodding about the knuckles' line, swinging about the palm normal, twisting about the fingers."""
    axes = {"nodding": np.cross(fingers, palm), "swinging": palm, "twisting": fingers}
    if kind not in axes:
        return None
    a = WRIST_ANGLE * SIZE.get(size, 1.0)
    half = DEFAULTS["wrist"] * factor / 2
    there = quat.from_axis_angle(axes[kind], a)
    return Path((Key(np.zeros(3), half, there), Key(np.zeros(3), half, quat.identity(), label=label)))


def fingerplay(label: str, factor: float = 1.0) -> Path:
    """The selected fingers bend (hooked) and straighten again, twice."""
    d = DEFAULTS["fingerplay"] * factor / 4
    z = np.zeros(3)
    return Path((Key(z, d, None, "hooked"), Key(z, d, None, "none"), Key(z, d, None, "hooked"),
                 Key(z, d, None, "none", label)))


def toward(target_offset: np.ndarray, label: str, duration: float) -> Path:
    """A straight move to a given displacement (a target location)."""
    return Path((Key(np.asarray(target_offset, float), duration, label=label),))


def hold(duration: float, label: str = "") -> Path:
    return Path((Key(np.zeros(3), duration, label=label),))


def holds_still(path: Path) -> bool:
    """Whether no key of the path moves the reference point, turns the hand or bends the fingers."""
    return all(float(np.linalg.norm(k.offset)) <= STILL_M and k.bend is None
               and (k.turn is None or quat.angle_between(k.turn, quat.identity()) <= 1e-9) for k in path.keys)


def flows(path: Path) -> list[bool | None]:
    """For each join between consecutive keys (n - 1 of them), whether the hand moves on through it:
    both keys move the reference point (no hold, no wrist-only or finger key, no bending), the path turns
    there by at most FLOW_TURN_DEG, the steps differ in length by at most FLOW_STEP_RATIO, and the
    hand's extra rotation does not reverse; None where the hand is still on both sides (it neither
    flows nor stops: the other hand decides). The keys of a run of flowing joins share one ease
    (realise.py writes them as `path_part`s); at any other join the hand stops, as before."""
    keys = path.keys
    if len(keys) < 2:
        return []
    steps = np.diff(np.vstack([np.zeros(3)] + [k.offset for k in keys]), axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    turns = np.zeros((len(keys), 3))  # each key's extra rotation as a rotation vector
    if any(k.turn is not None for k in keys):
        turn = quat.identity()
        for i, k in enumerate(keys):
            new = k.turn if k.turn is not None else turn
            axis, angle = quat.to_axis_angle(quat.mul(new, quat.conj(turn)))
            turns[i] = np.asarray(axis) * angle
            turn = new
    bent = np.array([k.bend is not None for k in keys])
    still = (lengths <= STILL_M) & (np.linalg.norm(turns, axis=1) <= 1e-9) & ~bent
    a, b = lengths[:-1], lengths[1:]
    ok = (a > STILL_M) & (b > STILL_M) & ~bent[:-1] & ~bent[1:]
    ok &= np.einsum("ij,ij->i", steps[:-1], steps[1:]) >= math.cos(math.radians(FLOW_TURN_DEG)) * a * b
    ok &= np.maximum(a, b) <= FLOW_STEP_RATIO * np.minimum(a, b)
    ok &= np.einsum("ij,ij->i", turns[:-1], turns[1:]) >= 0.0
    return [None if still[k] and still[k + 1] else bool(ok[k]) for k in range(len(keys) - 1)]
