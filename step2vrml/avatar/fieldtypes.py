"""Field-type tables: node type and field name in, field type / access type / default containerField out.

The X3D 4.0 tables are generated into `_x3dfields.py` by `tools/gen_fieldtypes.py`
(from the `x3d` package and the X3D XSD). On top of them this module adds what
X3D does not define: the H-Anim 1.1 PROTO nodes (`Humanoid`, `Joint`,
`Segment`, `Site`, `Displacer`, as in MISSION.md section 4 and nancy.wrl) and
the few VRML97 fields X3D renamed (`Collision.collide`, `LOD.level`,
`Switch.choice`). Access types are answered in X3D spelling
(initializeOnly, inputOutput, inputOnly, outputOnly); `VRML97_ACCESS` converts.
"""

from __future__ import annotations

from functools import lru_cache

from ._x3dfields import GROUPING, NODES

ACCESS_NAMES = {"init": "initializeOnly", "io": "inputOutput", "in": "inputOnly", "out": "outputOnly"}

# X3D access type -> VRML97 keyword, and back (both spellings may come in).
VRML97_ACCESS = {
    "initializeOnly": "field", "inputOutput": "exposedField",
    "inputOnly": "eventIn", "outputOnly": "eventOut",
}
X3D_ACCESS = {v: k for k, v in VRML97_ACCESS.items()} | {k: k for k in VRML97_ACCESS}

# Every X3D field type; SF types with their number of scalars (None: variable, e.g. SFImage).
SF_WIDTH: dict[str, int | None] = {
    "SFBool": 1, "SFInt32": 1, "SFFloat": 1, "SFDouble": 1, "SFTime": 1, "SFString": 1,
    "SFVec2f": 2, "SFVec2d": 2, "SFVec3f": 3, "SFVec3d": 3, "SFVec4f": 4, "SFVec4d": 4,
    "SFColor": 3, "SFColorRGBA": 4, "SFRotation": 4, "SFQuaternion": 4,
    "SFMatrix3f": 9, "SFMatrix3d": 9, "SFMatrix4f": 16, "SFMatrix4d": 16,
    "SFImage": None, "SFNode": 1,
}
FIELD_TYPES = frozenset(SF_WIDTH) | frozenset("MF" + t[2:] for t in SF_WIDTH)

_IO, _INIT, _IN = "inputOutput", "initializeOnly", "inputOnly"

# H-Anim 1.1 PROTO interfaces (ISO/IEC 19774 draft 1.1 "Humanoid Animation").
HANIM11: dict[str, dict[str, tuple[str, str]]] = {
    "Humanoid": {
        "bboxCenter": ("SFVec3f", _INIT), "bboxSize": ("SFVec3f", _INIT),
        "center": ("SFVec3f", _IO), "humanoidBody": ("MFNode", _IO), "info": ("MFString", _IO),
        "joints": ("MFNode", _IO), "name": ("SFString", _IO), "rotation": ("SFRotation", _IO),
        "scale": ("SFVec3f", _IO), "scaleOrientation": ("SFRotation", _IO),
        "segments": ("MFNode", _IO), "sites": ("MFNode", _IO), "translation": ("SFVec3f", _IO),
        "version": ("SFString", _IO), "viewpoints": ("MFNode", _IO),
    },
    "Joint": {
        "center": ("SFVec3f", _IO), "children": ("MFNode", _IO), "llimit": ("MFFloat", _IO),
        "limitOrientation": ("SFRotation", _IO), "name": ("SFString", _IO),
        "rotation": ("SFRotation", _IO), "scale": ("SFVec3f", _IO),
        "scaleOrientation": ("SFRotation", _IO), "stiffness": ("MFFloat", _IO),
        "translation": ("SFVec3f", _IO), "ulimit": ("MFFloat", _IO),
        "skinCoordIndex": ("MFInt32", _IO), "skinCoordWeight": ("MFFloat", _IO),
        "displacers": ("MFNode", _IO),
        "addChildren": ("MFNode", _IN), "removeChildren": ("MFNode", _IN),
    },
    "Segment": {
        "bboxCenter": ("SFVec3f", _INIT), "bboxSize": ("SFVec3f", _INIT),
        "centerOfMass": ("SFVec3f", _IO), "children": ("MFNode", _IO), "coord": ("SFNode", _IO),
        "displacers": ("MFNode", _IO), "mass": ("SFFloat", _IO),
        "momentsOfInertia": ("MFFloat", _IO), "name": ("SFString", _IO),
        "addChildren": ("MFNode", _IN), "removeChildren": ("MFNode", _IN),
    },
    "Site": {
        "center": ("SFVec3f", _IO), "children": ("MFNode", _IO), "name": ("SFString", _IO),
        "rotation": ("SFRotation", _IO), "scale": ("SFVec3f", _IO),
        "scaleOrientation": ("SFRotation", _IO), "translation": ("SFVec3f", _IO),
        "addChildren": ("MFNode", _IN), "removeChildren": ("MFNode", _IN),
    },
    "Displacer": {
        "coordIndex": ("MFInt32", _IO), "displacements": ("MFVec3f", _IO),
        "name": ("SFString", _IO), "weight": ("SFFloat", _IO),
    },
}

