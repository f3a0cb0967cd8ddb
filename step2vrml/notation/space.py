"""A humanoid and SiGML gestural values (directions, palm orientations, locations, sides, distances) in; vectors, hand rotations and target points in humanoid coordinates out.

Frames: humanoid coordinates at rest (metres, +Y up, +Z the signer's front,
+X the signer's left). HamNoSys letters: u/d up/down, l/r the signer's
left/right (+X/-X), o out from the body (+Z), i in toward it (-Z).

The hand: at rest its axis (wrist -> middle knuckle) is `axis` and its palm
normal `normal` (measured on the avatar: the palm faces the thigh), so a
wanted pose (fingers along D, palm toward P) is the rotation taking
(axis, normal) to (D, P'), P' the palm direction made perpendicular to D.
Palm orientations are read as HamNoSys draws them, for fingers pointing
out (o) and carried with the fingers: the shortest turn from o to D turns
the palm too (so with fingers up, palm "d" is away from the body and "u"
toward it); a palm already perpendicular to D stays as named.

Locations are computed from THIS avatar: face parts from its skullbase (and
its anthropometric sites when it has plausible ones: sellion, tragion,
skull_vertex, ...), body parts from its shoulders and sacroiliac, every
offset in units of the avatar's shoulder width W (about 0.39 m on the
shipped avatars) so a sign scales with the body. The numbers are our
engineering values (no source gives HamNoSys locations in numbers), fitted
to the shipped avatars' proportions. Each location is a surface point and an
outward normal; the distance (touch, close, default, armextended) moves the
target out along the normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..avatar.model import Humanoid
from ..motion import quat

LETTERS = {"u": (0.0, 1.0, 0.0), "d": (0.0, -1.0, 0.0), "l": (1.0, 0.0, 0.0),
           "r": (-1.0, 0.0, 0.0), "o": (0.0, 0.0, 1.0), "i": (0.0, 0.0, -1.0)}
OUT = np.array(LETTERS["o"])


def direction(value: str) -> np.ndarray | None:
    """The unit vector of a direction string ("u", "dil", ...), None if it is not one."""
    if not value or any(c not in LETTERS for c in value):
        return None
    v = np.sum([LETTERS[c] for c in value], axis=0)
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else None


def mirror(v: np.ndarray) -> np.ndarray:
    """The left-right mirror image of a vector (x -> -x)."""
    return np.array([-v[0], v[1], v[2]])


def mirror_quat(q: np.ndarray) -> np.ndarray:
    """The mirror image of a rotation under x -> -x: (w, x, y, z) -> (w, x, -y, -z)."""
    return np.array([q[0], q[1], -q[2], -q[3]])


def _arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shortest rotation taking unit a to unit b (about Y when opposite)."""
    c = float(np.dot(a, b))
    if c < -1 + 1e-9:
        return quat.from_axis_angle((0.0, 1.0, 0.0), math.pi)
    axis = np.cross(a, b)
    if np.linalg.norm(axis) < 1e-12:
        return quat.identity()
    return quat.from_axis_angle(axis, math.acos(max(-1.0, min(1.0, c))))


def palm_vector(fingers: np.ndarray, palm: np.ndarray) -> np.ndarray:
    """The palm normal for fingers along `fingers` and a named palm direction (module docstring)."""
    p = palm
    if abs(float(np.dot(p, fingers))) > 0.5:
        p = quat.rotate(_arc(OUT, fingers), palm)
    p = p - np.dot(p, fingers) * fingers
    n = float(np.linalg.norm(p))
    if n < 1e-6:  # cannot happen after the turn, but never divide by nothing
        p = np.cross(fingers, LETTERS["l"]) if abs(fingers[0]) < 0.9 else np.cross(fingers, LETTERS["u"])
        n = float(np.linalg.norm(p))
    return p / n


_ROTATIONS: dict[tuple, np.ndarray] = {}  # a few hundred distinct (hand, fingers, palm) keys at most


