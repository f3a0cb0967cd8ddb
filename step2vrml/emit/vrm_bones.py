"""The H-Anim 1.1 joint names in; the VRM 1.0 humanoid bone each one plays out (for glTF's `extras`, so retargeting tools find the bones).

VRM 1.0 (VRMC_vrm, humanoid.md) names 55 bones; each gets the first of its
H-Anim candidates that the avatar has and that no earlier bone took, so an
avatar with fewer spine joints (LOA 1: vl5, vc4) still maps its spine,
neck and head in order. Sides are the humanoid's own in both standards.
`hips` is HumanoidRoot: in H-Anim the legs hang from sacroiliac and the
spine from HumanoidRoot, and VRM's hips must be the ancestor of both.
"""

from __future__ import annotations

_SPINE = {
    "hips": ["HumanoidRoot"],
    "spine": ["vl5", "vl4", "vl3", "vl2", "vl1"],
    "chest": ["vt12", "vt11", "vt10", "vt9", "vt8", "vt7"],
    "upperChest": ["vt1", "vt2", "vt3", "vt4", "vt5", "vt6"],
    "neck": ["vc7", "vc6", "vc5", "vc4", "vc3", "vc2", "vc1"],
    "head": ["skullbase"],
    "jaw": ["temporomandibular"],
}

_SIDED = {  # VRM bone (without side) -> H-Anim joint (without the l_/r_ prefix)
    "Eye": "eyeball_joint",
    "UpperLeg": "hip", "LowerLeg": "knee", "Foot": "ankle", "Toes": "metatarsal",
    "Shoulder": "sternoclavicular", "UpperArm": "shoulder", "LowerArm": "elbow", "Hand": "wrist",
    "ThumbMetacarpal": "thumb1", "ThumbProximal": "thumb2", "ThumbDistal": "thumb3",
}
for _vrm, _hanim in (("Index", "index"), ("Middle", "middle"), ("Ring", "ring"), ("Little", "pinky")):
    for _part, _n in (("Proximal", 1), ("Intermediate", 2), ("Distal", 3)):
        _SIDED[f"{_vrm}{_part}"] = f"{_hanim}{_n}"

CANDIDATES: dict[str, list[str]] = dict(_SPINE)
for _side, _prefix in (("left", "l_"), ("right", "r_")):
    for _bone, _joint in _SIDED.items():
        CANDIDATES[f"{_side}{_bone}"] = [_prefix + _joint]


def human_bones(canonical_names: list[str]) -> dict[str, str]:
    """VRM bone -> the canonical H-Anim name that plays it, for the joints present."""
    present = set(canonical_names)
    taken: set[str] = set()
    out: dict[str, str] = {}
    for bone, candidates in CANDIDATES.items():
        for name in candidates:
            if name in present and name not in taken:
                out[bone] = name
                taken.add(name)
                break
    return out
