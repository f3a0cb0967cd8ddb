"""A scene tree in, its H-Anim humanoids' structural findings out (placement, listing, DEF names, rest pose, limits, chain order).

`humanoid_bodies(scene)` finds every Humanoid / HAnimHumanoid and walks its
body (`humanoidBody` in 1.1, `skeleton` in 2.0) into `Part`s: one per Joint,
Segment, Site or Displacer, each knowing its nearest H-Anim ancestor and the
node that directly holds it. `check_structure` runs the structural rules on
them; the naming rules live in validate.py and the animation rules in
validate_anim.py. The rules and their severities are documented in
validate.py's docstring.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

from ..diagnostics import Diagnostic, Span, did_you_mean
from . import names as N
from .fieldtypes import X3D_ACCESS, node_fields
from .scene import ExternProto, Node, NodeList, Proto, Scene, Use, Values

KINDS = {
    "Humanoid": "humanoid", "HAnimHumanoid": "humanoid",
    "Joint": "joint", "HAnimJoint": "joint",
    "Segment": "segment", "HAnimSegment": "segment",
    "Site": "site", "HAnimSite": "site",
    "Displacer": "displacer", "HAnimDisplacer": "displacer",
}
LIST_FIELDS = {"joint": "joints", "segment": "segments", "site": "sites"}
TOLERANCE = 1e-6  # rest-pose values are written exactly; this only absorbs exporters' float noise


# ---------------------------------------------------------------- findings and field values

@dataclass
class Findings:
    """The diagnostics of one validation run, in the order they were found."""

    items: list[Diagnostic] = field(default_factory=list)

    def error(self, message: str, span: Span | None) -> None:
        self.items.append(Diagnostic("error", message, span))

    def warning(self, message: str, span: Span | None) -> None:
        self.items.append(Diagnostic("warning", message, span))


class Fields:
    """Field values and interfaces of a scene's nodes, with PROTO defaults where a field is not written."""

    def __init__(self, scene: Scene):
        self.protos: dict[str, Proto | ExternProto] = scene.protos()
        self.x3d4 = scene.encoding != "vrml97" and not (scene.version or "4").startswith("3")

    def value(self, node: Node, name: str):
        """The field as written, else the PROTO interface's default, else None (the node type's default)."""
        if name in node.fields:
            return node.fields[name]
        proto = self.protos.get(node.type)
        if proto is not None:
            for decl in proto.interface:
                if decl.name == name:
                    return decl.default
        return None

    def numbers(self, node: Node, name: str) -> list[float] | None:
        value = self.value(node, name)
        if isinstance(value, Values):
            try:
                return value.floats()
            except (TypeError, ValueError):
                return None
        return None

    def text(self, node: Node, name: str) -> str | None:
        value = self.value(node, name)
        if isinstance(value, Values) and value.items:
            return str(value.items[0])
        return None

    def strings(self, node: Node, name: str) -> list[str]:
        value = self.value(node, name)
        return [str(v) for v in value.items] if isinstance(value, Values) else []

    def interface(self, node: Node) -> dict[str, tuple[str, str]] | None:
        """field -> (type, X3D access): the node's PROTO interface, else the built-in table; None if unknown."""
        proto = self.protos.get(node.type)
        if proto is not None:
            table = {d.name: (d.type, X3D_ACCESS[d.access]) for d in proto.interface}
        else:
            table = node_fields(node.type)
            if not table and not node.interface:
                return None
        for decl in node.interface:  # Script / shader fields declared on the node itself
            table[decl.name] = (decl.type, X3D_ACCESS[decl.access])
        return table


def nodes_of(value) -> list[tuple[Node, Span | None]]:
    """The nodes of a field value with the span that placed each (the USE's own span for a USE)."""
    items = value.nodes if isinstance(value, NodeList) else [value]
    out = []
    for item in items:
        if isinstance(item, Node):
            out.append((item, item.span))
        elif isinstance(item, Use) and item.node is not None:
            out.append((item.node, item.span or item.node.span))
    return out


# ---------------------------------------------------------------- the walk

@dataclass(eq=False)
class Part:
    """One Joint, Segment, Site or Displacer found in a humanoid's body."""

    kind: str  # "joint" | "segment" | "site" | "displacer"
    node: Node
    name: str  # the name field as written; "" when missing
    parent: "Part | None"  # nearest H-Anim ancestor in the body; None at the top
    holder: Node | None  # the node whose field directly holds this one; None for a humanoid field
    span: Span | None  # the node's definition (or the USE that placed it)


