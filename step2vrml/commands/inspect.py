"""`step2vrml inspect AVATAR [--json]`: an avatar in, what a script author needs to know about each of its humanoids out.

Per humanoid: name, version, flavour (1.1 PROTO nodes or 2.0 HAnim nodes),
level of articulation (and what the next level lacks), info tags, the joint
tree with rest centers (metres, 3 decimals), segments, sites, viewpoints, and
the standard joints it lacks, grouped (body, spine, hands, face) with what that
means for scripts. "Standard" is the humanoid's own version's joint list, in
canonical names (the 1.1 name where one exists), since scripts use those.
`--json` prints {"file", "humanoids": [{"name", "version", "flavour", "loa",
"info", "joints": [{"name", "canonical", "def", "center", "parent"}],
"segments", "sites", "viewpoints", "missing"}]} with coordinates rounded to
4 decimals.
"""

from __future__ import annotations

import argparse
import json
import re

from ..avatar import names as N
from ..avatar.model import Humanoid

GROUPS = ("body", "spine", "hands", "face")
_HAND = re.compile(r"^[lr]_((thumb|index|middle|ring|pinky)\d|.*carp)")
_WIDTH = 100


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("avatar", metavar="AVATAR",
                        help="a .wrl/.x3d/.x3dv file or a shipped avatar's name (default, second, loa1)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")


def run(args: argparse.Namespace) -> int:
    from ..avatar.loader import load_avatar, resolve_avatar  # noqa: PLC0415 - readers load lazily

    from ..cli import print_diagnostics  # noqa: PLC0415

    path = resolve_avatar(args.avatar)
    scene, humanoids = load_avatar(str(path))
    print_diagnostics(scene.warnings)  # what the reader read past, on stderr
    if args.json:
        data = {"file": str(path), "humanoids": [describe(h) for h in humanoids]}
        print(json.dumps(data, indent=2, ensure_ascii=False))
    else:
        print(render_text(str(path), humanoids), end="")
    return 0


# ---------------------------------------------------------------- facts

def standard_joints(flavour: str) -> list[str]:
    """The humanoid's version's standard joints in canonical names, in the standard's order."""
    names = N.JOINT_NAMES_20 if flavour == "2.0" else N.JOINT_NAMES_11
    return list(dict.fromkeys(N.canonical_name(n) for n in names))


def missing_joints(h: Humanoid) -> list[str]:
    present = {j.canonical for j in h.joints.values()} | {N.canonical_name(j.name) for j in h.joints.values()}
    return [n for n in standard_joints(h.flavour) if n not in present]


def group_of(canonical: str) -> str:
    if canonical in N.FACE:
        return "face"
    if canonical in N.VL or canonical in N.VT or canonical in N.VC or canonical == "skullbase":
        return "spine"
    return "hands" if _HAND.match(canonical) else "body"


def loa_report(h: Humanoid) -> tuple[int, list[str]]:
    """(level of articulation, the joints the next level adds that this humanoid lacks)."""
    level = N.level_of_articulation(j.name for j in h.joints.values())
    table = N.LOA_20 if h.flavour == "2.0" else N.LOA_11
    present = {j.canonical for j in h.joints.values()}
    following = table.get(level + 1)
    lacking = [n for n in standard_joints(h.flavour) if following and n in following and n not in present]
    return level, lacking


def _r(value: float, digits: int) -> float:
    return round(float(value), digits) + 0.0  # + 0.0 turns -0.0 into 0.0


def _point(values, digits: int = 4) -> list[float]:
    return [_r(v, digits) for v in values]


def describe(h: Humanoid) -> dict:
    """The JSON description of one humanoid."""
    level, _ = loa_report(h)
    return {
        "name": h.name, "version": h.version, "flavour": h.flavour, "loa": level, "info": dict(h.info),
        "joints": [{"name": j.name, "canonical": j.canonical, "def": j.def_name,
                    "center": _point(j.center), "parent": j.parent} for j in h.joints.values()],
        "segments": [{"name": s.name, "def": s.def_name, "joint": s.joint} for s in h.segments.values()],
        "sites": [{"name": s.name, "def": s.def_name, "segment": s.segment, "joint": s.joint,
                   "position": _point(s.position)} for s in h.sites.values()],
        "viewpoints": [{"description": v.description, "def": v.def_name, "position": _point(v.position),
                        "orientation": _point(v.orientation)} for v in h.viewpoints],
        "missing": missing_joints(h),
    }


