"""Joint tables in, skeletons out: the H-Anim 1.1 joint hierarchy with rest centers for each shipped body.

Where the numbers come from. The body joint centers are the H-Anim suggested
("default") joint centers for a 1.75 m adult published with the standard
(ISO/IEC 19774 H-Anim; the same figures are listed as the `default` of each
joint name in the X3D 4.0 schema's `hanimJointNameValues`), for example
sacroiliac (0, 0.9149, 0.0016) and l_hip (0.0961, 0.9124, -0.0001). They come
from one scanned person, so left and right differ by a few millimetres and the
spine sits 6 mm off the midline; we symmetrise them (|x| of the left and right
values averaged and mirrored, y and z averaged, spine on x = 0). Joints the
table leaves empty or places implausibly (the foot joints, the face joints) are
placed from the usual anthropometric proportions, and the finger joints come
from the hand model below (palm ~0.1 m, per-finger phalanx lengths).

Coordinates are the humanoid's own: metres, +Y up, facing +Z, +X to its left,
feet on Y = 0, arms straight down, palms facing the thighs, fingers down.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class JointSpec:
    """One joint of a body at rest."""

    name: str  # H-Anim 1.1 joint name ("l_wrist")
    parent: str | None  # parent joint's name; None for HumanoidRoot
    center: Vec  # metres, humanoid coordinates (the Joint's `center` field)
    segment: str | None  # H-Anim 1.1 name of the Segment it carries, None if it carries none
    region: str  # body region, for proportions ("trunk", "arm", "hand", ...)


# (name, parent, center, segment, region) for the midline and the LEFT side;
# the right side is the mirror image (x -> -x, l_ -> r_).
BODY_TABLE: list[tuple[str, str | None, Vec, str | None, str]] = [
    ("HumanoidRoot", None, (0.0, 0.8240, 0.0277), None, "pelvis"),
    ("sacroiliac", "HumanoidRoot", (0.0, 0.9149, 0.0016), "pelvis", "pelvis"),
    ("l_hip", "sacroiliac", (0.0956, 0.9148, 0.0014), "l_thigh", "leg"),
    ("l_knee", "l_hip", (0.0954, 0.4890, 0.0313), "l_calf", "leg"),
    ("l_ankle", "l_knee", (0.0951, 0.0684, -0.0751), "l_hindfoot", "foot"),
    # Foot joints: the published table puts them on the ground; we use the
    # bones' positions in a 0.26 m foot (heel at z = -0.125, toes at 0.135).
    ("l_subtalar", "l_ankle", (0.0951, 0.0420, -0.0700), "l_midproximal", "foot"),
    ("l_midtarsal", "l_subtalar", (0.0951, 0.0400, -0.0050), "l_middistal", "foot"),
    ("l_metatarsal", "l_midtarsal", (0.0951, 0.0200, 0.0750), "l_forefoot", "foot"),
    ("vl5", "HumanoidRoot", (0.0, 1.0568, -0.0776), "l5", "trunk"),
    ("vl3", "vl5", (0.0, 1.1276, -0.0796), "l3", "trunk"),
    ("vl1", "vl3", (0.0, 1.1912, -0.0805), "l1", "trunk"),
    ("vt10", "vl1", (0.0, 1.2848, -0.0822), "t10", "trunk"),
    ("vt6", "vt10", (0.0, 1.3866, -0.0800), "t6", "trunk"),
    ("vt1", "vt6", (0.0, 1.4951, -0.0387), "t1", "trunk"),
    ("vc7", "vt1", (0.0, 1.5132, -0.0301), "c7", "neck"),
    ("vc4", "vc7", (0.0, 1.5662, -0.0084), "c4", "neck"),
    ("vc2", "vc4", (0.0, 1.5928, -0.0103), "c2", "neck"),
    ("skullbase", "vc2", (0.0, 1.6209, 0.0236), "skull", "head"),
    # Face joints: eyeballs from the table; lids pivot on the eyeball center;
    # brows on the brow ridge; the jaw hinge at ear level.
    ("l_eyelid_joint", "skullbase", (0.0310, 1.6332, 0.0506), "l_eyelid", "head"),
    ("l_eyeball_joint", "skullbase", (0.0310, 1.6332, 0.0506), "l_eyeball", "head"),
    ("l_eyebrow_joint", "skullbase", (0.0310, 1.6520, 0.0600), "l_eyebrow", "head"),
    ("temporomandibular", "skullbase", (0.0, 1.6080, 0.0000), "jaw", "head"),
    # H-Anim 1.1 hangs the shoulder girdle on vt1 (vc7 is its sibling).
    ("l_sternoclavicular", "vt1", (0.0757, 1.4544, -0.0342), "l_clavicle", "girdle"),
    ("l_acromioclavicular", "l_sternoclavicular", (0.0899, 1.4275, -0.0413), "l_scapula", "girdle"),
    ("l_shoulder", "l_acromioclavicular", (0.1968, 1.4392, -0.0356), "l_upperarm", "arm"),
    ("l_elbow", "l_shoulder", (0.1982, 1.1373, -0.0651), "l_forearm", "arm"),
    ("l_wrist", "l_elbow", (0.1972, 0.8679, -0.0552), "l_hand", "hand"),
]

# Order of the hand's joints under the wrist (H-Anim 1.1 names without the side prefix).
FINGERS = ("thumb", "index", "middle", "ring", "pinky")
FINGER_SEGMENTS = {  # joint suffix -> segment suffix
    "thumb1": "thumb_metacarpal", "thumb2": "thumb_proximal", "thumb3": "thumb_distal",
    **{f"{f}0": f"{f}_metacarpal" for f in FINGERS[1:]},
    **{f"{f}1": f"{f}_proximal" for f in FINGERS[1:]},
    **{f"{f}2": f"{f}_middle" for f in FINGERS[1:]},
    **{f"{f}3": f"{f}_distal" for f in FINGERS[1:]},
}


@dataclass(frozen=True)
class FingerSpec:
    """One long finger of the hand model, in the hand frame (see `hand_point`).

    u runs from the wrist center toward the fingertips, v toward the thumb
    (forward, +Z at rest), both in metres; splay tilts the finger toward the
    thumb (positive) or away, so the fingers part slightly toward their tips.
    """

    name: str
    cmc: tuple[float, float]  # (u, v) of the carpometacarpal joint (`index0`)
    mcp: tuple[float, float]  # (u, v) of the knuckle (`index1`)
    lengths: tuple[float, float, float]  # proximal, middle, distal phalanx (m, joint to joint / tip)
    splay_deg: float
    radius: float  # m, of the proximal phalanx; the distal ones taper from it


LONG_FINGERS = (
    FingerSpec("index", (0.030, 0.016), (0.094, 0.031), (0.043, 0.025, 0.021), 4.0, 0.0092),
    FingerSpec("middle", (0.030, 0.004), (0.098, 0.009), (0.047, 0.029, 0.022), 0.0, 0.0095),
    FingerSpec("ring", (0.030, -0.008), (0.094, -0.013), (0.044, 0.028, 0.021), -4.0, 0.0088),
    FingerSpec("pinky", (0.028, -0.019), (0.085, -0.034), (0.034, 0.021, 0.019), -9.0, 0.0078),
)

# Thumb: its base (thumb1, the trapeziometacarpal joint) sits forward and a
# little palmar of the index base; the metacarpal angles forward, the two
# phalanges run nearly parallel to the fingers (a flat hand, thumb adducted).
THUMB_BASE = (0.022, 0.020, -0.002)  # (u, v, w); w is toward the back of the hand
THUMB_DIRECTIONS = ((0.80, 0.52, -0.08), (0.93, 0.33, -0.03), (0.93, 0.33, -0.03))
THUMB_LENGTHS = (0.046, 0.033, 0.028)  # metacarpal, proximal, distal (to the tip)
THUMB_RADIUS = 0.0105


def hand_point(wrist: np.ndarray, side: str, u: float, v: float, w: float = 0.0) -> np.ndarray:
    """A point of the resting hand: u down the fingers, v toward the thumb, w to the back of the hand.

    At rest the fingers point down (-Y), the thumb forward (+Z) and the palm
    faces the thigh, so the back of the hand faces away from the body (+X for
    the left hand, -X for the right).
    """
    outward = 1.0 if side == "l" else -1.0
    return wrist + np.array([outward * w, -u, v])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def finger_chain(spec: FingerSpec) -> list[tuple[float, float]]:
    """(u, v) of index0, index1, index2, index3 and the tip, for one long finger."""
    angle = np.radians(spec.splay_deg)
    direction = np.array([np.cos(angle), np.sin(angle)])
    points = [np.array(spec.cmc), np.array(spec.mcp)]
    for length in spec.lengths:
        points.append(points[-1] + length * direction)
    return [(float(p[0]), float(p[1])) for p in points]


def thumb_chain() -> list[tuple[float, float, float]]:
    """(u, v, w) of thumb1, thumb2, thumb3 and the tip."""
    points = [np.array(THUMB_BASE, dtype=float)]
    for direction, length in zip(THUMB_DIRECTIONS, THUMB_LENGTHS):
        points.append(points[-1] + length * _unit(np.array(direction, dtype=float)))
    return [tuple(float(c) for c in p) for p in points]


def hand_table(side: str, wrist: np.ndarray) -> tuple[list[JointSpec], dict[str, np.ndarray]]:
    """The finger joints of one hand, and the fingertip positions by finger name."""
    joints: list[JointSpec] = []
    tips: dict[str, np.ndarray] = {}
    wrist_name = f"{side}_wrist"
    thumb = thumb_chain()
    parent = wrist_name
    for i, (u, v, w) in enumerate(thumb[:3], start=1):
        name = f"{side}_thumb{i}"
        joints.append(_hand_joint(name, parent, hand_point(wrist, side, u, v, w), side))
        parent = name
    tips["thumb"] = hand_point(wrist, side, *thumb[3])
    for spec in LONG_FINGERS:
        chain = finger_chain(spec)
        parent = wrist_name
        for i, (u, v) in enumerate(chain[:4]):
            name = f"{side}_{spec.name}{i}"
            joints.append(_hand_joint(name, parent, hand_point(wrist, side, u, v), side))
            parent = name
        tips[spec.name] = hand_point(wrist, side, *chain[4])
    return joints, tips


def _hand_joint(name: str, parent: str, center: np.ndarray, side: str) -> JointSpec:
    suffix = name[2:]
    return JointSpec(name, parent, rounded(center), f"{side}_{FINGER_SEGMENTS[suffix]}", "hand")


def rounded(p) -> Vec:
    """Round to 0.1 mm so every derived number is short and reproducible."""
    return tuple(round(float(c), 4) + 0.0 for c in p)  # + 0.0 turns -0.0 into 0.0


def _mirror_name(name: str) -> str:
    return "r_" + name[2:] if name.startswith("l_") else name


def _mirror(spec: JointSpec) -> JointSpec:
    x, y, z = spec.center
    return JointSpec(
        _mirror_name(spec.name),
        _mirror_name(spec.parent) if spec.parent else None,
        rounded((-x, y, z)),
        _mirror_name(spec.segment) if spec.segment else None,
        spec.region,
    )


def full_skeleton() -> list[JointSpec]:
    """Every joint of the default body, parents before children, left before right."""
    body = _body_joints()
    joints = list(body)
    for side in ("l", "r"):
        joints.extend(hand_table(side, _wrist(body, side))[0])
    return _tree_order(joints)


def _body_joints() -> list[JointSpec]:
    """The table's joints and their mirror images (no fingers)."""
    base = [JointSpec(n, p, rounded(c), s, r) for n, p, c, s, r in BODY_TABLE]
    return base + [_mirror(spec) for spec in base if spec.name.startswith("l_")]


