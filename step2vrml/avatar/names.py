"""H-Anim joint names: a name as a script or a file writes it in, its H-Anim 1.1 (canonical) name, parent and LOA out.

Tables: the H-Anim 1.1 joints with their standard parents and segments
(`PARENTS_11`, `SEGMENTS_11`), the H-Anim 2.0 (ISO/IEC 19774-1:2019) joints with
parents and segments (`PARENTS_20`, `SEGMENTS_20`), the 2.0 -> 1.1 mapping
(`MAP_20_TO_11`, only where 1.1 has the same joint), friendly aliases
(`ALIASES`) and the levels of articulation (`LOA_11`, `LOA_20`).

Canonical names are the 1.1 names, so one script drives both kinds of avatar;
a 2.0 joint without a 1.1 equivalent (`l_midcarpal_2`, the 2.0 foot joints
below the ankle) is its own canonical name. The mapping follows anatomy: the
1.1 finger joints 0..3 are the carpometacarpal, metacarpophalangeal, proximal
and distal interphalangeal joints of digits 2..5; thumb 1..3 are digit 1's
carpometacarpal, metacarpophalangeal and interphalangeal joints.

Aliases (documented choice): left_/right_ + arm, upper_arm, upperarm, shoulder
-> shoulder; forearm, elbow -> elbow; hand, wrist -> wrist; leg, thigh, hip ->
hip; knee, calf, shin, lower_leg -> knee; foot, ankle -> ankle; toes -> metatarsal;
thumb -> thumb1; index, middle, ring, pinky (and little) -> the finger's
knuckle joint 1; clavicle, collarbone -> sternoclavicular; eye -> eyeball_joint;
eyelid, eyebrow -> their joints. head, skull -> skullbase; neck -> vc4; jaw ->
temporomandibular; spine, torso, waist, back -> vl1; pelvis, hips ->
sacroiliac; root, body -> HumanoidRoot. `neck` and the spine aliases fall back to
the nearest joint of the same chain the humanoid has (humanoid.py does it,
using `FALLBACKS`).
"""

from __future__ import annotations

from typing import Iterable

SIDES = ("l", "r")
FINGERS_11 = ("index", "middle", "ring", "pinky")  # digits 2..5
VL = [f"vl{i}" for i in range(5, 0, -1)]
VT = [f"vt{i}" for i in range(12, 0, -1)]
VC = [f"vc{i}" for i in range(7, 0, -1)]
FACE = ("l_eyelid_joint", "r_eyelid_joint", "l_eyeball_joint", "r_eyeball_joint",
        "l_eyebrow_joint", "r_eyebrow_joint", "temporomandibular")
FACE_SEGMENTS = ("l_eyelid", "r_eyelid", "l_eyeball", "r_eyeball", "l_eyebrow", "r_eyebrow", "jaw")


def _chain(parents: dict[str, str | None], names: Iterable[str], first_parent: str | None) -> None:
    parent = first_parent
    for name in names:
        parents[name] = parent
        parent = name


def _spine_and_head(parents: dict[str, str | None], root: str) -> None:
    _chain(parents, VL + VT + VC + ["skullbase"], root)
    for joint in FACE:
        parents[joint] = "skullbase"


def _build_11() -> tuple[dict[str, str | None], dict[str, str]]:
    parents: dict[str, str | None] = {"HumanoidRoot": None, "sacroiliac": "HumanoidRoot"}
    segments = {"HumanoidRoot": "sacrum", "sacroiliac": "pelvis"}
    for s in SIDES:
        leg = [f"{s}_hip", f"{s}_knee", f"{s}_ankle", f"{s}_subtalar", f"{s}_midtarsal", f"{s}_metatarsal"]
        _chain(parents, leg, "sacroiliac")
        for joint, seg in zip(leg, ("thigh", "calf", "hindfoot", "midproximal", "middistal", "forefoot")):
            segments[joint] = f"{s}_{seg}"
    _spine_and_head(parents, "HumanoidRoot")
    for joint in VL + VT + VC:
        segments[joint] = joint[1:]  # vl5 -> l5, vt12 -> t12, vc7 -> c7
    segments["skullbase"] = "skull"
    segments.update(zip(FACE, FACE_SEGMENTS))
    for s in SIDES:
        arm = [f"{s}_sternoclavicular", f"{s}_acromioclavicular", f"{s}_shoulder", f"{s}_elbow", f"{s}_wrist"]
        _chain(parents, arm, "vt1")
        for joint, seg in zip(arm, ("clavicle", "scapula", "upperarm", "forearm", "hand")):
            segments[joint] = f"{s}_{seg}"
        thumb = [f"{s}_thumb{i}" for i in (1, 2, 3)]
        _chain(parents, thumb, f"{s}_wrist")
        segments.update(zip(thumb, (f"{s}_thumb_{p}" for p in ("metacarpal", "proximal", "distal"))))
        for finger in FINGERS_11:
            joints = [f"{s}_{finger}{i}" for i in range(4)]
            _chain(parents, joints, f"{s}_wrist")
            parts = ("metacarpal", "proximal", "middle", "distal")
            segments.update(zip(joints, (f"{s}_{finger}_{p}" for p in parts)))
    return parents, segments


