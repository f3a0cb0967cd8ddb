"""A scene in one encoding in, the same avatar in another out: H-Anim 1.1 PROTO instances <-> X3D HAnim nodes.

`convert(scene, target, names, warnings)` works in place on a copy the
caller made and returns it. Same family (VRML97 -> VRML97, X3D XML <-> X3D
ClassicVRML) changes only the header: the nodes are copied as they are.

VRML97 -> X3D (XML or ClassicVRML): Humanoid/Joint/Segment/Site/Displacer
instances of the file's H-Anim PROTOs become HAnimHumanoid/HAnimJoint/...
(humanoidBody -> skeleton, version "2.0") and those PROTO declarations go.
Joint names are kept: the X3D 4.0 schema types HAnimJoint.name as an NMTOKEN,
not as the 2.0 name list, so 1.1 names validate (and DEF names, which the
ROUTEs use, never change). X3D's HAnimHumanoid takes only HAnimSite nodes as
viewpoints, so each 1.1 Viewpoint is wrapped in an HAnimSite named
`<viewpoint>_view`; an HAnimJoint takes only joints and segments as children,
so anything else a 1.1 Joint holds directly is moved into an added segment
`x_<joint>_parts`. VRML97 field names X3D renamed (LOD.level, Switch.choice,
Collision.collide) are renamed, access types spelled the X3D way.

X3D -> VRML97: the reverse, with the standard H-Anim 1.1 PROTOs prepended
(`hanim11.py`). VRML97 has no skinning, so an X3D skin (skin, skinCoord,
skinNormal, binding coordinates, per-joint skin weights) is dropped with a
warning, as are HAnimMotion and the nodes and fields VRML97 lacks (decision:
drop and warn rather than keep them, because a VRML97 browser rejects a file
with an unknown node, even though X_ITE would tolerate it). IMPORT/EXPORT
statements go the same way; META entries become a WorldInfo when the scene
has none.
"""

from __future__ import annotations

from collections import Counter
from typing import Literal

from ..avatar.fieldtypes import VRML97_ACCESS, VRML97_RENAMES, X3D_ACCESS
from ..avatar.scene import (
    ExternProto, FieldDecl, Import, Node, NodeList, Proto, Scene, Use, Values,
)
from ..diagnostics import Diagnostic, warning
from .adopt import adopt_inlined_parts
from .common import Names, id_part
from .hanim11 import HANIM11_NAMES, hanim11_protos, proto_fields
from .strip import remove_nodes
from .vrml97_nodes import VRML97_NODES, X3D_TO_VRML97_FIELD

Target = Literal["vrml97", "x3d", "x3dv"]

TO_X3D = {"Humanoid": "HAnimHumanoid", "Joint": "HAnimJoint", "Segment": "HAnimSegment",
          "Site": "HAnimSite", "Displacer": "HAnimDisplacer"}
TO_VRML97 = {v: k for k, v in TO_X3D.items()}
SKIN_FIELDS = frozenset({"skin", "skinCoord", "skinNormal", "skinBindingCoords",
                         "skinBindingNormals", "skinCoordIndex", "skinCoordWeight"})
_X3D_HEADER = "#X3D V4.0 utf8"
_VRML_HEADER = "#VRML V2.0 utf8"


def convert(scene: Scene, target: Target, names: Names, warnings: list[Diagnostic]) -> Scene:
    """`scene` (already a private copy) rewritten for `target`; notes what was lost in `warnings`."""
    source = "vrml97" if scene.encoding == "vrml97" else "x3d"
    adopt_inlined_parts(scene, names)  # in every target: Inline-held segments become the joint's own
    if target == "vrml97":
        if source == "x3d":
            to_vrml97(scene, warnings, names)
    elif source == "vrml97":
        to_x3d(scene, names)
    _header(scene, target)
    return scene


def _header(scene: Scene, target: Target) -> None:
    scene.encoding = target
    if target == "vrml97":
        scene.header, scene.version, scene.profile, scene.components = _VRML_HEADER, None, None, []
        return
    scene.header = _X3D_HEADER if target == "x3dv" else ""
    scene.version = "4.0"
    scene.profile = scene.profile or "Immersive"
    if not any(name == "HAnim" for name, _ in scene.components):
        scene.components.append(("HAnim", 1))


def all_nodes(scene: Scene):
    """Scene-graph nodes, then the nodes of PROTO bodies (field renames apply to both)."""
    yield from scene.nodes()
    for st in scene.statements:
        if isinstance(st, Proto):
            for item in st.body:
                if isinstance(item, Node):
                    yield from item.walk()


def hanim_proto_names(scene: Scene) -> set[str]:
    """The H-Anim 1.1 node names this VRML97 scene declares as PROTOs (or EXTERNPROTOs)."""
    return set(HANIM11_NAMES) & set(scene.protos())