def _wrist(joints: list[JointSpec], side: str) -> np.ndarray:
    return np.array(next(j.center for j in joints if j.name == f"{side}_wrist"))


def fingertips() -> dict[str, np.ndarray]:
    """'l_index' -> tip position for every finger of the default body (the `_distal_tip` sites)."""
    body = _body_joints()
    tips: dict[str, np.ndarray] = {}
    for side in ("l", "r"):
        for finger, point in hand_table(side, _wrist(body, side))[1].items():
            tips[f"{side}_{finger}"] = np.array(rounded(point))
    return tips


def _tree_order(joints: list[JointSpec]) -> list[JointSpec]:
    """Depth-first order (the order the file nests them), children in table order."""
    children: dict[str | None, list[JointSpec]] = {}
    for spec in joints:
        children.setdefault(spec.parent, []).append(spec)
    ordered: list[JointSpec] = []

    def visit(spec: JointSpec) -> None:
        ordered.append(spec)
        for child in _hanim_child_order(children.get(spec.name, [])):
            visit(child)

    for root in children[None]:
        visit(root)
    return ordered


def _hanim_child_order(kids: list[JointSpec]) -> list[JointSpec]:
    """Left before right, then the rest in table order (stable, so deterministic)."""
    return sorted(kids, key=lambda j: 0 if j.name.startswith("l_") else 1 if j.name.startswith("r_") else 2)


