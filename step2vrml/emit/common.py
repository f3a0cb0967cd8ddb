"""Shared emitter pieces: options in; compact numbers, VRML axis-angle keys and collision-free DEF names out.

Precision of everything the emitters write (one rule for every encoding, so
files are small and byte-identical for identical inputs):

- rotations (axis components and angle) to 4 decimals: an angle error of at
  most 5e-5 rad, ~0.003 degrees (a step of 1e-4 rad is ~0.006 degrees); a
  rotation track with a `resolution` (mm mode: the radians its chain's reach
  allows the rounding) takes per key the fewest decimals, axis and angle
  apart, whose rotation stays that close (a finger's `0 0 -1 1.75`);
- translations to 4 decimals (0.1 mm);
- interpolator keys (fractions of the clip) to 5 decimals (10 us per second
  of clip); times in seconds (JSON) to 5 decimals as well;
- trailing zeros dropped, integral values written without a point, `-0` as `0`.

Quaternions (w, x, y, z) become SFRotation (x, y, z, angle) only here: the
w >= 0 representative, so the angle is in [0, pi]; the identity is `0 0 1 0`.
Taking w >= 0 may flip a key's sign, which is harmless: both players
interpolate OrientationInterpolator keys along the shortest arc, and the
evaluator already keeps neighbouring keys within a half turn of each other.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, Literal

import numpy as np

from ..avatar.scene import Scene, Values, unique_name

ROTATION_DECIMALS = 4
# How far a written rotation axis may be from unit length: players normalise it, but the spec asks for
# a normalised axis and `step2vrml validate` (avatar/validate_anim.py) refuses one off by over 0.005.
AXIS_UNIT_TOL = 0.004
POSITION_DECIMALS = 4
KEY_DECIMALS = 5
TIME_DECIMALS = 5
SCALAR_DECIMALS = 4  # cycleInterval and other seconds/size scalars

Start = Literal["load", "click"]


@dataclass(frozen=True)
class EmitOptions:
    """How the compiled file plays; the same for every encoding."""

    loop: bool = True  # TimeSensor.loop of the started clip (the others loop alike)
    start: Start = "load"  # "load": plays when the file loads; "click": a touch on the body starts it
    strip_animation: bool = False  # drop the avatar's own TimeSensors, interpolators, Scripts, ROUTEs
    title: str | None = None  # page / WorldInfo title; None: from the clip names
    x3dom: str | None = None  # X3DOM page: None or a folder -> x3dom.js/.css beside the page; a URL -> linked there
    width: int = 640  # X3DOM page: canvas size in CSS pixels
    height: int = 480
    caption_size: float | None = None  # caption text height in metres; None: 4.5 % of the avatar's height
    fps: float = 30.0  # frame formats (BVH): frames per second sampled from the tracks
    info: tuple[str, ...] = ()  # metadata lines (a signed text's certainty and sources): WorldInfo info, JSON "info"
    floor: bool = True  # a floor under the feet (emit/world.py); False: --no-floor


def number(value: float, decimals: int) -> int | float:
    """`value` rounded to `decimals`, as an int when integral (so it is written without '.0')."""
    r = round(float(value), decimals)
    if r == int(r) and abs(r) < 1e15:
        return int(r)  # also turns -0.0 into 0
    return r


def numbers(values: Iterable[float], decimals: int) -> list[int | float]:
    return [number(v, decimals) for v in values]


def axis_angles(quaternions: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions w x y z -> (n, 4) axis-angle x y z angle, angle in [0, pi]."""
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    q = np.where(q[:, :1] < 0, -q, q)
    vec = q[:, 1:]
    sin_half = np.linalg.norm(vec, axis=1)
    angle = 2.0 * np.arctan2(sin_half, np.clip(q[:, 0], -1.0, 1.0))
    out = np.zeros((len(q), 4))
    out[:, 2] = 1.0  # identity -> 0 0 1 0
    moving = sin_half > 1e-12
    out[moving, :3] = vec[moving] / sin_half[moving, None]
    out[moving, 3] = angle[moving]
    # A rotation that rounds to angle 0 is written as the canonical identity.
    still = np.round(out[:, 3], ROTATION_DECIMALS) == 0
    out[still] = (0.0, 0.0, 1.0, 0.0)
    return out


