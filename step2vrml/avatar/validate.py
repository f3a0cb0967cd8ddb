"""A scene tree (or a file) in, its H-Anim conformance findings out: `validate_scene`, `validate_file`.

H-Anim 1.1 rules apply to a VRML97 `Humanoid` (PROTO nodes), HAnim 2.0 rules
(X3D 4.0, ISO/IEC 19774-1:2019) to an `HAnimHumanoid` in either X3D encoding.
Each finding is a `Diagnostic` on the offending node or ROUTE; the list is
sorted by position and deterministic. Decisions taken here:

Errors (structure: a conforming browser or our compiler can trip on them)
- no humanoid; a humanoid without a name or a version; in X3D 4 a version other
  than "2.0" (the XSD's hanimVersionChoices is bounded); in VRML97 an H-Anim
  node type the file does not declare as PROTO / EXTERNPROTO;
- a field the node's interface lacks (an X3D child without containerField
  lands in one), and a joint / segment / site in a humanoid field not meant for
  it (a joint belongs in humanoidBody / skeleton or joints); viewpoints that
  are not Viewpoint nodes (1.1) or HAnimSites (2.0, each holding a Viewpoint);
- placement: a Joint only as a child of a Joint (or the body field), a Segment
  directly in its Joint's children, a Site inside a Segment (2.0 also allows a
  Joint: X3D's HAnimJoint children include HAnimSite); a node placed twice;
- DEF names: every Joint, Segment and Site (2.0 viewpoint sites too) has
  DEF = prefix + name, the prefix most of its joints share (which no other
  humanoid may use; H-Anim 2.0 allows any, a 1.1 humanoid not using `hanim_`
  gets a warning), `hanim_` when no joint has one;
- two joints (segments, sites) of one humanoid with the same name, or none;
- every joint listed exactly once in the humanoid's `joints`, and nothing
  listed there that is not in the body;
- rest pose: joint rotations identity, translations zero, scales one (the
  humanoid's own transform may place it anywhere); llimit / ulimit, when
  given, three values;
- hierarchy: for each standard-named joint, its nearest standard-named ancestor
  in the file must be its nearest ancestor in the standard hierarchy among the
  standard joints this humanoid has. That allows skipping joints and forbids
  inserting a standard joint into the chain or reordering it; `x_` and other
  non-standard joints may sit anywhere and do not break the chain. A joint
  named in the other version's spelling is placed by its equivalent;
- an X3D `loa` outside -1..4;
- animation (validate_anim.py): ROUTE endpoints exist, go from an output event
  to an input event, and have the same field type; key / keyValue counts agree,
  keys are non-decreasing within [0, 1], rotation axes are unit length (within
  0.005), TimeSensor cycleInterval > 0.

Warnings (naming: the file works, but scripts may not find what they expect)
- joint and segment names outside the humanoid's version's standard list,
  unless `x_`-prefixed: a did-you-mean for each name that is neither 1.1 nor
  2.0. Names of the other version (1.1 names in a 2.0 humanoid, which every
  X3D file compiled from a VRML97 avatar has, and the other way round) get ONE
  warning per humanoid and kind, listing a few with their equivalents; a lone
  one is reported where it is, with its equivalent. X3D 4.0's XSD enumerates
  only the 2.0 names (hanimJointNameValues, "unbounded"), so 1.1 names in an
  X3D humanoid are warned about, not rejected, and scripts use either;
- a standard segment on a joint other than the one the standard gives it;
- segments or sites missing from (or listed twice in) `segments` / `sites`:
  animation does not depend on those lists;
- site names without `_tip`, `_view`, `_pt` (or an `x_` prefix), displacers
  without `_feature`, `_action`, `_config`;
- viewpoints: 1.1 viewpoints whose description and DEF name (prefix removed)
  are none of Front_view, Side_view, Top_view, Inclined_view, Best_view; 2.0
  viewpoint sites not ending in `_view`;
- a version other than "1.1" on a VRML97 Humanoid; an X3D `loa` the joints do
  not reach; `info` entries that are not `tag=value`.
"""

from __future__ import annotations

from pathlib import Path

from ..diagnostics import Diagnostic, Span, did_you_mean
from . import names as N
from .scene import Node, Scene
from .validate_anim import check_animation
from .validate_hanim import (
    Body, Fields, Findings, Part, check_structure, humanoid_bodies, in_flavour, nodes_of,
)