# H-Anim 1.1 level of articulation 1 (the joints a minimal humanoid keeps).
LOA1_JOINTS = (
    "HumanoidRoot", "sacroiliac", "l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle",
    "vl5", "vc4", "skullbase", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist",
)


def subset(joints: list[JointSpec], keep: tuple[str, ...]) -> list[JointSpec]:
    """The joints named in `keep`, each re-parented onto its nearest kept ancestor (H-Anim LOA rule)."""
    by_name = {j.name: j for j in joints}
    kept = set(keep)
    result = []
    for spec in joints:
        if spec.name not in kept:
            continue
        parent = spec.parent
        while parent is not None and parent not in kept:
            parent = by_name[parent].parent
        result.append(JointSpec(spec.name, parent, spec.center, spec.segment, spec.region))
    return result


def nearest_kept(name: str, joints: list[JointSpec], kept: set[str]) -> str:
    """The joint itself if kept, else its nearest kept ancestor (where its geometry goes)."""
    by_name = {j.name: j for j in joints}
    current: str | None = name
    while current is not None and current not in kept:
        current = by_name[current].parent
    if current is None:
        raise ValueError(f"joint {name!r} has no kept ancestor")
    return current


@dataclass(frozen=True)
class Proportions:
    """A body's proportions relative to the default skeleton.

    `regions` maps a body region to a diagonal scale (x width, y length,
    z depth) applied to every offset from a joint of that region to its
    children, and to the geometry of the segment that joint carries, so
    limbs, trunk and head can change independently (not a uniform scale).
    """

    name: str
    regions: dict[str, Vec] = field(default_factory=dict)

    def scale(self, region: str) -> np.ndarray:
        return np.array(self.regions.get(region, (1.0, 1.0, 1.0)), dtype=float)