# VRML97 spellings of fields X3D renamed: (node, VRML97 field) -> (type, access, X3D field).
VRML97_FIELDS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("Collision", "collide"): ("SFBool", _IO, "enabled"),
    ("LOD", "level"): ("MFNode", _IO, "children"),
    ("Switch", "choice"): ("MFNode", _IO, "children"),
}
VRML97_RENAMES = {key: spec[2] for key, spec in VRML97_FIELDS.items()}


@lru_cache(maxsize=None)
def node_fields(node_type: str) -> dict[str, tuple[str, str]]:
    """field name -> (field type, X3D access type) for a known node type; {} when unknown."""
    if node_type in HANIM11:
        return dict(HANIM11[node_type])
    entry = NODES.get(node_type)
    if entry is None:
        return {}
    fields = {}
    for spec in entry[1].split():
        name, ftype, access = spec.split(":")
        fields[name] = (ftype, ACCESS_NAMES[access])
    for (owner, name), (ftype, access, _x3d) in VRML97_FIELDS.items():
        if owner == node_type:
            fields[name] = (ftype, access)
    return fields


def is_known_node(node_type: str) -> bool:
    return node_type in NODES or node_type in HANIM11


def field_type(node_type: str, field: str) -> str | None:
    """'SFVec3f', 'MFNode', ... or None when the node or the field is unknown."""
    spec = node_fields(node_type).get(field)
    return spec[0] if spec else None


def field_access(node_type: str, field: str, *, vrml97: bool = False) -> str | None:
    """X3D access type (or the VRML97 keyword with vrml97=True); None when unknown."""
    spec = node_fields(node_type).get(field)
    if spec is None:
        return None
    return VRML97_ACCESS[spec[1]] if vrml97 else spec[1]


def default_container(node_type: str) -> str:
    """The containerField a node of this type goes into when XML does not say ('children' if unknown)."""
    entry = NODES.get(node_type)
    return entry[0] if entry else "children"


def container_for(parent_type: str | None, child_type: str) -> str:
    """The field a child element lands in without an explicit containerField.

    X3D 4.0 gives metadata nodes the default 'value' (right inside MetadataSet);
    under any other parent that has no 'value' field they are its 'metadata'.
    """
    field = default_container(child_type)
    if field == "value" and child_type.startswith("Metadata") and parent_type is not None:
        parent_fields = node_fields(parent_type)
        if parent_fields and "value" not in parent_fields and "metadata" in parent_fields:
            return "metadata"
    return field


def accepts_statements(node_type: str) -> bool:
    """True when ROUTE / ProtoDeclare / IMPORT / EXPORT may sit inside this node's XML element."""
    return node_type in GROUPING


def is_node_type(ftype: str | None) -> bool:
    return ftype in ("SFNode", "MFNode")


def is_multiple(ftype: str | None) -> bool:
    return ftype is not None and ftype.startswith("MF")


def single_type(ftype: str) -> str:
    """'MFVec3f' -> 'SFVec3f' (an SF type is returned as is)."""
    return "SF" + ftype[2:] if ftype.startswith("MF") else ftype


def x3d_field_name(node_type: str, field: str) -> str:
    """The X3D name of a field written with its VRML97 name (`Switch.choice` -> `children`)."""
    return VRML97_RENAMES.get((node_type, field), field)
