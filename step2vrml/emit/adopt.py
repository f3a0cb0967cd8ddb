"""An avatar scene (a private copy) in, the same scene with the H-Anim parts its Inlines brought in made first-class out.

`resolve_inlines` replaces an Inline by a Group of the inlined file's nodes,
with that file's own PROTO declarations inside the Group. A modeller who
keeps each segment in its own file (`Joint { children Inline { url
"skull.wrl" } }`, skull.wrl holding `Segment { name "skull" ... }`) thereby
gets a segment inside a Group, without a DEF, and missing from the humanoid's
`segments` list: H-Anim requires none of that of the input (the Inline is
opaque there) but the written file, with the Inline spliced in, would break
all three rules. So, before any format conversion:

- a Group that only wraps an inlined file's nodes (no DEF, no fields but
  children and the bounding box, no declarations but the H-Anim PROTOs the
  main file declares too) and holds H-Anim parts is replaced, in its joint's
  children, by the nodes it holds;
- each joint, segment or site without a DEF gets `hanim_<name>` (or the first
  free variant) and is appended to the humanoid's joints / segments / sites.
"""

from __future__ import annotations

from ..avatar.scene import ExternProto, Node, NodeList, Proto, Scene, Use, Values
from .common import Names, id_part

_LISTS = {"Joint": "joints", "Segment": "segments", "Site": "sites",
          "HAnimJoint": "joints", "HAnimSegment": "segments", "HAnimSite": "sites"}
_JOINTS = ("Joint", "HAnimJoint")
_BOX = {"children", "bboxCenter", "bboxSize"}


def adopt_inlined_parts(scene: Scene, names: Names) -> None:
    """Splice inlined H-Anim parts into their joints and give DEF-less parts a DEF and a list entry."""
    declared = set(scene.protos())
    for humanoid in [n for n in scene.nodes() if n.type in ("Humanoid", "HAnimHumanoid")]:
        for node in list(humanoid.walk()):
            if node.type in _JOINTS:
                _splice(node, declared)
        _name_and_list(humanoid, names)


def _splice(joint: Node, declared: set[str]) -> None:
    children = joint.fields.get("children")
    if not isinstance(children, NodeList):
        return
    out: list = []
    for child in children.nodes:
        inner = _inlined_parts(child, declared) if type(child) is Node else None
        out.extend(inner if inner is not None else [child])
    children.nodes = out


def _inlined_parts(group: Node, declared: set[str]) -> list | None:
    """The nodes a spliceable Group holds, or None when it must stay."""
    if group.type != "Group" or group.def_name or not set(group.fields) <= _BOX:
        return None
    held = group.fields.get("children")
    if not isinstance(held, NodeList) or not any(
            type(n) is Node and n.type in _LISTS for n in held.nodes):
        return None
    for st in group.inner:  # the inlined file's declarations: only copies of the main file's H-Anim PROTOs go
        if not (isinstance(st, (Proto, ExternProto)) and st.name in _LISTS and st.name in declared):
            return None
    return list(held.nodes)


def _name_and_list(humanoid: Node, names: Names) -> None:
    for node in list(humanoid.walk()):
        field = _LISTS.get(node.type)
        if field is None or node.def_name:
            continue
        name = node.fields.get("name")
        label = str(name.items[0]) if isinstance(name, Values) and name.items else field[:-1]
        node.def_name = names.fresh(f"hanim_{id_part(label)}")
        listed = humanoid.fields.get(field)
        if not isinstance(listed, NodeList):
            listed = humanoid.fields[field] = NodeList([])
        listed.nodes.append(Use(node.def_name, node=node))
