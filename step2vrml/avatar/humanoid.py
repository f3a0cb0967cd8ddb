"""A scene tree in, the H-Anim humanoids in it out (`find_humanoids`): joints, segments, sites, viewpoints, rest geometry.

Both flavours are read the same way: H-Anim 1.1 PROTO instances (`Humanoid`,
`Joint`, `Segment`, `Site`, `Displacer`, recognised by type name) and X3D HAnim
2.0 nodes (`HAnimHumanoid`, `HAnimJoint`, ...). Joints come in document
(depth-first) order of the humanoid's skeleton (`skeleton` in 2.0,
`humanoidBody` in 1.1), following USE references once; a joint's parent is the
nearest enclosing joint in the tree, never guessed from names. Joints, segments
and sites that only the `joints` / `segments` / `sites` lists reach are added
after the tree, as roots.

Coordinates are the humanoid's own (its own transform left out), at rest: a
joint's center is its `center` carried through the transforms of the nodes
above it (Joint, Site and Transform nodes), which is just `center` in a
conforming file where joints have identity transforms at rest; a site's
position is its origin the same way (its `translation` in a conforming file,
since 1.1 and 2.0 sites inside segments inside joints are then in humanoid
coordinates).

Rest geometry, per joint: `rest_direction` (unit) and `segment_length` run
from its center to a target. The target is the one child joint's center; with
several children, the spine/neck child when there is one (HumanoidRoot -> vl5,
vt1 -> vc7, an LOA-1 vl5 -> skullbase), for a wrist the middle finger's knuckle
(l_middle1 = l_metacarpophalangeal_3, else l_middle0 / l_midcarpal_3), else
its segment's end-effector site when it has one (skullbase with face joints ->
skull_tip / 2.0 skull_vertex), else the midpoint of the children (sacroiliac ->
between the hips). A joint with no child joint uses its segment's `_tip` site
(or skull_vertex, or a site named after its segment, the 2.0 habit) that has an
explicit translation. A target nearer than MIN_SEGMENT (5 mm: the 2.0 corpus
puts the hips level with the sacroiliac) or none at all leaves both None.
"""

from __future__ import annotations

import numpy as np

from .model import Displacer, Humanoid, Joint, Segment, Site, Viewpoint
from .names import ALIASES, FALLBACKS, MAP_11_TO_20, MAP_20_TO_11
from .scene import Node, NodeList, Scene, Use, Values

HUMANOID_TYPES = {"Humanoid": "1.1", "HAnimHumanoid": "2.0"}
JOINT_TYPES = {"Joint", "HAnimJoint"}
SEGMENT_TYPES = {"Segment", "HAnimSegment"}
SITE_TYPES = {"Site", "HAnimSite"}
DISPLACER_TYPES = {"Displacer", "HAnimDisplacer"}
TRANSFORM_TYPES = {"Transform"} | JOINT_TYPES | SITE_TYPES
BODY_FIELDS = ("skeleton", "humanoidBody")
SPINE = tuple([f"vl{i}" for i in range(5, 0, -1)] + [f"vt{i}" for i in range(12, 0, -1)]
              + [f"vc{i}" for i in range(7, 0, -1)] + ["skullbase"])
WRIST_TARGETS = ("middle1", "middle0", "midcarpal_3")
# End-effector sites the 2.0 feature-point list names without "_tip", by segment.
TIP_SITES = {"skull": ("skull_tip", "skull_vertex")}
MIN_SEGMENT = 0.005  # metres: a target nearer than this gives no usable direction


def find_humanoids(scene: Scene) -> list[Humanoid]:
    """Every Humanoid / HAnimHumanoid in the scene graph, in document order (several in a HumanoidGroup too)."""
    protos = scene.protos()
    return [_Extractor(node, _decl_default(protos.get(node.type), "version")).humanoid()
            for node in scene.nodes() if node.type in HUMANOID_TYPES]