# ---------------------------------------------------------------- VRML97 -> X3D

def to_x3d(scene: Scene, names: Names) -> None:
    hanim = hanim_proto_names(scene)
    for node in list(all_nodes(scene)):
        for (owner, old), new in VRML97_RENAMES.items():
            if node.type == owner and old in node.fields:
                _rename_field(node, old, new)
        if node.type in hanim:
            _HANIM_TO_X3D[node.type](node, names)
            node.type = TO_X3D[node.type]
    scene.statements = [st for st in scene.statements
                        if not (isinstance(st, (Proto, ExternProto)) and st.name in hanim)]
    set_access(scene, X3D_ACCESS)


def _humanoid_to_x3d(node: Node, names: Names) -> None:
    _rename_field(node, "humanoidBody", "skeleton")
    node.fields["version"] = Values(["2.0"])
    if isinstance(node.fields.get("name"), Values):
        node.fields["name"] = Values([id_part(str(_first(node.fields["name"], "humanoid")))])
    views = node.fields.get("viewpoints")
    if isinstance(views, NodeList):
        # the sites share the humanoid's DEF prefix: `anna_` for a cast member's anna_Humanoid (avatar/cast.py)
        own = node.def_name or ""
        prefix = own[:-len("Humanoid")] if own.endswith("_Humanoid") and own != "hanim_Humanoid" else "hanim_"
        views.nodes = [_as_view_site(v, names, prefix) for v in views.nodes]


def _as_view_site(view: Node | Use, names: Names, prefix: str = "hanim_") -> Node | Use:
    """A 1.1 viewpoint (a Viewpoint node) wrapped in the HAnimSite X3D wants there."""
    target = view.node if isinstance(view, Use) else view
    if target is not None and target.type in ("Site", "HAnimSite"):
        return view
    label = (view.name if isinstance(view, Use) else view.def_name) or _first(
        target.fields.get("description") if target is not None else None, "view")
    site = id_part(str(label))
    site = site if site.endswith("_view") else f"{site}_view"
    return Node("HAnimSite", {"name": Values([site]), "children": NodeList([view])},
                def_name=names.fresh(f"{prefix}{site}"))


def _joint_to_x3d(node: Node, names: Names) -> None:
    children = node.fields.get("children")
    if not isinstance(children, NodeList):
        return
    keep, stray = [], []
    for child in children.nodes:
        kind = (child.node.type if isinstance(child, Use) and child.node else
                getattr(child, "type", None))
        (keep if kind in ("Joint", "Segment", "HAnimJoint", "HAnimSegment") else stray).append(child)
    if stray:
        joint = id_part(str(_first(node.fields.get("name"), "joint")))
        keep.append(Node("HAnimSegment", {"name": Values([f"x_{joint}_parts"]),
                                          "children": NodeList(stray)}))
        children.nodes = keep


def _leave(node: Node, names: Names) -> None:
    """Segment, Site and Displacer have the same fields in both node sets."""


_HANIM_TO_X3D = {"Humanoid": _humanoid_to_x3d, "Joint": _joint_to_x3d,
                 "Segment": _leave, "Site": _leave, "Displacer": _leave}


# ---------------------------------------------------------------- X3D -> VRML97

def to_vrml97(scene: Scene, warnings: list[Diagnostic], names: Names | None = None) -> None:
    names = names or Names.of(scene)
    used = {c.name for n in scene.nodes() for c in n.child_nodes() if isinstance(c, Use)}
    used |= {name for r in scene.routes() for name in (r.from_node, r.to_node)}
    for node in scene.nodes():
        if node.type == "HAnimHumanoid" and isinstance(node.fields.get("viewpoints"), NodeList):
            views = node.fields["viewpoints"]
            views.nodes = [_as_viewpoint(v, names, used) for v in views.nodes]
    lost_fields: Counter = Counter()
    skin: Counter = Counter()
    user_protos = set(scene.protos())
    dropped = remove_nodes(scene, lambda n: _lacks(n, user_protos))
    dropped.pop("ROUTE", None)  # ROUTEs that named a dropped node go with it
    for node in list(all_nodes(scene)):
        node.container_field = None
        if node.type in TO_VRML97:
            _hanim_to_vrml97(node, skin)
        elif node.type in VRML97_NODES:
            _vrml97_fields(node, lost_fields)
    imports = [st for st in scene.statements if isinstance(st, Import) and st.keyword != "UNIT"]
    scene.statements = [st for st in scene.statements if st not in imports]
    set_access(scene, VRML97_ACCESS)
    used = {n.type for n in scene.nodes()} & set(HANIM11_NAMES)
    _meta_to_worldinfo(scene)
    scene.statements[:0] = hanim11_protos(used)
    _report(warnings, dropped, lost_fields, skin, imports)


_IDENTITY = {"translation": [0, 0, 0], "scale": [1, 1, 1]}