def _foot_20(parents: dict, segments: dict, s: str) -> None:
    p = f"{s}_"
    parents[p + "talocalcaneonavicular"] = p + "talocrural"
    segments[p + "talocalcaneonavicular"] = p + "navicular"
    for d in (1, 2, 3):
        chain = [f"{p}cuneonavicular_{d}", f"{p}tarsometatarsal_{d}", f"{p}metatarsophalangeal_{d}"]
        segs = [f"{p}cuneiform_{d}", f"{p}metatarsal_{d}", f"{p}tarsal_proximal_phalanx_{d}"]
        _toe_tail(chain, segs, p, d)
        _chain(parents, chain, p + "talocalcaneonavicular")
        segments.update(zip(chain, segs))
    _chain(parents, [p + "calcaneocuboid", p + "transversetarsal"], p + "talocrural")
    segments[p + "calcaneocuboid"], segments[p + "transversetarsal"] = p + "calcaneus", p + "cuboid"
    for d in (4, 5):
        chain = [f"{p}tarsometatarsal_{d}", f"{p}metatarsophalangeal_{d}"]
        segs = [f"{p}metatarsal_{d}", f"{p}tarsal_proximal_phalanx_{d}"]
        _toe_tail(chain, segs, p, d)
        _chain(parents, chain, p + "transversetarsal")
        segments.update(zip(chain, segs))


def _toe_tail(chain: list[str], segs: list[str], p: str, d: int) -> None:
    """The interphalangeal joints after a digit's metatarsophalangeal joint (the big toe has one)."""
    if d == 1:
        chain.append(f"{p}tarsal_interphalangeal_1")
        segs.append(f"{p}tarsal_distal_phalanx_1")
        return
    chain += [f"{p}tarsal_proximal_interphalangeal_{d}", f"{p}tarsal_distal_interphalangeal_{d}"]
    segs += [f"{p}tarsal_middle_phalanx_{d}", f"{p}tarsal_distal_phalanx_{d}"]


def _hand_20(parents: dict, segments: dict, s: str) -> None:
    p = f"{s}_"
    midcarpals = {"1": ("trapezium", (1,)), "2": ("trapezoid", (2,)), "3": ("capitate", (3,)),
                  "4_5": ("hamate", (4, 5))}
    for key, (seg, digits) in midcarpals.items():
        parents[f"{p}midcarpal_{key}"] = p + "radiocarpal"
        segments[f"{p}midcarpal_{key}"] = p + seg
        for d in digits:
            chain = [f"{p}carpometacarpal_{d}", f"{p}metacarpophalangeal_{d}"]
            segs = [f"{p}metacarpal_{d}", f"{p}carpal_proximal_phalanx_{d}"]
            if d == 1:
                chain.append(f"{p}carpal_interphalangeal_1")
                segs.append(f"{p}carpal_distal_phalanx_1")
            else:
                chain += [f"{p}carpal_proximal_interphalangeal_{d}", f"{p}carpal_distal_interphalangeal_{d}"]
                segs += [f"{p}carpal_middle_phalanx_{d}", f"{p}carpal_distal_phalanx_{d}"]
            _chain(parents, chain, f"{p}midcarpal_{key}")
            segments.update(zip(chain, segs))