# The same clip written in several formats (the gallery writes four) spells each track once: its
# numbers by the quaternions' float64 bytes and the resolution (type and value), a pure function of both.
_ROTATIONS: dict[tuple, list[int | float]] = {}
ROTATIONS_MEMO = 2048  # tracks remembered; the memo starts afresh when it is full


def rotation_items(quaternions: np.ndarray, resolution: float | None = None) -> list[int | float]:
    """Flat SFRotation numbers for an MFRotation keyValue: ROTATION_DECIMALS each, or, given a
    `resolution` (radians), per key the fewest decimals (axis, angle) that keep it that close."""
    q = np.asarray(quaternions, dtype=float)
    key = (q.shape, q.tobytes(), type(resolution), resolution)
    done = _ROTATIONS.get(key)
    if done is None:
        if len(_ROTATIONS) >= ROTATIONS_MEMO:
            _ROTATIONS.clear()
        done = _ROTATIONS[key] = _rotation_items(q, resolution)
    return list(done)


def prepare_rotation_items(tracks: Iterable[tuple[np.ndarray, float | None]]) -> None:
    """Work out `rotation_items` of many (quaternions, resolution) tracks at once, into the memo: the
    fewest-decimals search runs once over all their keys instead of once per track. Each key is worked
    out alone in either case (element-wise operations), so the numbers are the same."""
    todo: dict[tuple, tuple[np.ndarray, float]] = {}
    for quaternions, resolution in tracks:
        q = np.asarray(quaternions, dtype=float)
        key = (q.shape, q.tobytes(), type(resolution), resolution)
        if resolution is not None and key not in _ROTATIONS:
            todo[key] = (q, resolution)
    if len(todo) < 2:
        return
    if len(_ROTATIONS) + len(todo) > ROTATIONS_MEMO:
        _ROTATIONS.clear()
    aas = [axis_angles(q) for q, _ in todo.values()]
    rows = np.concatenate([np.full(len(aa), res, dtype=float) for aa, (_, res) in zip(aas, todo.values())])
    d_axis, d_angle = _shortest_decimals(np.vstack(aas), rows)
    start = 0
    for key, aa in zip(todo, aas):
        stop = start + len(aa)
        _ROTATIONS[key] = _written(aa, d_axis[start:stop], d_angle[start:stop])
        start = stop


def _rotation_items(quaternions: np.ndarray, resolution: float | None) -> list[int | float]:
    if resolution is None:
        return numbers(axis_angles(quaternions).ravel(), ROTATION_DECIMALS)
    aa = axis_angles(quaternions)
    d_axis, d_angle = _shortest_decimals(aa, np.full(len(aa), resolution, dtype=float))
    return _written(aa, d_axis, d_angle)


def _written(aa: np.ndarray, d_axis: np.ndarray, d_angle: np.ndarray) -> list[int | float]:
    """The flat SFRotation numbers of axis-angle rows (n, 4), each row to its (axis, angle) decimals."""
    out: list[int | float] = []
    for row, da, dn in zip(aa, d_axis, d_angle):
        angle = number(row[3], int(dn))
        out.extend((0, 0, 1, 0) if angle == 0 else (*numbers(row[:3], int(da)), angle))
    return out