DEFAULT_PROPORTIONS = Proportions("default")

# A shorter (1.60 m), broader body: shorter legs and arms, a relatively
# longer and wider trunk, a slightly smaller head and smaller hands.
SECOND_PROPORTIONS = Proportions("second", {
    "pelvis": (1.10, 1.00, 1.10),
    "leg": (1.12, 0.857, 1.10),
    "foot": (1.00, 0.92, 0.93),
    "trunk": (1.14, 0.97, 1.12),
    "girdle": (1.12, 1.00, 1.10),
    "neck": (1.10, 0.90, 1.05),
    "head": (0.96, 0.96, 0.96),
    "arm": (1.10, 0.86, 1.10),
    "hand": (0.93, 0.93, 0.93),
})


def proportioned(joints: list[JointSpec], proportions: Proportions) -> list[JointSpec]:
    """The same skeleton with each parent-to-child offset scaled by the parent's region, feet kept on Y = 0."""
    by_name = {j.name: j for j in joints}
    new: dict[str, np.ndarray] = {}
    for spec in joints:  # parents come first
        if spec.parent is None:
            new[spec.name] = np.array(spec.center)
            continue
        parent = by_name[spec.parent]
        offset = np.array(spec.center) - np.array(parent.center)
        new[spec.name] = new[spec.parent] + proportions.scale(parent.region) * offset
    lift = _ground_correction(joints, new, proportions)
    return [JointSpec(j.name, j.parent, rounded(new[j.name] + lift), j.segment, j.region) for j in joints]


def _ground_correction(joints: list[JointSpec], new: dict[str, np.ndarray], proportions: Proportions) -> np.ndarray:
    """Vertical shift that puts the soles back on the ground after the legs changed length."""
    ankle = next(j for j in joints if j.name == "l_ankle")
    wanted = proportions.scale(ankle.region)[1] * ankle.center[1]
    return np.array([0.0, wanted - new["l_ankle"][1], 0.0])


def segment_transform(spec_default: JointSpec, spec_new: JointSpec, proportions: Proportions):
    """(translation, center, scale) that maps the default body's geometry of this segment onto the new body.

    p_new = c_new + S (p_old - c_old): a VRML Transform with center c_old,
    scale S and translation c_new - c_old.
    """
    c_old = np.array(spec_default.center)
    c_new = np.array(spec_new.center)
    return rounded(c_new - c_old), spec_default.center, tuple(float(s) for s in proportions.scale(spec_default.region))