@dataclass(eq=False)
class Body:
    """One humanoid: its node, flavour ("1.1" PROTO nodes, "2.0" HAnim nodes), parts in document order."""

    node: Node
    flavour: str
    name: str
    parts: list[Part] = field(default_factory=list)
    prefix: str = "hanim_"  # the DEF prefix its joints share (set by check_def_names)

    def of_kind(self, kind: str) -> list[Part]:
        return [p for p in self.parts if p.kind == kind]

    @property
    def body_field(self) -> str:
        return "skeleton" if self.flavour == "2.0" else "humanoidBody"


def humanoid_bodies(scene: Scene, fields: Fields, out: Findings) -> list[Body]:
    """Every humanoid of the scene, walked; nodes placed twice in one body are reported."""
    bodies = []
    for node in scene.nodes():
        if KINDS.get(node.type) != "humanoid":
            continue
        flavour = "2.0" if node.type == "HAnimHumanoid" else "1.1"
        body = Body(node, flavour, fields.text(node, "name") or "")
        _Walker(body, fields, out).field(node, body.body_field)
        bodies.append(body)
    return bodies


class _Walker:
    def __init__(self, body: Body, fields: Fields, out: Findings):
        self.body, self.fields, self.out = body, fields, out
        self.seen: set[int] = set()

    def field(self, humanoid: Node, name: str) -> None:
        value = humanoid.fields.get(name)
        if value is not None:
            self.value(value, None, None)

    def value(self, value, parent: Part | None, holder: Node | None) -> None:
        items = value.nodes if isinstance(value, NodeList) else [value]
        for item in items:
            if isinstance(item, Node):
                self.node(item, item.span, parent, holder)
            elif isinstance(item, Use) and item.node is not None and item.node.type in KINDS:
                self.node(item.node, item.span, parent, holder)  # geometry USEs hold no H-Anim nodes

    def node(self, node: Node, span: Span | None, parent: Part | None, holder: Node | None) -> None:
        kind = KINDS.get(node.type)
        if kind == "humanoid":
            return  # a humanoid inside a humanoid is walked on its own
        if kind is not None:
            if id(node) in self.seen:
                self.out.error(f"{node.type} '{self.fields.text(node, 'name') or node.def_name}' is placed "
                               "twice in the humanoid's body (USE it only in the humanoid's lists)", span)
                return
            self.seen.add(id(node))
            part = Part(kind, node, self.fields.text(node, "name") or "", parent, holder, span)
            self.body.parts.append(part)
            parent = part
        for value in node.fields.values():
            if isinstance(value, (Node, Use, NodeList)):
                self.value(value, parent, node)


# ---------------------------------------------------------------- structural checks

def check_structure(scene: Scene, bodies: list[Body], fields: Fields, out: Findings) -> None:
    """Every structural rule, for every humanoid (the caller has checked that there is one)."""
    _check_declared(scene, fields, out)
    taken: dict[str, Body] = {}
    for body in bodies:
        _check_header(body, fields, out)
        _check_fields(body, fields, out)
        _check_humanoid_fields(body, out)
        _check_placement(body, out)
        check_def_names(body, len(bodies), out)
        if body.prefix in taken and body.of_kind("joint"):
            out.error(f"humanoid '{body.name}' uses the DEF prefix '{body.prefix}' of humanoid "
                      f"'{taken[body.prefix].name}': each humanoid needs its own prefix", body.node.span)
        taken.setdefault(body.prefix, body)
        _check_unique_names(body, out)
        for kind in LIST_FIELDS:
            _check_listing(body, kind, out)
        _check_rest_pose(body, fields, out)
        _check_chain(body, out)


def _check_declared(scene: Scene, fields: Fields, out: Findings) -> None:
    """VRML97 has no H-Anim nodes built in: the file must declare the PROTOs it uses."""
    if scene.encoding != "vrml97":
        return
    first: dict[str, Node] = {}
    for node in scene.nodes():
        if KINDS.get(node.type) and node.type in ("Humanoid", "Joint", "Segment", "Site", "Displacer"):
            first.setdefault(node.type, node)
    for type_name, node in first.items():
        if type_name not in fields.protos:
            out.error(f"'{type_name}' is not declared: a VRML97 file needs the H-Anim 1.1 PROTO "
                      f"(or EXTERNPROTO) {type_name} before it uses the node", node.span)