def _as_viewpoint(entry: Node | Use, names: Names, used: set[str]) -> Node | Use:
    """A 2.0 viewpoint site (an HAnimSite holding one Viewpoint) as the Viewpoint 1.1 lists there.

    The reverse of `_as_view_site`. A site that moves its Viewpoint (a translation,
    rotation or scale of its own) stays a site: the validator then says so.
    """
    site = entry.node if isinstance(entry, Use) else entry
    if site is None or site.type != "HAnimSite":
        return entry
    kids = site.fields.get("children")
    views = [k for k in kids.nodes if getattr(k.node if isinstance(k, Use) else k, "type", None) == "Viewpoint"] \
        if isinstance(kids, NodeList) else []
    if len(views) != 1 or not all(_is_identity(site, f) for f in ("translation", "rotation", "scale")):
        return entry
    view = views[0]
    if isinstance(entry, Node) and len(kids.nodes) == 1 and site.def_name not in used:
        return view  # the site lived in the list only: its Viewpoint takes its place
    target = view.node if isinstance(view, Use) else view
    if not target.def_name:
        target.def_name = names.fresh(f"{site.def_name or 'hanim_view'}_viewpoint")
    return Use(target.def_name, node=target)


def _is_identity(node: Node, field: str) -> bool:
    value = node.fields.get(field)
    if not isinstance(value, Values):
        return value is None
    numbers = [float(v) for v in value.items]
    if field == "rotation":
        return len(numbers) == 4 and numbers[3] == 0
    return numbers == _IDENTITY[field]


def _lacks(node: Node, user_protos: set[str]) -> bool:
    return not (node.type in VRML97_NODES or node.type in user_protos or node.type in TO_VRML97)


def _hanim_to_vrml97(node: Node, skin: Counter) -> None:
    kind = TO_VRML97[node.type]
    if kind == "Humanoid":
        _rename_field(node, "skeleton", "humanoidBody")
        node.fields["version"] = Values(["1.1"])
    allowed = proto_fields()[kind]
    for name in list(node.fields):
        if name not in allowed or name in SKIN_FIELDS:
            if name in SKIN_FIELDS:
                skin[name] += 1
            del node.fields[name]
    node.type = kind


def _vrml97_fields(node: Node, lost: Counter) -> None:
    for (owner, x3d), vrml in X3D_TO_VRML97_FIELD.items():
        if node.type == owner and x3d in node.fields:
            _rename_field(node, x3d, vrml)
    allowed = VRML97_NODES[node.type]
    for name in list(node.fields):
        if name not in allowed:
            lost[f"{node.type}.{name}"] += 1
            del node.fields[name]


def _meta_to_worldinfo(scene: Scene) -> None:
    if not scene.meta or any(n.type == "WorldInfo" for n in scene.nodes()):
        return
    title = next((v for k, v in scene.meta if k == "title"), None)
    fields = {"info": Values([f"{k}={v}" for k, v in scene.meta if k != "title"], True)}
    if title:
        fields = {"title": Values([title]), **fields}
    scene.statements.insert(0, Node("WorldInfo", fields))
    scene.meta = []


def _report(warnings: list[Diagnostic], dropped: Counter, lost: Counter, skin: Counter,
            imports: list) -> None:
    if skin:
        warnings.append(warning(
            "the avatar has an X3D skin (skinned mesh); VRML97 H-Anim 1.1 has no skinning, so the "
            "skin was left out and only the segment geometry moves"))
    if dropped:
        listed = ", ".join(f"{k} ({v})" if v > 1 else k for k, v in sorted(dropped.items()))
        warnings.append(warning(f"VRML97 has no {listed}: left out of the VRML97 file"))
    if lost:
        listed = ", ".join(sorted(lost))
        warnings.append(warning(f"X3D-only fields left out of the VRML97 file: {listed}"))
    if imports:
        warnings.append(warning(f"{len(imports)} IMPORT/EXPORT statement(s) have no VRML97 form: left out"))


# ---------------------------------------------------------------- shared

def _rename_field(node: Node, old: str, new: str) -> None:
    """Rename a field where it stands, so the field order (and the output) stays stable."""
    if old not in node.fields:
        return
    node.fields = {(new if k == old else k): v for k, v in node.fields.items()}


def _first(value, default):
    if isinstance(value, Values) and value.items:
        return value.items[0]
    return default


def set_access(scene: Scene, table: dict[str, str]) -> None:
    """Spell every interface declaration's access type with `table` (VRML97 <-> X3D keywords)."""
    decls: list[FieldDecl] = []
    for st in scene.statements:
        if isinstance(st, (Proto, ExternProto)):
            decls += st.interface
    for node in all_nodes(scene):
        decls += node.interface
    for decl in decls:
        decl.access = table.get(decl.access, decl.access)