# ---------------------------------------------------------------- text

def render_text(path: str, humanoids: list[Humanoid]) -> str:
    """The human-readable report for every humanoid of the file."""
    parts = [f"{path}: {len(humanoids)} humanoid{'s' if len(humanoids) != 1 else ''}\n"]
    for h in humanoids:
        parts.append("\n" + "\n".join(_humanoid_lines(h)) + "\n")
    return "".join(parts)


def _humanoid_lines(h: Humanoid) -> list[str]:
    nodes = "VRML97 Humanoid/Joint PROTOs" if h.flavour == "1.1" else "X3D HAnimHumanoid nodes"
    level, lacking = loa_report(h)
    loa = f"level of articulation: {level}"
    if lacking:
        loa += f" (LOA {level + 1} also needs {_short(lacking, 8)})"
    version = f"  version: {h.version or '(none)'} (H-Anim {h.flavour}, {nodes})"
    lines = [f"humanoid '{h.name}'", version, "  " + loa]
    if h.info:
        lines.append("  info:")
        lines += [f"    {tag} = {' '.join(value.split())}" for tag, value in h.info.items()]
    lines.append(f"  joints ({len(h.joints)}), with rest centers in metres:")
    lines += _tree_lines(h)
    lines += _listing("segments", [f"{s.name} (on {s.joint})" for s in h.segments.values()])
    lines += _listing("sites", [f"{s.name} ({_xyz(s.position)})" for s in h.sites.values()])
    lines += _listing("viewpoints", [f"{v.description or v.def_name or '?'} ({_xyz(v.position)})"
                                     for v in h.viewpoints])
    lines += _missing_lines(h)
    return lines


def _xyz(values) -> str:
    return ", ".join(f"{_r(v, 3):.3f}" for v in values)


def _tree_lines(h: Humanoid) -> list[str]:
    """The joints indented by depth under their parents (roots in document order)."""
    carried = {}
    for segment in h.segments.values():
        carried.setdefault(segment.joint, segment.name)
    lines: list[str] = []
    stack = [(j.name, 0) for j in reversed(list(h.joints.values())) if j.parent is None]
    while stack:
        name, depth = stack.pop()
        joint = h.joints[name]
        label = name if joint.canonical == name else f"{name} [{joint.canonical}]"
        segment = f"  segment {carried[name]}" if name in carried else ""
        lines.append(f"    {'  ' * depth}{label}  ({_xyz(joint.center)}){segment}")
        stack += [(child, depth + 1) for child in reversed(joint.children)]
    return lines


def _listing(title: str, items: list[str]) -> list[str]:
    if not items:
        return [f"  {title}: none"]
    return [f"  {title} ({len(items)}):"] + ["    " + line for line in _pack(items, ", ", _WIDTH - 4)]


def _pack(items: list[str], separator: str, width: int) -> list[str]:
    """Items joined into lines of at most `width` characters, never breaking inside an item."""
    lines: list[str] = []
    current = ""
    for item in items:
        candidate = f"{current}{separator}{item}" if current else item
        if current and len(candidate) + len(separator.rstrip()) > width:
            lines.append(current + separator.rstrip())
            current = item
        else:
            current = candidate
    return lines + [current] if current else lines


def _short(names: list[str], limit: int) -> str:
    return ", ".join(names[:limit]) + (f" and {len(names) - limit} more" if len(names) > limit else "")


def _missing_lines(h: Humanoid) -> list[str]:
    missing = missing_joints(h)
    total = len(standard_joints(h.flavour))
    if not missing:
        return [f"  missing standard joints: none (all {total} H-Anim {h.flavour} joints are present)"]
    lines = [f"  missing standard joints ({len(missing)} of {total} H-Anim {h.flavour} joints):"]
    for group in GROUPS:
        names = [n for n in missing if group_of(n) == group]
        if not names:
            continue
        example = _example(names)
        consequence = f"scripts that turn {example} will warn and skip"
        if group == "spine" and h.lookup.get("spine"):
            consequence += f"; 'spine', 'torso' and 'back' use {h.lookup['spine']}"
        lines.append(f"    {group} ({len(names)}): {consequence}")
        lines += ["      " + line for line in _pack(names, " ", _WIDTH - 6)]
    return lines


def _example(names: list[str]) -> str:
    """The missing joint scripts most often turn, for the consequence line."""
    for preferred in ("l_index1", "vc4", "l_elbow", "l_eyelid_joint"):
        if preferred in names:
            return preferred
    return names[0]