def _check_header(body: Body, fields: Fields, out: Findings) -> None:
    node = body.node
    if not body.name:
        out.error(f"the {node.type} has no name (H-Anim requires the humanoid's name)", node.span)
    version = fields.text(node, "version")
    if version is None and body.flavour == "2.0" and fields.x3d4:
        version = "2.0"  # the X3D 4 default
    if not version:
        out.error(f"the {node.type} has no version (H-Anim requires it: \"1.1\" or \"2.0\")", node.span)
    elif body.flavour == "2.0":
        allowed = ("2.0",) if fields.x3d4 else ("1.0", "2.0")
        if version not in allowed:
            out.error(f"HAnimHumanoid version \"{version}\" is not allowed here: X3D "
                      f"{'4' if fields.x3d4 else '3'} accepts {' or '.join(allowed)}", node.span)
    elif version != "1.1":
        out.warning(f"Humanoid version \"{version}\": this file is checked by the H-Anim 1.1 rules",
                    node.span)


def _check_fields(body: Body, fields: Fields, out: Findings) -> None:
    """Fields the node's interface lacks (an X3D child without the right containerField lands in one)."""
    for node in [body.node] + [p.node for p in body.parts]:
        table = fields.interface(node)
        if table is None:
            continue
        for name, value in node.fields.items():
            if name in table:
                continue
            hint = ""
            if isinstance(value, (Node, Use, NodeList)) and node is body.node:
                hint = f" (the root joint goes in '{body.body_field}': set its containerField)"
            out.error(f"{node.type} has no field '{name}'{did_you_mean(name, table) or hint}", node.span)


# H-Anim node kinds each humanoid field may hold, per flavour
_HUMANOID_FIELDS = {
    "1.1": {"humanoidBody": {"joint"}, "joints": {"joint"}, "segments": {"segment"}, "sites": {"site"},
            "viewpoints": set()},
    "2.0": {"skeleton": {"joint", "site"}, "joints": {"joint"}, "segments": {"segment"},
            "sites": {"site"}, "viewpoints": {"site"}},
}


def _check_humanoid_fields(body: Body, out: Findings) -> None:
    """Joints, segments and sites only in the humanoid fields meant for them."""
    allowed = _HUMANOID_FIELDS[body.flavour]
    for name, value in body.node.fields.items():
        if not isinstance(value, (Node, Use, NodeList)):
            continue
        for node, span in nodes_of(value):
            kind = KINDS.get(node.type)
            if kind is None or kind == "humanoid" or kind in allowed.get(name, ()):
                continue
            homes = [f for f, kinds in allowed.items() if kind in kinds]
            label = fields_name(node) or node.def_name
            if name == "viewpoints":  # a 2.0 viewpoint site carried into a 1.1 humanoid
                out.error(f"{node.type} '{label}' is in the humanoid's viewpoints: H-Anim 1.1 viewpoints "
                          "are Viewpoint nodes", span)
                continue
            out.error(f"{node.type} '{label}' is in the humanoid's '{name}' field; "
                      f"a {kind} belongs in {' or '.join(repr(h) for h in homes) or 'a segment'}", span)


def _check_placement(body: Body, out: Findings) -> None:
    """Joints inside joints (or the body field), segments directly in joints, sites inside segments."""
    site_parents = ("segment", "joint") if body.flavour == "2.0" else ("segment",)
    for part in body.parts:
        if part.holder is None:
            continue  # straight in the body field: _check_humanoid_fields decides
        what = f"{part.node.type} '{part.name or part.node.def_name or '?'}'"
        holder = part.holder.type
        parent_kind = part.parent.kind if part.parent else None
        if part.kind == "joint" and KINDS.get(holder) != "joint":
            where = "a segment" if parent_kind == "segment" else f"a {holder}"
            out.error(f"{what} sits inside {where}: a joint may only be a child of another joint "
                      f"(or of the humanoid's {body.body_field})", part.span)
        elif part.kind == "segment" and KINDS.get(holder) != "joint":
            out.error(f"{what} must be directly inside its joint's children, not in a {holder}", part.span)
        elif part.kind == "site" and parent_kind not in site_parents:
            out.error(f"{what} must be inside a segment" + (" or a joint" if body.flavour == "2.0" else ""),
                      part.span)