@dataclass(frozen=True)
class HandFrame:
    """One hand at rest: where it is and which way it points (humanoid coordinates, metres)."""

    side: str  # "r" or "l"
    wrist: np.ndarray  # (3,) the wrist joint's center
    axis: np.ndarray  # (3,) unit, wrist -> middle knuckle (the extended fingers' direction)
    normal: np.ndarray  # (3,) unit, out of the palm
    reference: np.ndarray  # (3,) offset wrist -> the hand's reference point (the palm's center) at rest

    def rotation(self, fingers: np.ndarray, palm: np.ndarray) -> np.ndarray:
        """(4,) w x y z: the hand's world rotation from rest for fingers along `fingers`, palm toward `palm`."""
        key = (self.side, *self.axis, *self.normal, *fingers, *palm)
        found = _ROTATIONS.get(key)
        if found is None:
            found = _ROTATIONS[key] = self._rotation(np.asarray(fingers, float), np.asarray(palm, float))
        return found

    def _rotation(self, fingers: np.ndarray, palm: np.ndarray) -> np.ndarray:
        want_p = palm_vector(fingers, palm)
        rest = np.column_stack([self.axis, self.normal, np.cross(self.axis, self.normal)])
        want = np.column_stack([fingers, want_p, np.cross(fingers, want_p)])
        return quat.from_matrix(want @ rest.T)

    def wrist_for(self, point: np.ndarray, q: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        """Where the wrist must be for the reference point (default: the palm's center) to be at `point` with the hand at rotation q."""
        w, x, y, z = (float(v) for v in q)
        vx, vy, vz = (float(v) for v in (self.reference if reference is None else reference))
        # v + 2 u x (u x v + w v), u = (x, y, z): the rotation of a vector by a unit quaternion
        cx, cy, cz = y * vz - z * vy + w * vx, z * vx - x * vz + w * vy, x * vy - y * vx + w * vz
        return point - np.array([vx + 2 * (y * cz - z * cy), vy + 2 * (z * cx - x * cz), vz + 2 * (x * cy - y * cx)])


FINGER_NAMES = {2: "index", 3: "middle", 4: "ring", 5: "pinky"}


def finger_point(h: Humanoid, side: str, digit: int, part: str) -> np.ndarray | None:
    """A finger part's rest position: tip/pad/nail at the fingertip (the _distal_tip site, else one
    segment past the last joint), midjoint at the middle joint, base at the knuckle; None if unknown."""
    finger = FINGER_NAMES.get(digit)
    joints = [h.joint(f"{side}_{finger}{k}") for k in (1, 2, 3)] if finger else []
    if not joints or any(j is None for j in joints):
        return None
    c1, c2, c3 = (np.asarray(j.center, float) for j in joints)
    if part in ("tip", "pad", "nail"):
        site = h.sites.get(f"{side}_{finger}_distal_tip")
        return np.asarray(site.position, float) if site is not None else c3 + 0.8 * (c3 - c2)
    return {"midjoint": c2, "base": c1}.get(part)


def _center(h: Humanoid, name: str) -> np.ndarray:
    joint = h.joint(name)
    if joint is None:
        raise KeyError(name)
    return np.asarray(joint.center, dtype=float)


def _unit(v) -> np.ndarray:
    return np.asarray(v, float) / float(np.linalg.norm(v))


def hand_frame(h: Humanoid, side: str) -> HandFrame:
    """The hand's rest frame, measured from its joint centers (module docstring)."""
    wrist = _center(h, f"{side}_wrist")
    try:
        knuckle = _center(h, f"{side}_middle1")
        thumbward = _center(h, f"{side}_index1") - _center(h, f"{side}_pinky1")
    except KeyError:  # no finger joints (LOA 1): the forearm's direction, palm toward the thigh
        knuckle = wrist + 0.09 * _unit(wrist - _center(h, f"{side}_elbow"))
        thumbward = np.array(LETTERS["o"])
    axis = _unit(knuckle - wrist)
    thumbward = _unit(thumbward - np.dot(thumbward, axis) * axis)
    normal = np.cross(thumbward, axis) * (1.0 if side == "r" else -1.0)
    return HandFrame(side, wrist, axis, normal, 0.55 * (knuckle - wrist))


# ---------------------------------------------------------------- locations

# name -> (anchor, (dx, dy, dz) in W, normal, paired): dx toward the hand's own side
# when `paired` (ears, cheeks: the hand's own side unless a side is given).
FACE = {
    "headtop": ((0.0, 0.34, -0.05), "u", False), "head": ((0.0, 0.22, 0.17), "o", False),
    "forehead": ((0.0, 0.17, 0.20), "o", False), "eyebrows": ((0.0, 0.09, 0.20), "o", False),
    "eyes": ((0.0, 0.03, 0.18), "o", False), "nose": ((0.0, -0.05, 0.26), "o", False),
    "nostrils": ((0.0, -0.09, 0.23), "o", False), "lips": ((0.0, -0.16, 0.22), "o", False),
    "tongue": ((0.0, -0.16, 0.22), "o", False), "teeth": ((0.0, -0.16, 0.22), "o", False),
    "chin": ((0.0, -0.25, 0.20), "o", False), "underchin": ((0.0, -0.29, 0.10), "d", False),
    "cheek": ((0.14, -0.07, 0.15), "o", True), "ear": ((0.19, 0.0, 0.0), "side", True),
    "earlobe": ((0.19, -0.07, 0.0), "side", True), "neck": ((0.0, -0.36, 0.10), "o", False),
}
# body parts: (dx in W, dy in torso heights T, dz in W) from the shoulders' midpoint
BODY = {
    "shouldertop": ((0.5, 0.0, 0.0), "u", True), "shoulders": ((0.0, -0.05, 0.25), "o", False),
    "chest": ((0.0, -0.25, 0.35), "o", False), "stomach": ((0.0, -0.55, 0.33), "o", False),
    "belowstomach": ((0.0, -0.80, 0.30), "o", False),
}
# parts of the other arm, at rest: (from joint, to joint, fraction along, forward offset in W)
ARM = {"upperarm": ("shoulder", "elbow", 0.5, 0.12), "elbow": ("elbow", "elbow", 0.0, -0.08),
       "elbowinside": ("elbow", "elbow", 0.0, 0.08), "lowerarm": ("elbow", "wrist", 0.5, 0.08),
       "wristback": ("wrist", "wrist", 0.0, -0.05), "wristpulse": ("wrist", "wrist", 0.0, 0.05)}
NEUTRAL = (0.2, -0.35, 0.85)  # neutral signing space: (W, T, W) from the shoulders, hand's side
SITES = {"eyes": "sellion", "headtop": "skull_vertex", "navel": "navel", "neck": "suprasternale"}
PAIRED_SITES = {"ear": "tragion", "shouldertop": "acromion"}
SIDE_OFFSET = {"at": (0.12, 0.25), "beside": (0.35, 0.6)}  # (face, body) in W toward the named side
DISTANCE = {"touch": 0.0, "close": 0.12, None: 0.35, "brushing": 0.0, "interlock": 0.0, "cross": 0.0}
LOCATIONS = frozenset(FACE) | frozenset(BODY) | frozenset(ARM) | {"neutralspace"}


@dataclass(frozen=True)
class Body:
    """The avatar's measures that locations are built from (humanoid coordinates, metres)."""

    humanoid: Humanoid
    width: float  # W: distance between the shoulder centers
    torso: float  # T: shoulders' height above the sacroiliac
    shoulders: np.ndarray  # (3,) their midpoint
    skullbase: np.ndarray  # (3,)


def body(h: Humanoid) -> Body:
    ls, rs = _center(h, "l_shoulder"), _center(h, "r_shoulder")
    mid = (ls + rs) / 2
    try:
        pelvis = _center(h, "sacroiliac")
    except KeyError:
        pelvis = _center(h, "HumanoidRoot")
    try:
        skull = _center(h, "skullbase")
    except KeyError:
        skull = mid + np.array([0.0, 0.45 * float(np.linalg.norm(ls - rs)), 0.05])
    return Body(h, float(np.linalg.norm(ls - rs)), float(mid[1] - pelvis[1]), mid, skull)


def _site(b: Body, name: str, near: np.ndarray, within: float) -> np.ndarray | None:
    """A site's rest position when the avatar has it and it is plausible (within `within` m of `near`)."""
    site = b.humanoid.sites.get(name)
    if site is None:
        return None
    p = np.asarray(site.position, float)
    return p if float(np.linalg.norm(p - near)) <= within else None


def side_sign(value: str | None, hand_out: float) -> tuple[float, str | None]:
    """(+1 the signer's left / -1 right, "at" | "beside") of a SiGML side, else (the hand's own side, None)."""
    if value:
        word, _, kind = value.partition("_")
        if word in ("left", "right") and kind in SIDE_OFFSET:
            return (1.0 if word == "left" else -1.0), kind
    return hand_out, None


def surface_point(b: Body, location: str | None, hand_out: float,
                  side: str | None = None) -> tuple[np.ndarray, np.ndarray, bool]:
    """(point on the body, outward unit normal, is it on the face) for a location; hand_out is +1 left hand, -1 right."""
    w, t = b.width, b.torso
    out, kind = side_sign(side, hand_out)
    if location in (None, "neutralspace"):
        dx, dy, dz = NEUTRAL
        x = out * dx * w if kind is None else out * (0.25 if kind == "at" else 0.6) * w
        return b.shoulders + np.array([x, dy * t, dz * w]), np.array(LETTERS["o"]), False
    if location in ARM:  # on the other arm, hanging at rest
        first, second, frac, fwd = ARM[location]
        other = "l" if hand_out < 0 else "r"
        a, c = _center(b.humanoid, f"{other}_{first}"), _center(b.humanoid, f"{other}_{second}")
        n = np.array(LETTERS["o"]) * (1.0 if fwd >= 0 else -1.0)
        return a + frac * (c - a) + np.array([0.0, 0.0, fwd * w]), n, False
    face = location in FACE
    (dx, dy, dz), normal, paired = FACE[location] if face else BODY[location]
    if face:
        point = b.skullbase + np.array([0.0, dy * w, dz * w])
        site = SITES.get(location)
        found = _site(b, site, point, 0.06) if site else None
        if found is not None:
            point = np.array([b.skullbase[0], found[1], found[2]])
    else:
        point = b.shoulders + np.array([0.0, dy * t, dz * w])
    if paired:
        sign = out
        point = point + np.array([sign * (dx + (0.15 if kind == "beside" else 0.0)) * w, 0.0, 0.0])
        prefix = "l_" if sign > 0 else "r_"
        site = PAIRED_SITES.get(location)
        found = _site(b, prefix + site, point, 0.06) if site and kind != "beside" else None
        if found is not None:
            point = found
    elif kind is not None:
        face_off, body_off = SIDE_OFFSET[kind]
        point = point + np.array([out * (face_off if face else body_off) * w, 0.0, 0.0])
    n = np.array([out, 0.0, 0.0]) if normal == "side" else np.array(LETTERS[normal])
    if kind == "beside" and normal != "side":
        n = _unit(n + np.array([out, 0.0, 0.0]))
    return point, n, face


def target_point(b: Body, location: str | None, hand_out: float, side: str | None = None,
                 contact: str | None = None, reach: float | None = None,
                 shoulder: np.ndarray | None = None) -> np.ndarray:
    """Where the hand's reference point goes: the surface point moved out along its normal by the distance.

    `armextended` puts it at 0.9 of the arm's `reach` from the `shoulder`
    toward the surface point; `behind` on the far side of the body.
    """
    point, normal, _ = surface_point(b, location, hand_out, side)
    if location in (None, "neutralspace") and contact in (None, "close"):
        return point
    if contact == "armextended" and reach is not None and shoulder is not None:
        away = point - shoulder + normal * 0.35 * b.width  # out along the normal too: never zero
        return shoulder + 0.9 * reach * _unit(away)
    if contact == "behind":
        return point - normal * (0.7 * b.width)
    return point + normal * DISTANCE.get(contact, DISTANCE[None]) * b.width