def _build_20() -> tuple[dict[str, str | None], dict[str, str]]:
    parents: dict[str, str | None] = {"humanoid_root": None, "sacroiliac": "humanoid_root"}
    segments = {"humanoid_root": "sacrum", "sacroiliac": "pelvis"}
    for s in SIDES:
        _chain(parents, [f"{s}_hip", f"{s}_knee", f"{s}_talocrural"], "sacroiliac")
        segments.update({f"{s}_hip": f"{s}_thigh", f"{s}_knee": f"{s}_calf", f"{s}_talocrural": f"{s}_talus"})
        _foot_20(parents, segments, s)
    _spine_and_head(parents, "humanoid_root")
    for joint in VL + VT + VC:
        segments[joint] = joint[1:]
    segments["skullbase"] = "skull"
    segments.update(zip(FACE, FACE_SEGMENTS))
    for s in SIDES:
        arm = [f"{s}_sternoclavicular", f"{s}_acromioclavicular", f"{s}_shoulder", f"{s}_elbow", f"{s}_radiocarpal"]
        _chain(parents, arm, "vt1")
        segments.update(zip(arm, (f"{s}_{x}" for x in ("clavicle", "scapula", "upperarm", "forearm", "carpal"))))
        _hand_20(parents, segments, s)
    return parents, segments


PARENTS_11, SEGMENTS_11 = _build_11()
PARENTS_20, SEGMENTS_20 = _build_20()
JOINT_NAMES_11: tuple[str, ...] = tuple(PARENTS_11)
JOINT_NAMES_20: tuple[str, ...] = tuple(PARENTS_20)


def _build_map() -> dict[str, str]:
    mapping = {"humanoid_root": "HumanoidRoot"}
    for s in SIDES:
        mapping[f"{s}_talocrural"] = f"{s}_ankle"
        mapping[f"{s}_radiocarpal"] = f"{s}_wrist"
        thumb = ("carpometacarpal_1", "metacarpophalangeal_1", "carpal_interphalangeal_1")
        for i, joint in enumerate(thumb, start=1):
            mapping[f"{s}_{joint}"] = f"{s}_thumb{i}"
        for digit, finger in enumerate(FINGERS_11, start=2):
            parts = ("carpometacarpal", "metacarpophalangeal", "carpal_proximal_interphalangeal",
                     "carpal_distal_interphalangeal")
            for i, part in enumerate(parts):
                mapping[f"{s}_{part}_{digit}"] = f"{s}_{finger}{i}"
    return mapping


MAP_20_TO_11: dict[str, str] = _build_map()
MAP_11_TO_20: dict[str, str] = {v: k for k, v in MAP_20_TO_11.items()}


def _build_aliases() -> dict[str, str]:
    aliases = {
        "head": "skullbase", "skull": "skullbase", "neck": "vc4", "jaw": "temporomandibular",
        "spine": "vl1", "torso": "vl1", "waist": "vl1", "back": "vl1",
        "pelvis": "sacroiliac", "hips": "sacroiliac", "root": "HumanoidRoot", "body": "HumanoidRoot",
    }
    per_side = {
        "arm": "shoulder", "upper_arm": "shoulder", "upperarm": "shoulder", "shoulder": "shoulder",
        "forearm": "elbow", "elbow": "elbow", "hand": "wrist", "wrist": "wrist",
        "leg": "hip", "thigh": "hip", "hip": "hip", "knee": "knee", "calf": "knee", "shin": "knee",
        "lower_leg": "knee", "foot": "ankle", "ankle": "ankle", "toes": "metatarsal",
        "thumb": "thumb1", "index": "index1", "middle": "middle1", "ring": "ring1",
        "pinky": "pinky1", "little": "pinky1", "clavicle": "sternoclavicular",
        "collarbone": "sternoclavicular", "eye": "eyeball_joint", "eyelid": "eyelid_joint",
        "eyebrow": "eyebrow_joint",
    }
    for side, s in (("left", "l"), ("right", "r")):
        for word, joint in per_side.items():
            aliases[f"{side}_{word}"] = f"{s}_{joint}"
    return aliases


ALIASES: dict[str, str] = _build_aliases()
# The words a script may write for HumanoidRoot in move/4 (and that a variable's name may clash with).
ROOT_ALIASES = frozenset({"HumanoidRoot", "humanoid_root", "root", "body"})

# Aliases that stand for a region: when the humanoid lacks the target, the nearest
# present joint of the same chain is used, in this order of preference.
FALLBACKS: dict[str, tuple[str, ...]] = {
    "neck": ("vc4", "vc3", "vc5", "vc2", "vc6", "vc1", "vc7"),
    **{word: ("vl1", "vl2", "vl3", "vl4", "vl5", "vt12", "vt10", "vt6") for word in ("spine", "torso", "waist", "back")},
}