def _shortest_decimals(aa: np.ndarray, resolution: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per axis-angle row (n, 4), the (axis, angle) decimals, 0..ROTATION_DECIMALS, with the fewest
    digits (3 per axis decimal, 1 per angle decimal; on a tie the finer axis) whose rounded rotation,
    axis normalised as players do, is within its `resolution` ((n,) radians) of the row's and whose rounded axis
    is within AXIS_UNIT_TOL of unit length (the spec's normalised axis). The comparisons are
    on a grid of 1e-6 of the resolution, so a last-bit difference does not change the digits; the
    full ROTATION_DECIMALS stand when nothing coarser fits."""
    n, top = len(aa), ROTATION_DECIMALS
    want = _quats(aa[:, :3], aa[:, 3])
    choices = sorted(((3 * a + b, -a, a, b) for a in range(top + 1) for b in range(top + 1)))
    best_axis = np.full(n, top)
    best_angle = np.full(n, top)
    settled = np.zeros(n, dtype=bool)
    for _, _, da, dn in choices:
        rows = np.flatnonzero(~settled)  # each row is worked out alone, so only the open ones are
        if not len(rows):
            break
        axis = np.round(aa[rows, :3], da)
        angle = np.round(aa[rows, 3], dn)
        length = np.linalg.norm(axis, axis=1)
        # on a grid of 1e-6 of the tolerance, as the error below, so a last bit does not flip it
        ok_axis = ((length > 0) & (np.round(np.abs(length - 1.0) / AXIS_UNIT_TOL, 6) <= 1.0)) | (angle == 0)
        got = _quats(np.where(ok_axis[:, None], axis, (0.0, 0.0, 1.0)), np.where(angle == 0, 0.0, angle))
        cos_half = np.minimum(np.abs(np.einsum("ij,ij->i", got, want[rows])), 1.0)
        err = 2.0 * np.arccos(cos_half)
        fits = rows[ok_axis & (np.round(err / resolution[rows], 6) <= 1.0)]
        best_axis[fits], best_angle[fits] = da, dn
        settled[fits] = True
    return best_axis, best_angle


def _quats(axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(n, 4) w x y z of axis (n, 3, any length but 0) and angle (n,) radians rows."""
    unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    half = 0.5 * np.asarray(angles, dtype=float)[:, None]
    return np.hstack([np.cos(half), np.sin(half) * unit])


def position_items(positions: np.ndarray) -> list[int | float]:
    return numbers(np.asarray(positions, dtype=float).ravel(), POSITION_DECIMALS)


def key_items(times: np.ndarray, duration: float) -> list[int | float]:
    """Interpolator keys: times as fractions of the clip, clipped to [0, 1]."""
    fractions = np.clip(np.asarray(times, dtype=float) / duration, 0.0, 1.0)
    return numbers(fractions, KEY_DECIMALS)


def vals(items: Iterable, bracketed: bool = False) -> Values:
    return Values(list(items), bracketed=bracketed)


_ID_BAD = re.compile(r"[^A-Za-z0-9_]")


def id_part(text: str) -> str:
    """`text` made safe inside a DEF name in every encoding (VRML identifier and XML ID)."""
    cleaned = _ID_BAD.sub("_", text) or "x"
    return cleaned


class Names:
    """DEF names in use in a scene; `fresh` hands out new ones that collide with none."""

    def __init__(self, taken: Iterable[str] = ()) -> None:
        self.taken: set[str] = set(taken)

    @classmethod
    def of(cls, scene: Scene) -> "Names":
        """Every DEF name of the scene graph and of PROTO bodies (kept apart to be safe)."""
        names = cls(n.def_name for n in scene.nodes() if n.def_name)
        for proto in scene.protos().values():
            for st in getattr(proto, "body", ()):
                for node in getattr(st, "walk", lambda: ())():
                    if node.def_name:
                        names.taken.add(node.def_name)
        return names

    def fresh(self, base: str) -> str:
        """`base`, or `base_2`, `base_3`... whichever is free first; reserved from now on."""
        base = id_part(base)
        if base[0].isdigit():
            base = "_" + base
        return unique_name(base, self.taken)


def clip_list(animations) -> list:
    """One Animation or a sequence of them, as a list."""
    if isinstance(animations, (list, tuple)):
        return list(animations)
    return [animations]


def baked_list(animations) -> list:
    """`clip_list` with every clip's shared clocks baked into its tracks (`Animation.baked`): for the
    formats that cannot route a clock into an interpolator (glTF, BVH, JSON)."""
    return [a.baked() for a in clip_list(animations)]
