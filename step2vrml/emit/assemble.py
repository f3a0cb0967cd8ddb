"""An avatar scene, its humanoid and the evaluated clips in; the output scene for one encoding (avatar + animation) out.

The steps, the same for every encoding:
1. copy the avatar scene (`tree.clone_scene`, remembering which copy is whose,
   so the humanoid model's node references lead to the copies): the caller's
   scene and humanoid are never changed, and one loaded avatar serves many
   compiles (the gallery);
2. give every driven joint, the humanoid and (when offset) the root joint a DEF
   name if it has none (`hanim_<name>`, numbered on a collision), since
   ROUTEs need one; DEF names the avatar has are used as they are (2.0 files,
   other prefixes);
3. strip the avatar's own animation when asked (`strip.py`);
4. convert to the target's node set (`convert.py`, `x3dom_tree.py`);
5. add the clips' nodes and ROUTEs (`animation_nodes.py`), and, to start on
   click, put a TouchSensor beside the humanoid in a new Group;
6. put the world objects' markers right after the humanoid (or that Group)
   in the list it stands in, so they share the frame the body travels in
   (object positions are given in it); where the humanoid is not in a plain
   list of children, humanoid and markers go in a new Group instead.

A Humanoid PROTO without translation/rotation fields (not the standard one)
cannot carry body travel: the humanoid is then wrapped in a Transform
(`step2vrml_Body`) that does.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..avatar.model import Humanoid
from ..avatar.scene import Node, NodeList, Scene
from ..diagnostics import Diagnostic, fail, warning
from ..motion.tracks import Animation
from .animation_nodes import Targets, build_parts
from .common import EmitOptions, Names, id_part
from .convert import convert
from .strip import strip_animation
from .tree import Memo, clone, clone_scene, find_def, insert_after, replace

Target = Literal["vrml97", "x3d", "x3dv", "x3dom"]


def assemble(scene: Scene, humanoid: Humanoid, animations: list[Animation], options: EmitOptions,
             target: Target, warnings: list[Diagnostic]) -> Scene:
    """The finished output scene; what the target cannot hold is reported in `warnings`."""
    if not animations:
        raise fail("nothing to compile: no clip was given")
    _check_clip_names(animations)
    memo: Memo = {}
    scene = clone_scene(scene, memo)
    names = Names.of(scene)
    targets, humanoid_def, wrap = _targets(scene, _Mine(memo), humanoid, animations, names, options, warnings)
    if options.strip_animation:
        strip_animation(scene)
    if target == "x3dom":
        from .x3dom_tree import to_x3dom  # noqa: PLC0415 - lazy: only pages need it (and its PROTO expander)

        scene = to_x3dom(scene, names, warnings)
    else:
        scene = convert(scene, target, names, warnings)
    starter = "cycleTime" if target == "vrml97" else "TimeTrigger"
    parts = build_parts(animations, targets, names, options, starter)
    body = find_def(scene, humanoid_def)
    if parts.touch is not None or wrap is not None:
        body = _wrap(scene, body, parts.touch, wrap)
    if parts.markers:
        _beside(scene, body, parts.markers)
    scene.statements.extend(parts.nodes)
    scene.statements.extend(parts.routes)
    return scene


def _check_clip_names(animations: list[Animation]) -> None:
    seen: set[str] = set()
    for animation in animations:
        if animation.name in seen:
            raise fail(f"two clips are named '{animation.name}': clip names must differ")
        seen.add(animation.name)


class _Mine:
    """The private copy of a node of the caller's avatar (the humanoid model points into the caller's scene).

    A node the scene does not reach (a model built by hand) is copied on
    first use, as a deep copy of scene and humanoid together would have.
    """

    def __init__(self, memo: Memo) -> None:
        self.memo = memo

    def __call__(self, node: Node | None) -> Node | None:
        return clone(node, self.memo)


def _targets(scene: Scene, mine: _Mine, humanoid: Humanoid, animations: list[Animation], names: Names,
             options: EmitOptions, warnings: list[Diagnostic]) -> tuple[Targets, str, str | None]:
    """What the ROUTEs drive, the humanoid's DEF name, and the DEF of a Transform to add around it (or None).

    `humanoid` is the caller's model, read only; the nodes given DEF names are
    their private copies (`mine`).
    """
    interfaces = {name: {d.name for d in p.interface} for name, p in scene.protos().items()}

    def has(node: Node, field: str) -> bool:
        fields = interfaces.get(node.type)
        return fields is None or field in fields  # built-in nodes (Transform, HAnim*) have it

    joints: dict[str, str] = {}
    for name in _driven(animations):
        joint = humanoid.joints.get(name)
        if joint is None or joint.node is None:
            warnings.append(warning(f"the avatar has no joint '{name}': its track is left out"))
        elif not has(joint.node, "rotation"):
            warnings.append(warning(f"joint '{name}' ({joint.node.type}) has no rotation field to "
                                    "drive: its track is left out", joint.span))
        else:
            joints[name] = _ensure_def(mine(joint.node), f"hanim_{name}", names)
    if humanoid.node is None:
        raise fail("the avatar's humanoid has no node to animate")
    humanoid_def = _ensure_def(mine(humanoid.node), f"hanim_{humanoid.name or 'Humanoid'}", names)
    wrap = None
    moves = any(a.translation is not None or a.body_rotation is not None for a in animations)
    if moves and not (has(humanoid.node, "translation") and has(humanoid.node, "rotation")):
        wrap = names.fresh("step2vrml_Body")
    root = _root_target(humanoid, mine, animations, names, has, warnings)
    position, size = _caption_place(humanoid, options)
    return Targets(joints, wrap or humanoid_def, root, position, size), humanoid_def, wrap


def _driven(animations: list[Animation]) -> list[str]:
    """Every joint some clip drives, in first-seen order (deterministic output)."""
    seen: dict[str, None] = {}
    for animation in animations:
        seen.update(dict.fromkeys(animation.tracks))
    return list(seen)


def _root_target(humanoid: Humanoid, mine: _Mine, animations: list[Animation], names: Names, has,
                 warnings: list[Diagnostic]) -> str | None:
    if not any(a.root_translation is not None for a in animations):
        return None
    root = humanoid.root
    if root is None or root.node is None or not has(root.node, "translation"):
        warnings.append(warning("the avatar's root joint cannot be translated: "
                                "the HumanoidRoot offsets are left out"))
        return None
    return _ensure_def(mine(root.node), f"hanim_{root.name}", names)


def _ensure_def(node: Node, wanted: str, names: Names) -> str:
    if not node.def_name:
        node.def_name = names.fresh(id_part(wanted))
    return node.def_name


def _caption_place(humanoid: Humanoid, options: EmitOptions) -> tuple[tuple[float, float, float], float]:
    """Beside the top of the head, on the viewer's right in the front views (the humanoid's +X).

    That spot is inside both the full-body Front_view and the head-to-waist
    signing framing (Best_view) of a standard avatar, and clear of the
    signing space in front of the chest; the text starts there and runs
    outward (justify BEGIN), so it never covers the face.
    """
    points = [j.center for j in humanoid.joints.values()] + [s.position for s in humanoid.sites.values()]
    top = max((float(p[1]) for p in points), default=1.75)
    height = max(top, 0.5)
    local = np.array([0.09 * height, top, 0.0])
    world = np.asarray(humanoid.translation, float) + np.asarray(humanoid.scale, float) * local
    size = options.caption_size or 0.045 * height * float(np.mean(humanoid.scale))
    return tuple(float(v) for v in world), size


_NO_BODY = "cannot find the humanoid node in the output scene to attach the animation to"


def _wrap(scene: Scene, body: Node | None, touch: Node | None, wrap: str | None) -> Node:
    """The humanoid put in a new Group (with the TouchSensor) or Transform (`wrap`); returns that holder."""
    if body is None:
        raise fail(_NO_BODY)
    children = ([touch] if touch is not None else []) + [body]
    holder = (Node("Transform", {"children": NodeList(children)}, def_name=wrap)
              if wrap is not None else Node("Group", {"children": NodeList(children)}))
    if not replace(scene, body, holder):
        raise fail(_NO_BODY)
    return holder


def _beside(scene: Scene, body: Node | None, markers: list[Node]) -> None:
    if body is None:
        raise fail(_NO_BODY)
    if not insert_after(scene, body, markers) and \
            not replace(scene, body, Node("Group", {"children": NodeList([body, *markers])})):
        raise fail(_NO_BODY)