# Levels of articulation, in canonical (1.1) names; each level contains the one below.
_LOA1_11 = (["HumanoidRoot", "sacroiliac", "vl5", "vc4", "skullbase"]
            + [f"{s}_{j}" for s in SIDES for j in ("hip", "knee", "ankle", "shoulder", "elbow", "wrist")])
_HAND_11 = [f"{s}_thumb{i}" for s in SIDES for i in (1, 2, 3)] + [
    f"{s}_{f}{i}" for s in SIDES for f in FINGERS_11 for i in range(4)]
_LOA2_11 = _LOA1_11 + ["vl3", "vl1", "vt10", "vt6", "vt1", "vc2"] + _HAND_11 + [
    f"{s}_{j}" for s in SIDES
    for j in ("subtalar", "midtarsal", "metatarsal", "sternoclavicular", "acromioclavicular")]
# 1.1 LOA 3 is every 1.1 joint except the eyelids, eyebrows and jaw (89 joints).
_LOA3_11 = [j for j in JOINT_NAMES_11 if j not in FACE or j.endswith("eyeball_joint")]
LOA_11: dict[int, frozenset[str]] = {
    0: frozenset({"HumanoidRoot"}), 1: frozenset(_LOA1_11),
    2: frozenset(_LOA2_11), 3: frozenset(_LOA3_11),
}
# 2.0 levels (ISO/IEC 19774-1 4.9.6) in canonical names, without the toe joints that
# the 2.0 LOA figures leave unnumbered; LOA 1 there has no neck joint.
_LOA1_20 = [j for j in _LOA1_11 if j != "vc4"]
_LOA2_20 = _LOA1_20 + ["vl3", "vl1", "vt10", "vt6", "vt1", "vc4", "vc2"] + _HAND_11 + [
    f"{s}_{j}" for s in SIDES for j in ("sternoclavicular", "acromioclavicular")]
_LOA3_20 = _LOA2_20 + VL + VT + VC + list(FACE)
LOA_20: dict[int, frozenset[str]] = {
    0: frozenset({"HumanoidRoot"}), 1: frozenset(_LOA1_20), 2: frozenset(_LOA2_20),
    3: frozenset(_LOA3_20), 4: frozenset(MAP_20_TO_11.get(j, j) for j in JOINT_NAMES_20),
}

SITE_SUFFIXES = {"_tip": "end effector", "_view": "viewpoint", "_pt": "point"}
DISPLACER_SUFFIXES = ("_feature", "_action", "_config")


def canonical_name(name: str) -> str:
    """The 1.1 name for a 1.1 name, a 2.0 name with a 1.1 equivalent or an alias; else `name`."""
    if name in PARENTS_11:
        return name
    return MAP_20_TO_11.get(name) or ALIASES.get(name) or name


def is_standard_joint(name: str) -> bool:
    """True for a standard H-Anim 1.1 or 2.0 joint name (aliases and x_ names are not)."""
    return name in PARENTS_11 or name in PARENTS_20


def standard_parent(name: str) -> str | None:
    """The canonical name of a standard joint's parent, in the hierarchy of the standard the name is from.

    A 2.0 name gets its 2.0 parent (`l_carpometacarpal_2` -> `l_midcarpal_2`),
    a 1.1 name or an alias its 1.1 parent (`l_index0` -> `l_wrist`); None for
    the root and for names of neither standard.
    """
    if name in PARENTS_20 and name not in PARENTS_11:
        parent = PARENTS_20[name]
        return canonical_name(parent) if parent else None
    return PARENTS_11.get(canonical_name(name))


def standard_segment(name: str) -> str | None:
    """The standard segment a joint carries (1.1 name for 1.1 joints, 2.0 name for 2.0 joints)."""
    return SEGMENTS_11.get(name) or SEGMENTS_20.get(name)


def level_of_articulation(names: Iterable[str]) -> int:
    """The highest LOA (1.1 or 2.0 definition) whose joints are all present; -1 without a root."""
    present = {canonical_name(n) for n in names}
    best = -1
    for table in (LOA_11, LOA_20):
        for level in sorted(table):
            if not table[level] <= present:
                break
            best = max(best, level)
    return best


def site_kind(name: str) -> str | None:
    """'end effector' / 'viewpoint' / 'point' by suffix, 'application' for x_ names, else None."""
    if name.startswith("x_"):
        return "application"
    for suffix, kind in SITE_SUFFIXES.items():
        if name.endswith(suffix):
            return kind
    return None
