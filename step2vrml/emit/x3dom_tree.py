"""An avatar scene in (any encoding), the same avatar as plain X3D nodes X3DOM can draw and animate out.

X3DOM's npm build has no HAnim component and no PROTO support, so the
humanoid is written the way H-Anim 1.1 itself implements it, with the same
DEF names (which is what the ROUTEs use):

- VRML97 H-Anim 1.1 avatars: every PROTO instance is expanded
  (`avatar/protos.py`), so a Joint becomes the Transform its PROTO body is;
- X3D HAnim avatars: HAnimHumanoid and HAnimJoint become Transforms (center,
  rotation, translation, scale kept), HAnimSegment a Group, HAnimSite a
  Transform. The Humanoid's `joints`/`segments`/`sites` lists only repeat
  nodes of the skeleton and are left out; viewpoints stay.

Not drawable in X3DOM and left out with a warning: an X3D skin (no
skinning), HAnimDisplacer and HAnimMotion, Script nodes (X3DOM runs no
Script), and instances of EXTERNPROTOs; then every node type and field
X3DOM does not know (`x3dom_safe.py`: the page is HTML, so unknown
elements and `on*` attributes would be script).
"""

from __future__ import annotations

from collections import Counter

from ..avatar.protos import expand_protos
from ..avatar.scene import ExternProto, Node, NodeList, Scene
from ..diagnostics import Diagnostic, warning
from ..avatar.fieldtypes import X3D_ACCESS
from .common import Names
from .convert import SKIN_FIELDS, convert, set_access
from .strip import remove_nodes
from .tree import relink
from .x3dom_safe import filter_scene

_TRANSFORM_FIELDS = ("translation", "rotation", "scale", "scaleOrientation", "center",
                     "bboxCenter", "bboxSize", "children")
_GROUP_FIELDS = ("bboxCenter", "bboxSize", "children")
_UNDRAWN = frozenset({"Script", "HAnimDisplacer", "HAnimMotion"})


def to_x3dom(scene: Scene, names: Names, warnings: list[Diagnostic]) -> Scene:
    """`scene` (a private copy) as X3D nodes without HAnim and PROTOs; returns the new scene."""
    lost: Counter = Counter()
    if scene.encoding == "vrml97":
        scene = convert(expand_protos(scene), "x3d", names, warnings)
    else:
        for node in list(scene.nodes()):
            _MAP.get(node.type, _keep)(node, lost)
        scene = expand_protos(scene)
    externs = {st.name for st in scene.statements if isinstance(st, ExternProto)}
    dropped = remove_nodes(scene, lambda n: n.type in _UNDRAWN or n.type in externs)
    dropped.pop("ROUTE", None)
    scene.statements = [st for st in scene.statements if not isinstance(st, ExternProto)]
    _report(warnings, lost, dropped)
    filter_scene(scene, warnings)  # the allow-list: only what X3DOM knows reaches an HTML page
    relink(scene)
    set_access(scene, X3D_ACCESS)
    scene.encoding = "x3d"
    return scene


def _humanoid(node: Node, lost: Counter) -> None:
    parts = []
    for field in ("skeleton", "viewpoints"):
        value = node.fields.get(field)
        if isinstance(value, NodeList):
            parts.extend(value.nodes)
    if any(f in node.fields for f in SKIN_FIELDS):
        lost["skin"] += 1
    node.fields["children"] = NodeList(parts)
    _only(node, "Transform", _TRANSFORM_FIELDS)


def _joint(node: Node, lost: Counter) -> None:
    _only(node, "Transform", _TRANSFORM_FIELDS)


def _segment(node: Node, lost: Counter) -> None:
    _only(node, "Group", _GROUP_FIELDS)


def _keep(node: Node, lost: Counter) -> None:
    """Every other node is drawn by X3DOM as it is."""


def _only(node: Node, new_type: str, keep: tuple[str, ...]) -> None:
    node.type = new_type
    node.fields = {k: v for k, v in node.fields.items() if k in keep}
    node.container_field = None


_MAP = {"HAnimHumanoid": _humanoid, "HAnimJoint": _joint, "HAnimSite": _joint,
        "HAnimSegment": _segment}


def _report(warnings: list[Diagnostic], lost: Counter, dropped: Counter) -> None:
    if lost["skin"]:
        warnings.append(warning(
            "X3DOM has no skinning: the avatar's X3D skin is left out of the page, "
            "only its segment geometry moves"))
    if dropped:
        listed = ", ".join(f"{k} ({v})" if v > 1 else k for k, v in sorted(dropped.items()))
        warnings.append(warning(f"X3DOM cannot play {listed}: left out of the page"))
