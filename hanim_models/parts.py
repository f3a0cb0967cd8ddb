"""Joint centers in, the shapes each Segment carries out: the default body's geometry, segment by segment.

Every piece runs from its joint's center toward the child's (or to the
fingertip), so it turns with its joint: each phalanx is its own piece with a
ball at its pivot, the eyes sit on the eyeball joints, lids on the eyelid
joints, brows on the eyebrow joints and the chin with the lower lip on the
jaw. Shapes are in the default body's humanoid coordinates; other bodies map
them per segment (see skeleton.segment_transform).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

import skeleton as sk
from geometry import (Part, ellipsoid, ellipsoid_between, limb, loft, ring, rod_between, sphere,
                      spherical_cap, torso_slice)

Centers = dict[str, np.ndarray]
Builder = Callable[[Centers, str], list[Part]]

# Torso sections (y, half width, front z, back z), bottom to top, in metres.
PELVIS_ROWS = [(0.79, 0.05, 0.045, -0.065), (0.83, 0.115, 0.072, -0.105), (0.87, 0.155, 0.084, -0.124),
               (0.92, 0.168, 0.088, -0.13), (0.99, 0.16, 0.09, -0.116), (1.07, 0.149, 0.094, -0.11)]
TRUNK_ROWS = {  # segment -> its sections; consecutive segments share their boundary section
    "l5": [(1.02, 0.162, 0.1, -0.119), (1.1276, 0.142, 0.096, -0.114)],
    "l3": [(1.1276, 0.142, 0.096, -0.114), (1.1912, 0.144, 0.1, -0.116)],
    "l1": [(1.1912, 0.144, 0.1, -0.116), (1.2848, 0.152, 0.11, -0.12)],
    "t10": [(1.2848, 0.152, 0.11, -0.12), (1.3866, 0.157, 0.116, -0.124)],
    "t6": [(1.3866, 0.157, 0.116, -0.124), (1.43, 0.16, 0.095, -0.118), (1.46, 0.145, 0.05, -0.1),
           (1.4951, 0.08, 0.005, -0.08)],
    "t1": [(1.4951, 0.08, 0.005, -0.08), (1.515, 0.062, 0.0, -0.075)],
    "c7": [(1.45, 0.051, 0.028, -0.062), (1.5662, 0.049, 0.028, -0.062)],
    "c4": [(1.5662, 0.049, 0.028, -0.062), (1.5928, 0.048, 0.028, -0.06)],
    "c2": [(1.5928, 0.048, 0.028, -0.06), (1.625, 0.046, 0.028, -0.056)],
}
TRUNK_MATERIAL = {"c7": "skin", "c4": "skin", "c2": "skin"}
OVERLAP = 0.01  # m: each slice reaches this far into the next, slimmer, so bending leaves no slit


def _shrunk(row, y: float, k: float):
    """A torso section at height y, k times as wide and deep about its own middle."""
    _, w, zf, zb = row
    mid = (zf + zb) / 2
    return (y, k * w, mid + k * (zf - mid), mid + k * (zb - mid))


def _slice(rows, material: str, overlap: bool, before=None, after=None) -> list[Part]:
    """One torso piece, plus (when `overlap`) a slimmer collar reaching into the next piece.

    The collar is its own mesh so its steep faces do not bend the piece's
    smooth normals (which would draw a band at every boundary).
    """
    parts: list[Part] = [torso_slice(rows, material, before=before, after=after)]
    if overlap:
        top = rows[-1]
        collar = torso_slice([_shrunk(top, top[0] - 0.002, 0.985), _shrunk(top, top[0] + OVERLAP, 0.92)], material)
        collar.normals = None  # hidden inside the next piece: the player's own normals will do
        parts.append(collar)
    return parts


def pelvis(c: Centers, side: str) -> list[Part]:
    return _slice(PELVIS_ROWS, "trousers", False)


# Pieces that form one continuous surface, bottom to top (their normals run across the seams).
TRUNK_CHAINS = (("l5", "l3", "l1", "t10", "t6", "t1"), ("c7", "c4", "c2"))


def trunk(segment: str) -> Builder:
    chain = next(ch for ch in TRUNK_CHAINS if segment in ch)
    i = chain.index(segment)
    before = TRUNK_ROWS[chain[i - 1]][-2] if i > 0 else None
    after = TRUNK_ROWS[chain[i + 1]][1] if i + 1 < len(chain) else None

    def build(c: Centers, side: str) -> list[Part]:
        last = segment == "c2"
        return _slice(TRUNK_ROWS[segment], TRUNK_MATERIAL.get(segment, "shirt"), not last, before, after)
    return build


def side_sign(side: str) -> float:
    return 1.0 if side == "l" else -1.0


def clavicle(c: Centers, side: str) -> list[Part]:
    # The trapezius slope from the neck to the shoulder, which a shrug lifts.
    sign = side_sign(side)
    a = c[f"{side}_sternoclavicular"] + np.array([-0.015 * sign, 0.035, 0.005])
    b = c[f"{side}_shoulder"] + np.array([-0.04 * sign, 0.028, 0.0])
    return [ellipsoid_between(a, b, 0.022, 0.034, "shirt", reference=(0.0, 1.0, 0.0))]


def scapula(c: Centers, side: str) -> list[Part]:
    a, b = c[f"{side}_acromioclavicular"], c[f"{side}_shoulder"]
    top = (a + b) / 2 + np.array([0.0, 0.012, -0.002])
    return [ellipsoid(top, (0.062, 0.03, 0.052), "shirt")]


def upperarm(c: Centers, side: str) -> list[Part]:
    a, b = c[f"{side}_shoulder"], c[f"{side}_elbow"]
    profile = [(0.0, 0.046, 0.048), (0.3, 0.045, 0.049), (0.7, 0.041, 0.045), (1.0, 0.038, 0.04)]
    return [sphere(a - np.array([0.0, 0.004, 0.0]), 0.046, "shirt"), limb(a, b, profile, "shirt")]


def forearm(c: Centers, side: str) -> list[Part]:
    a, b = c[f"{side}_elbow"], c[f"{side}_wrist"]
    sleeve = [(0.0, 0.038, 0.04), (0.25, 0.039, 0.043), (0.75, 0.031, 0.034), (0.93, 0.029, 0.032)]
    wrist = [(0.9, 0.021, 0.028), (1.0, 0.02, 0.027), (1.06, 0.019, 0.026)]
    # the elbow ball as wide as the sleeve's widest end, so a bent elbow shows no gap (nor the tube's end)
    return [sphere(a, 0.041, "shirt"), limb(a, b, sleeve, "shirt"), limb(a, b, wrist, "skin")]


def thigh(c: Centers, side: str) -> list[Part]:
    a, b = c[f"{side}_hip"], c[f"{side}_knee"]
    profile = [(-0.12, 0.05, 0.06), (0.0, 0.074, 0.082), (0.15, 0.078, 0.084), (0.6, 0.065, 0.068),
               (1.0, 0.052, 0.055)]
    return [limb(a, b, profile, "trousers")]


def calf(c: Centers, side: str) -> list[Part]:
    a, b = c[f"{side}_knee"], c[f"{side}_ankle"]
    profile = [(0.0, 0.052, 0.055), (0.3, 0.054, 0.06), (0.8, 0.037, 0.04), (1.05, 0.035, 0.036)]
    return [sphere(a, 0.056, "trousers"), limb(a, b, profile, "trousers")]  # the knee ball covers both tubes' ends


# Shoe sections along the foot (z, half width, height), heel to toe, split at the foot joints.
SHOE_ROWS = {
    "hindfoot": [(-0.125, 0.028, 0.055), (-0.112, 0.038, 0.078), (-0.07, 0.043, 0.088)],
    "midproximal": [(-0.07, 0.043, 0.088), (-0.005, 0.046, 0.07)],
    "middistal": [(-0.005, 0.046, 0.07), (0.075, 0.049, 0.046)],
    "forefoot": [(0.075, 0.049, 0.046), (0.112, 0.044, 0.036), (0.132, 0.032, 0.028), (0.138, 0.018, 0.02)],
}


def shoe(segment: str) -> Builder:
    def build(c: Centers, side: str) -> list[Part]:
        x = c[f"{side}_ankle"][0]
        rows = SHOE_ROWS[segment]
        rings = [ring((x, h / 2, z), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0), w, h / 2, 12) for z, w, h in rows]
        if segment != "forefoot":  # reach into the next piece, slimmer, so a bent foot shows no slit
            z, w, h = rows[-1]
            rings.append(ring((x, h / 2, z + OVERLAP), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0), 0.95 * w, 0.47 * h, 12))
        parts: list[Part] = [loft(rings, "shoes")]
        if segment == "hindfoot":
            parts.append(sphere(c[f"{side}_ankle"], 0.036, "trousers"))
        return parts
    return build


def hand(c: Centers, side: str) -> list[Part]:
    wrist = c[f"{side}_wrist"]
    return [ellipsoid(sk.hand_point(wrist, side, 0.026, 0.0), (0.017, 0.032, 0.037), "skin")]


def metacarpal(finger: str) -> Builder:
    def build(c: Centers, side: str) -> list[Part]:
        a, b = c[f"{side}_{finger}0"], c[f"{side}_{finger}1"]
        return [ellipsoid_between(a, b, 0.0145, 0.0126, "skin", overhang=0.015)]
    return build


FINGER_RADIUS = {spec.name: spec.radius for spec in sk.LONG_FINGERS} | {"thumb": sk.THUMB_RADIUS}
TAPER = (1.0, 0.9, 0.8)  # phalanx radius relative to the proximal one


def phalanx(finger: str, index: int) -> Builder:
    """Proximal (index 0), middle or distal phalanx: a rod with a ball at its pivot (and at the tip)."""
    first = 2 if finger == "thumb" else 1  # thumb2 / index1 carry the proximal phalanx

    def build(c: Centers, side: str) -> list[Part]:
        a = c[f"{side}_{finger}{first + index}"]
        last = index == 2 if finger != "thumb" else index == 1
        b = c[f"{side}_{finger}_tip"] if last else c[f"{side}_{finger}{first + index + 1}"]
        r = FINGER_RADIUS[finger] * TAPER[index]
        parts: list[Part] = [sphere(a, r, "skin"), rod_between(a, b, 0.92 * r, r, "skin")]
        if last:
            parts.append(sphere(b, 0.92 * r, "skin"))
        return parts
    return build


def thumb_metacarpal(c: Centers, side: str) -> list[Part]:
    a, b = c[f"{side}_thumb1"], c[f"{side}_thumb2"]
    return [ellipsoid_between(a, b, 0.015, 0.017, "skin", overhang=0.006)]


# Head: ellipsoids (center, radii) in metres; the face features sit on them.
CRANIUM = ((0.0, 1.658, -0.03), (0.077, 0.092, 0.1))
HAIR = ((0.0, 1.678, -0.035), (0.081, 0.076, 0.1))
SKULL_TIP = (0.0, round(HAIR[0][1] + HAIR[1][1], 4), HAIR[0][2])  # top of the head: the skull_tip site
CHEEKS = ((0.0, 1.605, -0.004), (0.064, 0.06, 0.076))
CHIN = ((0.0, 1.563, 0.014), (0.051, 0.048, 0.06))


def skull(c: Centers, side: str) -> list[Part]:
    tilt = _rot_x(math.radians(-20))  # nose tip forward and down
    return [
        ellipsoid(*CRANIUM, "skin"), ellipsoid(*HAIR, "hair"), ellipsoid(*CHEEKS, "skin"),
        ellipsoid((0.0, 1.611, 0.072), (0.0105, 0.018, 0.014), "skin", rotation=tilt),
        ellipsoid((0.077, 1.625, -0.025), (0.011, 0.027, 0.017), "skin"),
        ellipsoid((-0.077, 1.625, -0.025), (0.011, 0.027, 0.017), "skin"),
        ellipsoid((0.0, 1.576, 0.066), (0.022, 0.0055, 0.009), "lips"),
        ellipsoid((0.0, 1.571, 0.052), (0.02, 0.01, 0.012), "pupil"),  # mouth cavity, seen when the jaw drops
    ]


def jaw(c: Centers, side: str) -> list[Part]:
    return [ellipsoid(*CHIN, "skin"), ellipsoid((0.0, 1.567, 0.068), (0.02, 0.0055, 0.009), "lips")]


EYE_RADIUS = 0.0125


def eyeball(c: Centers, side: str) -> list[Part]:
    eye = c[f"{side}_eyeball_joint"]
    return [sphere(eye, EYE_RADIUS, "eye_white"),
            ellipsoid(eye + np.array([0.0, 0.0, 0.0104]), (0.0058, 0.0058, 0.003), "iris"),
            ellipsoid(eye + np.array([0.0, 0.0, 0.0128]), (0.0028, 0.0028, 0.001), "pupil")]


def eyelid(c: Centers, side: str) -> list[Part]:
    pole = (0.0, math.cos(math.radians(15)), math.sin(math.radians(15)))
    return [spherical_cap(c[f"{side}_eyelid_joint"], EYE_RADIUS + 0.002, pole, (1.0, 0.0, 0.0),
                          math.radians(50), "skin")]


def eyebrow(c: Centers, side: str) -> list[Part]:
    slope = _rot_z(math.radians(-8) * side_sign(side))  # outer end a little lower
    center = c[f"{side}_eyebrow_joint"] + np.array([0.0, 0.0, 0.004])
    return [ellipsoid(center, (0.017, 0.0032, 0.005), "brow", rotation=slope)]


def _rot_x(a: float) -> np.ndarray:
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def _rot_z(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


# Segment name without its side prefix -> builder.
BUILDERS: dict[str, Builder] = {
    "pelvis": pelvis, **{seg: trunk(seg) for seg in TRUNK_ROWS},
    "clavicle": clavicle, "scapula": scapula, "upperarm": upperarm, "forearm": forearm, "hand": hand,
    "thigh": thigh, "calf": calf, **{seg: shoe(seg) for seg in SHOE_ROWS},
    "skull": skull, "jaw": jaw, "eyeball": eyeball, "eyelid": eyelid, "eyebrow": eyebrow,
    "thumb_metacarpal": thumb_metacarpal,
    "thumb_proximal": phalanx("thumb", 0), "thumb_distal": phalanx("thumb", 1),
    **{f"{f.name}_metacarpal": metacarpal(f.name) for f in sk.LONG_FINGERS},
    **{f"{f.name}_{part}": phalanx(f.name, i) for f in sk.LONG_FINGERS
       for i, part in enumerate(("proximal", "middle", "distal"))},
}


def split_segment(segment: str) -> tuple[str, str]:
    """('l', 'upperarm') for 'l_upperarm'; ('', 'skull') for a midline segment."""
    if segment[:2] in ("l_", "r_"):
        return segment[0], segment[2:]
    return "", segment


def default_parts(joints: list[sk.JointSpec]) -> dict[str, list[Part]]:
    """Segment name -> the shapes it carries, for the default body (all joints present)."""
    centers: Centers = {j.name: np.array(j.center) for j in joints}
    for name, tip in sk.fingertips().items():
        centers[f"{name}_tip"] = tip
    parts: dict[str, list[Part]] = {}
    for spec in joints:
        if spec.segment is None:
            continue
        side, kind = split_segment(spec.segment)
        parts[spec.segment] = BUILDERS[kind](centers, side)
    return parts