def check_def_names(body: Body, humanoids: int, out: Findings) -> None:
    """DEF = common prefix + name for joints, segments and sites; the prefix is the one most joints use."""
    named = [p for p in body.parts if p.kind in LIST_FIELDS and p.name]
    prefixes = Counter(p.node.def_name[: -len(p.name)] for p in named
                       if p.node.def_name and p.node.def_name.endswith(p.name) and p.kind == "joint")
    # ISO/IEC 19774-1:2019 (H-Anim 2.0) Annex C, HAnimHumanoid: the humanoid's name "shall also be
    # used as the DEF name ... with a distinguishing prefix in front of it. That prefix can be
    # anything." The parts follow the same pattern, so the prefix is the one most joints share,
    # whatever it is (Toddler_ as well as hanim_); parts that stray from it are the errors.
    # H-Anim 1.1's examples and tools use hanim_, so a 1.1 humanoid with another one gets a warning.
    if prefixes:
        body.prefix = max(prefixes.items(), key=lambda kv: kv[1])[0]  # ties: the first one met
    else:
        body.prefix = "hanim_" if humanoids == 1 else f"{body.name}_"
    if humanoids == 1 and body.flavour == "1.1" and body.prefix != "hanim_":
        out.warning(f"humanoid '{body.name}' uses the DEF prefix '{body.prefix}' for its joints; "
                    "H-Anim 1.1 humanoids use 'hanim_' (H-Anim 2.0 allows any consistent prefix)",
                    body.node.span)
    for part in named:
        expected = body.prefix + part.name
        if part.node.def_name == expected:
            continue
        given = f"DEF name '{part.node.def_name}'" if part.node.def_name else "no DEF name"
        out.error(f"{part.kind} '{part.name}' has {given}; expected '{expected}' "
                  "(the humanoid's prefix plus its name)", part.node.span)


def _check_unique_names(body: Body, out: Findings) -> None:
    for kind in ("joint", "segment", "site"):
        first: dict[str, Part] = {}
        for part in body.of_kind(kind):
            if not part.name:
                out.error(f"{part.node.type} without a name", part.span)
            elif part.name in first:
                line = first[part.name].span.line if first[part.name].span else "?"
                out.error(f"a second {kind} named '{part.name}' (the first is on line {line})", part.span)
            else:
                first[part.name] = part


def _check_listing(body: Body, kind: str, out: Findings) -> None:
    """Every joint (segment, site) of the body listed once in the humanoid's list field; joints are errors."""
    report = out.error if kind == "joint" else out.warning
    list_field = LIST_FIELDS[kind]
    present = {id(p.node): p for p in body.of_kind(kind)}
    listed: Counter[int] = Counter()
    value = body.node.fields.get(list_field)
    entries = nodes_of(value) if value is not None else []
    for node, span in entries:
        if KINDS.get(node.type) is None:
            report(f"the humanoid's {list_field} field lists a {node.type}, which is not a {kind}", span)
        if KINDS.get(node.type) != kind:
            continue  # another H-Anim kind: reported by _check_humanoid_fields
        label = f"'{fields_name(node) or node.def_name}'"
        listed[id(node)] += 1
        if listed[id(node)] == 2:
            report(f"{kind} {label} is listed twice in the humanoid's {list_field} field", span)
        elif id(node) not in present:
            report(f"{kind} {label} is listed in {list_field} but is not part of the humanoid's "
                   f"{body.body_field}", span)
    missing = [p for p in present.values() if not listed[id(p.node)]]
    if missing and not entries:
        count = f"all {len(present)} {kind}s" if len(present) > 1 else f"the {kind}"
        report(f"the humanoid's {list_field} field is empty; it must list {count} of its body",
               body.node.span)
        return
    for part in missing:
        report(f"{kind} '{part.name}' is not listed in the humanoid's {list_field} field", part.span)


def fields_name(node: Node) -> str:
    """The name field as written (the lists are checked before defaults matter)."""
    value = node.fields.get("name")
    return str(value.items[0]) if isinstance(value, Values) and value.items else ""