def _decl_default(proto, field: str) -> str:
    """The default a PROTO / ProtoDeclare gives an SFString field ("" without one).

    A 1.1 file converted to X3D by castle's tovrmlx3d keeps `PROTO Humanoid` as a
    ProtoDeclare whose `version` field defaults to "1.1", and instances that omit it.
    """
    for decl in getattr(proto, "interface", ()):
        if decl.name == field and isinstance(decl.default, Values) and decl.default.items:
            return str(decl.default.items[0])
    return ""


# ------------------------------------------------------------------ field access


def _values(node: Node, name: str) -> list | None:
    value = node.fields.get(name)
    return value.items if isinstance(value, Values) else None


def _string(node: Node, name: str, default: str = "") -> str:
    items = _values(node, name)
    return str(items[0]) if items else default


def _floats(node: Node, name: str, default: tuple[float, ...]) -> tuple[float, ...]:
    """The field as floats when it has exactly len(default) numbers, else `default`."""
    items = _values(node, name)
    if items is None or len(items) != len(default):
        return default
    try:
        return tuple(float(v) for v in items)
    except (TypeError, ValueError):
        return default


def _triple_or_none(node: Node, name: str) -> tuple[float, float, float] | None:
    items = _values(node, name)
    if not items or len(items) != 3:
        return None
    return _floats(node, name, (0.0, 0.0, 0.0))


def _nodes(value) -> list[Node | Use]:
    if isinstance(value, (Node, Use)):
        return [value]
    if isinstance(value, NodeList):
        return list(value.nodes)
    return []


def _resolve(item: Node | Use) -> Node | None:
    return item.node if isinstance(item, Use) else item


# ------------------------------------------------------------------ transforms


def rotation_matrix(axis_angle: tuple[float, ...]) -> np.ndarray:
    """3x3 matrix of a VRML rotation (x, y, z, angle in radians); a zero axis is no rotation."""
    axis = np.asarray(axis_angle[:3], dtype=float)
    norm = np.linalg.norm(axis)
    if norm < 1e-12 or axis_angle[3] == 0:
        return np.eye(3)
    x, y, z = axis / norm
    c, s = np.cos(axis_angle[3]), np.sin(axis_angle[3])
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def local_matrix(node: Node) -> np.ndarray:
    """4x4 matrix of a Transform-like node: T * C * R * SR * S * -SR * -C (identity for other nodes)."""
    m = np.eye(4)
    if node.type not in TRANSFORM_TYPES:
        return m
    t = np.array(_floats(node, "translation", (0.0, 0.0, 0.0)))
    c = np.array(_floats(node, "center", (0.0, 0.0, 0.0)))
    r = rotation_matrix(_floats(node, "rotation", (0.0, 0.0, 1.0, 0.0)))
    sr = rotation_matrix(_floats(node, "scaleOrientation", (0.0, 0.0, 1.0, 0.0)))
    s = np.diag(_floats(node, "scale", (1.0, 1.0, 1.0)))
    m[:3, :3] = r @ sr @ s @ sr.T
    m[:3, 3] = t + c - m[:3, :3] @ c
    return m


def _apply(matrix: np.ndarray, point) -> np.ndarray:
    return matrix[:3, :3] @ np.asarray(point, dtype=float) + matrix[:3, 3]


# ------------------------------------------------------------------ extraction