STANDARD_VIEWS = ("Front_view", "Side_view", "Top_view", "Inclined_view", "Best_view")


def validate_scene(scene: Scene) -> list[Diagnostic]:
    """Every H-Anim conformance finding about the scene, sorted by position."""
    out = Findings()
    out.items.extend(scene.warnings)  # what the reader read past: a validator should say so too
    fields = Fields(scene)
    bodies = humanoid_bodies(scene, fields, out)
    if bodies:
        check_structure(scene, bodies, fields, out)
        for body in bodies:
            check_names(body, fields, out)
    else:
        out.error("no Humanoid node: an H-Anim file has one Humanoid (VRML97 PROTO) or HAnimHumanoid (X3D)",
                  Span(scene.filename, 1, 1))
    check_animation(scene, fields, out)
    return sort_diagnostics(out.items)


def validate_file(path: str | Path) -> list[Diagnostic]:
    """Read and validate one file; an unreadable or unparsable file raises StepError."""
    from .loader import load_scene  # noqa: PLC0415 - the readers' grammars load lazily

    return validate_scene(load_scene(Path(path)))


def sort_diagnostics(items: list[Diagnostic]) -> list[Diagnostic]:
    """By file position; findings without a span last; ties keep the order they were found in."""
    def key(pair):
        index, diag = pair
        span = diag.span
        if span is None:
            return (1, "", 0, 0, index)
        return (0, span.file, span.line, span.column, index)

    return [d for _, d in sorted(enumerate(items), key=key)]


def counts(items: list[Diagnostic]) -> tuple[int, int]:
    """(errors, warnings) among the findings."""
    errors = sum(1 for d in items if d.severity == "error")
    return errors, sum(1 for d in items if d.severity == "warning")


# ---------------------------------------------------------------- naming rules (warnings)

_VERSIONS = {"1.1": ("H-Anim 1.1", "H-Anim 2.0"), "2.0": ("H-Anim 2.0", "H-Anim 1.1")}


def _segment_maps() -> tuple[dict[str, str], dict[str, str]]:
    """1.1 segment name <-> 2.0 segment name, through the joints that carry them."""
    to_20 = {}
    for joint, segment in N.SEGMENTS_11.items():
        joint_20 = N.MAP_11_TO_20.get(joint, joint)
        if joint_20 in N.SEGMENTS_20:
            to_20[segment] = N.SEGMENTS_20[joint_20]
    return to_20, {v: k for k, v in to_20.items()}


SEGMENT_11_TO_20, SEGMENT_20_TO_11 = _segment_maps()


def _tables(flavour: str):
    """(own joints, other joints, joint map other->own, own segments by joint, segment map other->own)."""
    if flavour == "2.0":
        return N.PARENTS_20, N.PARENTS_11, N.MAP_11_TO_20, N.SEGMENTS_20, SEGMENT_11_TO_20
    return N.PARENTS_11, N.PARENTS_20, N.MAP_20_TO_11, N.SEGMENTS_11, SEGMENT_20_TO_11


def check_names(body: Body, fields: Fields, out: Findings) -> None:
    """The naming warnings of one humanoid: joints, segments, sites, displacers, viewpoints, loa, info."""
    checks = {"joint": _joint_name, "segment": _segment_name, "site": _site_name,
              "displacer": _displacer_name}
    foreign: Foreign = {"joint": [], "segment": []}
    for part in body.parts:
        if part.name:
            checks[part.kind](part, body, out, foreign)
    for kind, found in foreign.items():
        _report_foreign(kind, found, body, fields, out)
    _check_viewpoints(body, fields, out)
    _check_loa(body, fields, out)
    for entry in fields.strings(body.node, "info"):
        if "=" not in entry:
            out.warning(f"info entry \"{entry[:40]}\" is not a tag=value pair", body.node.span)


# kind -> the joints (segments) named in the other H-Anim version, in document order, each with its
# equivalent in the humanoid's own version (None when that version has none)
Foreign = dict[str, list[tuple[Part, str | None]]]


def _joint_name(part: Part, body: Body, out: Findings, foreign: Foreign) -> None:
    name = part.name
    own, other, mapping, _, _ = _tables(body.flavour)
    if name in own or name.startswith("x_"):
        return
    if name in other:
        foreign["joint"].append((part, mapping.get(name)))
        return
    mine = _VERSIONS[body.flavour][0]
    hint = did_you_mean(name, own)
    out.warning(f"joint '{name}' is not a standard {mine} name{hint or ' (extra joints are named x_...)'}",
                part.node.span)