def _check_rest_pose(body: Body, fields: Fields, out: Findings) -> None:
    """Joints at rest (identity rotation, zero translation, unit scale) and limits of three values."""
    for part in body.of_kind("joint"):
        node = part.node
        wrong = []
        rotation = fields.numbers(node, "rotation")
        if rotation and len(rotation) == 4 and _angle_off(rotation[3]):
            wrong.append("rotation " + _fmt(rotation))
        translation = fields.numbers(node, "translation")
        if translation and any(abs(v) > TOLERANCE for v in translation):
            wrong.append("translation " + _fmt(translation))
        scale = fields.numbers(node, "scale")
        if scale and any(abs(v - 1) > TOLERANCE for v in scale):
            wrong.append("scale " + _fmt(scale))
        if wrong:
            out.error(f"joint '{part.name}' is not in the rest pose: {', '.join(wrong)} (at rest every "
                      "joint has identity rotation, zero translation and unit scale)", node.span)
        for limit in ("llimit", "ulimit"):
            values = fields.numbers(node, limit)
            if values and len(values) != 3:
                plural = "s" if len(values) != 1 else ""
                out.error(f"joint '{part.name}': {limit} has {len(values)} value{plural}; it takes three "
                          "(one per local axis)", node.span)


def _angle_off(angle: float) -> bool:
    turns = abs(angle) / (2 * math.pi)
    return abs(turns - round(turns)) * 2 * math.pi > TOLERANCE


def _fmt(values: list[float]) -> str:
    return " ".join(f"{v:g}" for v in values)


# ---------------------------------------------------------------- the standard hierarchy

def in_flavour(name: str, flavour: str) -> str | None:
    """A standard joint name in the flavour's spelling (2.0 names in a 2.0 humanoid); None if not standard."""
    if flavour == "2.0":
        if name in N.PARENTS_20:
            return name
        return N.MAP_11_TO_20.get(name, name) if name in N.PARENTS_11 else None
    if name in N.PARENTS_11:
        return name
    return N.MAP_20_TO_11.get(name, name) if name in N.PARENTS_20 else None


def expected_parent(name: str, flavour: str) -> str | None:
    """The standard parent of a flavour-spelled joint (other-version-only joints keep their own parent)."""
    own, other = (N.PARENTS_20, N.PARENTS_11) if flavour == "2.0" else (N.PARENTS_11, N.PARENTS_20)
    if name in own:
        return own[name]
    parent = other.get(name)
    return in_flavour(parent, flavour) if parent else None


# The chain is checked in the 2.0 hierarchy whatever the humanoid's flavour: it refines 1.1's
# (each 1.1 parent link is a 2.0 chain through 2.0-only joints such as l_midcarpal_1; a test
# checks it), so a 1.1 humanoid converted from a 2.0 model, carrying those joints, passes as
# its 2.0 original does, and a plain 1.1 humanoid gets the same verdicts as under 1.1's table.
_CHAIN_FLAVOUR = "2.0"


def _check_chain(body: Body, out: Findings) -> None:
    """Each standard joint's nearest standard ancestor is its nearest standard ancestor present."""
    flavour = _CHAIN_FLAVOUR
    joints = [(p, in_flavour(p.name, flavour)) for p in body.of_kind("joint")]
    written = {std: p.name for p, std in reversed(joints) if std}  # flavour spelling -> the file's name
    present = set(written)
    for part, std in joints:
        if std is None:
            continue  # x_ and non-standard joints may sit anywhere
        actual = _standard_ancestor(part, flavour)
        expected = expected_parent(std, flavour)
        while expected is not None and expected not in present:
            expected = expected_parent(expected, flavour)
        if actual == expected:
            continue
        actual, expected = written.get(actual, actual), written.get(expected, expected)
        if expected is None:
            out.error(f"joint '{part.name}' is the root of the standard hierarchy but sits under "
                      f"'{actual}'", part.span)
        elif actual is None:
            out.error(f"joint '{part.name}' is not under '{expected}', its nearest ancestor in the H-Anim "
                      "hierarchy among this humanoid's joints", part.span)
        else:
            out.error(f"joint '{part.name}' hangs under '{actual}', but in the H-Anim hierarchy its nearest "
                      f"ancestor here is '{expected}' (joints may be skipped, not inserted or reordered)",
                      part.span)


def _standard_ancestor(part: Part, flavour: str) -> str | None:
    node = part.parent
    while node is not None:
        if node.kind == "joint":
            std = in_flavour(node.name, flavour)
            if std is not None:
                return std
        node = node.parent
    return None