class _Extractor:
    """Walks one humanoid node; collects joints, segments, sites and displacers."""

    def __init__(self, node: Node, default_version: str = ""):
        self.node = node
        self.default_version = default_version  # the humanoid PROTO's default, for instances without one
        self.joints: dict[str, Joint] = {}
        self.segments: dict[str, Segment] = {}
        self.sites: dict[str, Site] = {}
        self.displacers: list[Displacer] = []
        self.explicit_sites: set[str] = set()  # sites whose translation the file gives
        self.seen: set[int] = set()

    def humanoid(self) -> Humanoid:
        node = self.node
        for field in BODY_FIELDS:
            for item in _nodes(node.fields.get(field)):
                self.walk(item, np.eye(4), None, None)
        for field in ("joints", "segments", "sites"):
            for item in _nodes(node.fields.get(field)):
                self.walk(item, np.eye(4), None, None)
        h = Humanoid(
            name=_string(node, "name"), version=_string(node, "version", self.default_version), info=self.info(),
            def_name=node.def_name, joints=self.joints, segments=self.segments, sites=self.sites,
            viewpoints=self.viewpoints(), displacers=self.displacers,
            translation=_floats(node, "translation", (0.0, 0.0, 0.0)),
            rotation=_floats(node, "rotation", (0.0, 0.0, 1.0, 0.0)),
            scale=_floats(node, "scale", (1.0, 1.0, 1.0)),
            flavour=HUMANOID_TYPES[node.type], span=node.span, node=node,
        )
        derive_rest_geometry(h, self.explicit_sites)
        h.lookup = build_lookup(h)
        return h

    def walk(self, item: Node | Use, world: np.ndarray, joint: str | None, segment: str | None) -> None:
        node = _resolve(item)
        if node is None or id(node) in self.seen:
            return
        self.seen.add(id(node))
        handler = self.HANDLERS.get(node.type)
        if handler is not None:
            joint, segment = handler(self, node, world, joint, segment)
        matrix = world @ local_matrix(node)
        for child in node.child_nodes():
            self.walk(child, matrix, joint, segment)

    def joint(self, node: Node, world, parent: str | None, segment):
        name = _string(node, "name") or _strip_prefix(node.def_name) or f"joint{len(self.joints) + 1}"
        if name in self.joints:  # a repeated name: its children hang on the first joint of that name
            return name, None
        center = _apply(world @ local_matrix(node), _floats(node, "center", (0.0, 0.0, 0.0)))
        self.joints[name] = Joint(
            name=name, canonical=MAP_20_TO_11.get(name, name), def_name=node.def_name, center=center,
            parent=parent, llimit=_triple_or_none(node, "llimit"), ulimit=_triple_or_none(node, "ulimit"),
            limit_orientation=_floats(node, "limitOrientation", (0.0, 0.0, 1.0, 0.0)),
            stiffness=_floats(node, "stiffness", (0.0, 0.0, 0.0)), span=node.span, node=node,
        )
        if parent is not None:
            self.joints[parent].children.append(name)
        return name, None

    def segment(self, node: Node, world, joint: str | None, segment):
        name = _string(node, "name") or _strip_prefix(node.def_name) or f"segment{len(self.segments) + 1}"
        self.segments.setdefault(name, Segment(name, node.def_name, joint, span=node.span, node=node))
        return joint, name

    def site(self, node: Node, world, joint: str | None, segment: str | None):
        name = _string(node, "name") or _strip_prefix(node.def_name) or f"site{len(self.sites) + 1}"
        position = _apply(world @ local_matrix(node), (0.0, 0.0, 0.0))
        self.sites.setdefault(name, Site(name, node.def_name, position, segment, joint, span=node.span, node=node))
        if "translation" in node.fields:
            self.explicit_sites.add(name)
        return joint, segment

    def displacer(self, node: Node, world, joint, segment: str | None):
        name = _string(node, "name") or _strip_prefix(node.def_name) or f"displacer{len(self.displacers) + 1}"
        self.displacers.append(Displacer(name, node.def_name, segment, span=node.span, node=node))
        return joint, segment

    HANDLERS = (dict.fromkeys(JOINT_TYPES, joint) | dict.fromkeys(SEGMENT_TYPES, segment)
                | dict.fromkeys(SITE_TYPES, site) | dict.fromkeys(DISPLACER_TYPES, displacer))

    def info(self) -> dict[str, str]:
        """`info` tag=value strings; 2.0 files may carry them as a MetadataSet 'HAnimHumanoid.info'."""
        info: dict[str, str] = {}
        value = self.node.fields.get("metadata")
        meta = _resolve(value) if isinstance(value, (Node, Use)) else None
        if meta is not None and meta.type == "MetadataSet" and _string(meta, "name") == "HAnimHumanoid.info":
            for entry in map(_resolve, _nodes(meta.fields.get("value"))):
                if entry is not None and entry.type == "MetadataString":
                    info[_string(entry, "name")] = _string(entry, "value")
        for text in _values(self.node, "info") or []:
            tag, sep, value = str(text).partition("=")
            info[tag.strip()] = value.strip() if sep else ""
        return info

    def viewpoints(self) -> list[Viewpoint]:
        """The `viewpoints` list: Viewpoint nodes, or (2.0) Sites holding Viewpoints."""
        found: list[Viewpoint] = []
        for item in _nodes(self.node.fields.get("viewpoints")):
            node = _resolve(item)
            if node is None:
                continue
            if node.type == "Viewpoint":
                found.append(_viewpoint(node, np.eye(4)))
            elif node.type in SITE_TYPES:
                matrix = local_matrix(node)
                for child in map(_resolve, node.child_nodes()):
                    if child is not None and child.type == "Viewpoint":
                        found.append(_viewpoint(child, matrix))
        return found