def _segment_name(part: Part, body: Body, out: Findings, foreign: Foreign) -> None:
    name = part.name
    _, _, _, by_joint, mapping = _tables(body.flavour)
    standard = set(by_joint.values())
    if name.startswith("x_"):
        return
    if name not in standard:
        other = set((N.SEGMENTS_11 if body.flavour == "2.0" else N.SEGMENTS_20).values())
        if name in mapping:
            foreign["segment"].append((part, mapping[name]))
        elif name in other:
            foreign["segment"].append((part, None))
            return
        else:
            hint = (did_you_mean(name, standard) or _carried_hint(part, body)
                    or " (extra segments are named x_...)")
            mine = _VERSIONS[body.flavour][0]
            out.warning(f"segment '{name}' is not a standard {mine} name{hint}", part.node.span)
            return
    _segment_owner(part, body, mapping.get(name, name), out)


def _report_foreign(kind: str, found: list[tuple[Part, str | None]], body: Body, fields: Fields,
                    out: Findings) -> None:
    """One warning for the humanoid's other-version names; a lone one where it is, with its equivalent."""
    if len(found) > 1:
        out.warning(_foreign_summary(kind, found, body, fields), body.node.span)
        return
    mine, theirs = _VERSIONS[body.flavour]
    for part, equivalent in found:
        if equivalent:
            message = f"{kind} '{part.name}' is an {theirs} name; {mine} calls it '{equivalent}'"
        elif kind == "joint":
            message = (f"joint '{part.name}' is an {theirs} joint with no {mine} equivalent "
                       f"(as an extra joint it would be 'x_{part.name}')")
        else:
            message = f"segment '{part.name}' is an {theirs} segment with no {mine} equivalent"
        out.warning(message, part.node.span)


def _foreign_summary(kind: str, found: list[tuple[Part, str | None]], body: Body, fields: Fields) -> str:
    """'humanoid 'h' uses H-Anim 1.1 joint names for 49 joints (a, b, c, ...); X3D 4.0 HAnim expects ...'."""
    mine, theirs = (v.split()[-1] for v in _VERSIONS[body.flavour])
    if body.flavour == "1.1":
        expects = "H-Anim 1.1"
    else:
        expects = "X3D 4.0 HAnim" if fields.x3d4 else "HAnim 2.0"
    mapped = [(part.name, equivalent) for part, equivalent in found if equivalent]
    unmapped = [part.name for part, equivalent in found if not equivalent]
    who = f"humanoid '{body.name}'" if body.name else "the humanoid"
    text = f"{who} uses H-Anim {theirs} {kind} names for {len(found)} {kind}s"
    if mapped:
        text += (f" ({_some(n for n, _ in mapped)}); {expects} expects the {mine} names "
                 f"({_some(e for _, e in mapped)})")
        if unmapped:
            text += f"; {len(unmapped)} of them {'has' if len(unmapped) == 1 else 'have'} no {mine} equivalent"
    else:
        text += f" with no {mine} equivalent"
    if unmapped:
        text += f" ({_some(unmapped)}; extra {kind}s are named x_...)"
    return text + ": scripts work either way"


def _some(names, shown: int = 3) -> str:
    """The first few names, then '...' when there are more."""
    names = list(names)
    return ", ".join(names[:shown]) + (", ..." if len(names) > shown else "")


def _carried_hint(part: Part, body: Body) -> str:
    """'; joint 'x' carries the segment 'y'' when the segment's joint is standard."""
    joint = part.parent if part.parent and part.parent.kind == "joint" else None
    std = in_flavour(joint.name, body.flavour) if joint else None
    expected = _tables(body.flavour)[3].get(std) if std else None
    return f"; joint '{joint.name}' carries the segment '{expected}'" if expected else ""


def _segment_owner(part: Part, body: Body, segment: str, out: Findings) -> None:
    """A standard segment on the joint the standard gives it (nancy's torso segment on vl1 is fine)."""
    joint = part.parent if part.parent and part.parent.kind == "joint" else None
    if joint is None:
        return  # placement is reported by the structural checks
    _, _, _, by_joint, _ = _tables(body.flavour)
    owner = next((j for j, s in by_joint.items() if s == segment), None)
    std = in_flavour(joint.name, body.flavour)
    if std is not None and by_joint.get(std) == segment:
        return
    mine = _VERSIONS[body.flavour][0]
    if std is None:
        out.warning(f"segment '{part.name}' is carried by the non-standard joint '{joint.name}'; "
                    f"{mine} puts it on '{owner}'", part.node.span)
    else:
        out.warning(f"segment '{part.name}' is carried by joint '{joint.name}'; {mine} gives "
                    f"'{joint.name}' the segment '{by_joint.get(std)}' and '{part.name}' to '{owner}'",
                    part.node.span)


