"""Nothing in, the H-Anim 1.1 PROTO declarations (Humanoid, Joint, Segment, Site, Displacer) out, as scene-tree Protos.

The interfaces follow the H-Anim 1.1 specification's prototypes: a Joint is
a Transform, a Segment a Group, a Site a Transform, and the Humanoid a
Transform holding its viewpoints and its body. Displacers are data only
(vertex indices and offsets), so their body is an empty Group.
"""

from __future__ import annotations

from step2vrml.avatar.scene import IS, FieldDecl, Node, NodeList, Proto, Values

_VEC0 = (0, 0, 0)
_ROT0 = (0, 0, 1, 0)

# (access, type, name, default scalars or None for MFNode / events)
_JOINT = [
    ("exposedField", "SFVec3f", "center", _VEC0),
    ("exposedField", "MFNode", "children", None),
    ("exposedField", "MFFloat", "llimit", ()),
    ("exposedField", "SFRotation", "limitOrientation", _ROT0),
    ("exposedField", "SFString", "name", ("",)),
    ("exposedField", "SFRotation", "rotation", _ROT0),
    ("exposedField", "SFVec3f", "scale", (1, 1, 1)),
    ("exposedField", "SFRotation", "scaleOrientation", _ROT0),
    ("exposedField", "MFFloat", "stiffness", (0, 0, 0)),
    ("exposedField", "SFVec3f", "translation", _VEC0),
    ("exposedField", "MFFloat", "ulimit", ()),
]
_SEGMENT = [
    ("field", "SFVec3f", "bboxCenter", _VEC0),
    ("field", "SFVec3f", "bboxSize", (-1, -1, -1)),
    ("exposedField", "SFVec3f", "centerOfMass", _VEC0),
    ("exposedField", "MFNode", "children", None),
    ("exposedField", "SFNode", "coord", None),
    ("exposedField", "MFNode", "displacers", None),
    ("exposedField", "SFFloat", "mass", (0,)),
    ("exposedField", "MFFloat", "momentsOfInertia", (0,) * 9),
    ("exposedField", "SFString", "name", ("",)),
    ("eventIn", "MFNode", "addChildren", None),
    ("eventIn", "MFNode", "removeChildren", None),
]
_SITE = [
    ("eventIn", "MFNode", "addChildren", None),
    ("eventIn", "MFNode", "removeChildren", None),
    ("exposedField", "MFNode", "children", None),
    ("exposedField", "SFString", "name", ("",)),
    ("exposedField", "SFVec3f", "center", _VEC0),
    ("exposedField", "SFRotation", "rotation", _ROT0),
    ("exposedField", "SFVec3f", "scale", (1, 1, 1)),
    ("exposedField", "SFRotation", "scaleOrientation", _ROT0),
    ("exposedField", "SFVec3f", "translation", _VEC0),
    ("field", "SFVec3f", "bboxCenter", _VEC0),
    ("field", "SFVec3f", "bboxSize", (-1, -1, -1)),
]
_DISPLACER = [
    ("exposedField", "MFInt32", "coordIndex", ()),
    ("exposedField", "MFVec3f", "displacements", ()),
    ("exposedField", "SFString", "name", ("",)),
]
_HUMANOID = [
    ("field", "SFVec3f", "bboxCenter", _VEC0),
    ("field", "SFVec3f", "bboxSize", (-1, -1, -1)),
    ("exposedField", "SFVec3f", "center", _VEC0),
    ("exposedField", "MFNode", "humanoidBody", None),
    ("exposedField", "MFString", "info", ()),
    ("exposedField", "MFNode", "joints", None),
    ("exposedField", "SFString", "name", ("",)),
    ("exposedField", "SFRotation", "rotation", _ROT0),
    ("exposedField", "SFVec3f", "scale", (1, 1, 1)),
    ("exposedField", "SFRotation", "scaleOrientation", _ROT0),
    ("exposedField", "MFNode", "segments", None),
    ("exposedField", "MFNode", "sites", None),
    ("exposedField", "SFVec3f", "translation", _VEC0),
    ("exposedField", "SFString", "version", ("1.1",)),
    ("exposedField", "MFNode", "viewpoints", None),
]

_EVENTS = {"eventIn", "eventOut"}


def _decls(rows) -> list[FieldDecl]:
    decls = []
    for access, ftype, name, default in rows:
        if access in _EVENTS:
            value = None
        elif ftype == "MFNode":
            value = NodeList([])
        elif ftype == "SFNode":
            value = None
        else:
            value = Values(list(default), bracketed=ftype.startswith("MF"))
        decls.append(FieldDecl(access, ftype, name, value))
    return decls


def _is(*names: str) -> dict:
    return {name: IS(name) for name in names}


_TRANSFORM_FIELDS = ("center", "rotation", "scale", "scaleOrientation", "translation")


def hanim11_protos() -> list[Proto]:
    """The five PROTO declarations, in the order a file declares them."""
    joint = Node("Transform", _is("center", "children", "rotation", "scale", "scaleOrientation", "translation"))
    segment = Node("Group", _is("addChildren", "bboxCenter", "bboxSize", "children", "removeChildren"))
    site = Node("Transform", _is("addChildren", "bboxCenter", "bboxSize", "children", "removeChildren",
                                 *_TRANSFORM_FIELDS))
    humanoid = Node("Transform", {
        **_is("bboxCenter", "bboxSize", *_TRANSFORM_FIELDS),
        "children": NodeList([Node("Group", {"children": IS("viewpoints")}),
                              Node("Group", {"children": IS("humanoidBody")})]),
    })
    return [
        Proto("Humanoid", _decls(_HUMANOID), [humanoid]),
        Proto("Joint", _decls(_JOINT), [joint]),
        Proto("Segment", _decls(_SEGMENT), [segment]),
        Proto("Site", _decls(_SITE), [site]),
        Proto("Displacer", _decls(_DISPLACER), [Node("Group")]),
    ]