def _viewpoint(node: Node, world: np.ndarray) -> Viewpoint:
    position = _apply(world, _floats(node, "position", (0.0, 0.0, 10.0)))
    return Viewpoint(_string(node, "description"), node.def_name, position,
                     _floats(node, "orientation", (0.0, 0.0, 1.0, 0.0)), span=node.span, node=node)


def _strip_prefix(def_name: str | None) -> str | None:
    if not def_name:
        return None
    return def_name[len("hanim_"):] if def_name.startswith("hanim_") else def_name


# ------------------------------------------------------------------ rest geometry and names


def derive_rest_geometry(h: Humanoid, explicit_sites: set[str] | None = None) -> None:
    """Fill each joint's rest_direction and segment_length (see the module docstring for the rules)."""
    by_canonical = {j.canonical: j for j in h.joints.values()}
    for joint in h.joints.values():
        target = _target(h, joint, by_canonical, explicit_sites)
        if target is None:
            continue
        offset = target - joint.center
        length = float(np.linalg.norm(offset))
        if length >= MIN_SEGMENT:
            joint.rest_direction = offset / length
            joint.segment_length = length


def _target(h: Humanoid, joint: Joint, by_canonical: dict[str, Joint], explicit: set[str] | None):
    children = [h.joints[c] for c in joint.children]
    if len(children) == 1:
        return children[0].center
    spine = [c for c in children if c.canonical in SPINE]
    if spine:
        return spine[0].center
    if joint.canonical in ("l_wrist", "r_wrist"):
        side = joint.canonical[0]
        for suffix in WRIST_TARGETS:
            found = by_canonical.get(f"{side}_{suffix}")
            if found is not None:
                return found.center
    site = _tip_site(h, joint, explicit)
    if site is not None:
        return site.position
    return np.mean([c.center for c in children], axis=0) if children else None


def _tip_site(h: Humanoid, joint: Joint, explicit: set[str] | None) -> Site | None:
    """The end-effector site of a joint's segment: `*_tip`, or a site named like the segment (2.0)."""
    segments = {s.name for s in h.segments.values() if s.joint == joint.name}
    candidates = [s for s in h.sites.values() if s.joint == joint.name
                  and (explicit is None or s.name in explicit)]
    tips = {t for seg in segments for t in TIP_SITES.get(seg, ())}
    for site in candidates:
        if site.name.endswith("_tip") or site.name in tips:
            return site
    for site in candidates:
        if site.name in segments:
            return site
    return None


def build_lookup(h: Humanoid) -> dict[str, str]:
    """name -> file name for every way a script may name a joint: file, 1.1, 2.0 names and aliases."""
    lookup: dict[str, str] = {}
    for joint in h.joints.values():
        lookup[joint.name] = joint.name
    canonical = {}
    for joint in h.joints.values():
        canonical.setdefault(joint.canonical, joint.name)
    for name, file_name in canonical.items():
        lookup.setdefault(name, file_name)
        if name in MAP_11_TO_20:
            lookup.setdefault(MAP_11_TO_20[name], file_name)
    for alias, target in ALIASES.items():
        chain = FALLBACKS.get(alias, (target,))
        present = next((canonical[t] for t in chain if t in canonical), None)
        if present is not None:
            lookup.setdefault(alias, present)
    return lookup