def _site_name(part: Part, body: Body, out: Findings, _foreign: Foreign) -> None:
    if N.site_kind(part.name) is None:
        out.warning(f"site '{part.name}' has no standard suffix: _tip (end effector), _view (viewpoint) "
                    f"or _pt (point, e.g. '{part.name}_pt'), or an x_ prefix for an application site",
                    part.node.span)


def _displacer_name(part: Part, body: Body, out: Findings, _foreign: Foreign) -> None:
    if not part.name.endswith(N.DISPLACER_SUFFIXES):
        out.warning(f"displacer '{part.name}' has no standard suffix (_feature, _action or _config)",
                    part.node.span)


def _check_viewpoints(body: Body, fields: Fields, out: Findings) -> None:
    value = body.node.fields.get("viewpoints")
    for node, span in nodes_of(value) if value is not None else []:
        if body.flavour == "2.0" and node.type == "HAnimSite":
            _viewpoint_site(node, body, fields, out)
        elif body.flavour == "1.1" and node.type == "Viewpoint":
            _viewpoint_11(node, body, fields, out)
        elif body.flavour == "2.0" and node.type == "Viewpoint":  # H-Anim kinds: _check_humanoid_fields
            out.error("the humanoid's viewpoints hold HAnimSite nodes (each holding its Viewpoint), "
                      "not Viewpoint", span)


def _viewpoint_11(node: Node, body: Body, fields: Fields, out: Findings) -> None:
    description = fields.text(node, "description")
    def_name = node.def_name or ""
    bare = def_name[len(body.prefix):] if def_name.startswith(body.prefix) else def_name
    if description in STANDARD_VIEWS or bare in STANDARD_VIEWS:
        return
    shown = description or def_name
    if not shown:
        out.warning("viewpoint without a name: give it a description such as 'Front_view'", node.span)
        return
    hint = did_you_mean(shown, STANDARD_VIEWS) or did_you_mean(bare, STANDARD_VIEWS)
    out.warning(f"viewpoint '{shown}' is not an H-Anim viewpoint name ({', '.join(STANDARD_VIEWS)}){hint}",
                node.span)


def _viewpoint_site(node: Node, body: Body, fields: Fields, out: Findings) -> None:
    """2.0 viewpoints are sites: the site DEF rule applies, and the name ends in _view."""
    name = fields.text(node, "name") or ""
    if not name:
        out.error("viewpoint HAnimSite without a name (expected e.g. 'Front_view')", node.span)
        return
    if node.def_name != body.prefix + name:
        given = f"DEF name '{node.def_name}'" if node.def_name else "no DEF name"
        out.error(f"site '{name}' has {given}; expected '{body.prefix}{name}' "
                  "(the humanoid's prefix plus its name)", node.span)
    if not name.endswith("_view"):
        hint = did_you_mean(name + "_view", STANDARD_VIEWS)
        out.warning(f"viewpoint site '{name}' should end in _view{hint}", node.span)


def _check_loa(body: Body, fields: Fields, out: Findings) -> None:
    """An X3D humanoid's declared level of articulation against the joints it has."""
    declared = fields.numbers(body.node, "loa")
    if body.flavour != "2.0" or not declared:
        return
    level = int(declared[0])
    if level not in N.LOA_20 and level != -1:
        out.error(f"loa {level} is not a level of articulation (-1 for none, or 0 to 4)", body.node.span)
        return
    present = {N.canonical_name(p.name) for p in body.of_kind("joint")}
    required = N.LOA_20.get(level, frozenset())
    missing = [n for n in N.JOINT_NAMES_20
               if N.canonical_name(n) in required and N.canonical_name(n) not in present]
    if missing:
        shown = ", ".join(missing[:6]) + (", ..." if len(missing) > 6 else "")
        out.warning(f"the humanoid declares loa {level} but lacks {len(missing)} of its joints: {shown}",
                    body.node.span)
