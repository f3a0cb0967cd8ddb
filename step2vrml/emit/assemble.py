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
3. move the humanoid's viewpoints out into the world and add a floor and
   a path view (`world.py`); strip the avatar's own animation when asked
   (`strip.py`);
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

A cast (`avatar/cast.py`: several humanoids, each under its own DEF prefix)
comes as a `Cast` instead of one Humanoid, and each clip's tracks per member
(`Animation.cast`): step 2 runs for every member, the captions are subtitles
in front of the cast, and the start-on-click TouchSensor and the object markers go beside
the first member (the members stand side by side in the world frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from ..avatar.model import Humanoid
from ..avatar.scene import Node, NodeList, Scene, Values
from ..diagnostics import Diagnostic, fail, warning
from ..motion import quat
from ..motion.tracks import Animation
from .animation_nodes import Targets, build_parts
from .caption_fit import DEFAULT_FOV, View
from .common import EmitOptions, Names, id_part
from .convert import convert
from .strip import strip_animation
from .world import add_world
from .tree import Memo, clone, clone_scene, find_def, insert_after, replace

if TYPE_CHECKING:  # a cast's module (and its TOML) is imported only when a cast comes
    from ..avatar.cast import Cast

Target = Literal["vrml97", "x3d", "x3dv", "x3dom"]


def assemble(scene: Scene, humanoid: Humanoid | Cast, animations: list[Animation], options: EmitOptions,
             target: Target, warnings: list[Diagnostic]) -> Scene:
    """The finished output scene; what the target cannot hold is reported in `warnings`."""
    prepared = prepare(scene, humanoid, animations, options, target, warnings)
    return finish(prepared, animations, options, target)


@dataclass
class Prepared:
    """Steps 1-4 done: the converted copy of the avatar with its world, and what the clips' nodes will drive."""

    scene: Scene  # the private copy, converted for the target; no clip nodes yet
    names: Names  # every DEF name in use so far
    targets: Targets
    humanoid_def: str
    wrap: str | None  # DEF of the Transform to put around the humanoid, or None
    cast: dict[str, Targets] | None
    world: list[Node]  # world.py's nodes, as they stand in `scene`
    names_at_start: frozenset[str]  # the avatar's own DEF names
    names_before_convert: frozenset[str]
    warnings_before_convert: int  # len(warnings) when the conversion began


def prepare(scene: Scene, humanoid: Humanoid | Cast, animations: list[Animation], options: EmitOptions,
            target: Target, warnings: list[Diagnostic]) -> Prepared:
    """Steps 1-4 on a private copy of `scene`."""
    if not animations:
        raise fail("nothing to compile: no clip was given")
    _check_clip_names(animations)
    memo: Memo = {}
    scene = clone_scene(scene, memo)
    names = Names.of(scene)
    at_start = frozenset(names.taken)
    cast, world = None, []
    if not isinstance(humanoid, Humanoid):  # a Cast
        targets, cast, humanoid_def, wrap = _cast_targets(scene, _Mine(memo), humanoid, animations, names,
                                                          options, warnings)
    else:
        targets, humanoid_def, wrap = _targets(scene, _Mine(memo), humanoid, animations, names, options, warnings)
        world = add_world(scene, _Mine(memo)(humanoid.node), humanoid, animations, options, names)
    if options.strip_animation:
        strip_animation(scene)
    before, converted_from = frozenset(names.taken), len(warnings)
    if target == "x3dom":
        from .x3dom_tree import to_x3dom  # noqa: PLC0415 - lazy: only pages need it (and its PROTO expander)

        scene = to_x3dom(scene, names, warnings)
    else:
        scene = convert(scene, target, names, warnings)
    return Prepared(scene, names, targets, humanoid_def, wrap, cast, world, at_start, before, converted_from)


def finish(prepared: Prepared, animations: list[Animation], options: EmitOptions, target: Target,
           place_body=None) -> Scene:
    """Steps 5-6: the clips' nodes and ROUTEs added to the prepared scene, the humanoid wrapped and its markers beside it.

    `place_body(scene, parts, wrap)` does the wrapping and the markers instead
    (emit/avatar_text.py, whose humanoid is text already)."""
    scene = prepared.scene
    starter = "cycleTime" if target == "vrml97" else "TimeTrigger"
    parts = build_parts(animations, prepared.targets, prepared.names, options, starter, prepared.cast)
    if place_body is not None:
        place_body(scene, parts, prepared.wrap)
    else:
        body = find_def(scene, prepared.humanoid_def)
        if parts.touch is not None or prepared.wrap is not None:
            body = _wrap(scene, body, parts.touch, prepared.wrap)
        if parts.markers:
            _beside(scene, body, parts.markers)
    scene.statements.extend(parts.nodes)
    scene.statements.extend(parts.routes)
    if options.info:  # metadata that is not for the viewer's eyes (the captions hold only the words)
        fields = {"info": Values(list(options.info), True)}
        if options.title:
            fields = {"title": Values([options.title]), **fields}
        scene.statements.insert(0, Node("WorldInfo", fields))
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
    has = _field_test(scene)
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
    wrap = names.fresh("step2vrml_Body") if needs_wrap(scene, humanoid, animations, has) else None
    root = _root_target(humanoid, mine, animations, names, has, warnings)
    position, size, offset = _caption_place(humanoid, options)
    return (Targets(joints, wrap or humanoid_def, root, position, size, _views(humanoid), offset),
            humanoid_def, wrap)


def _field_test(scene: Scene):
    """has(node, field): whether the node's type (a PROTO of the scene, or a built-in node) has that field."""
    interfaces = {name: {d.name for d in p.interface} for name, p in scene.protos().items()}

    def has(node: Node, field: str) -> bool:
        fields = interfaces.get(node.type)
        return fields is None or field in fields  # built-in nodes (Transform, HAnim*) have it
    return has


def needs_wrap(scene: Scene, humanoid: Humanoid, animations: list[Animation], has=None) -> bool:
    """Whether the clips move the body of a Humanoid whose PROTO has no translation/rotation to move it by."""
    has = has or _field_test(scene)
    moves = any(a.translation is not None or a.body_rotation is not None for a in animations)
    return moves and not (has(humanoid.node, "translation") and has(humanoid.node, "rotation"))


def _views(humanoid: Humanoid) -> tuple[View, ...]:
    """The humanoid's viewpoints in world coordinates (its translation and scale, as _caption_place)."""
    out = []
    for vp in humanoid.viewpoints:
        position = np.asarray(humanoid.translation, float) + np.asarray(humanoid.scale, float) * vp.position
        fov = vp.node.fields.get("fieldOfView") if vp.node is not None else None
        try:
            angle = float(fov.floats()[0]) if fov is not None else DEFAULT_FOV
        except (AttributeError, IndexError, TypeError, ValueError):
            angle = DEFAULT_FOV
        if not 0 < angle < math.pi:
            angle = DEFAULT_FOV
        out.append(View(position, quat.from_axis_angle(vp.orientation[:3], vp.orientation[3]), angle))
    return tuple(out)


def _cast_targets(scene: Scene, mine: _Mine, cast: Cast, animations: list[Animation], names: Names,
                  options: EmitOptions, warnings: list[Diagnostic]):
    """(caption Targets, member -> Targets, first member's DEF, None): `_targets` for every member of a cast."""
    members: dict[str, Targets] = {}
    first = None
    for name, humanoid in cast.members.items():
        clips = []
        for animation in animations:
            if name not in animation.cast:
                raise fail(f"clip '{animation.name}' has no tracks for humanoid '{name}': "
                           "evaluate it on the whole cast")
            clips.append(animation.cast[name])
        targets, humanoid_def, wrap = _targets(scene, mine, humanoid, clips, names, options, warnings)
        if wrap is not None:
            raise fail(f"the humanoid '{name}' cannot be moved: its Humanoid has no translation/rotation fields")
        members[name] = targets
        first = first or humanoid_def
    position, size = _cast_caption_place(cast, options)
    return Targets({}, members[next(iter(members))].humanoid, None, position, size), members, first, None


def _cast_caption_place(cast: Cast, options: EmitOptions) -> tuple[tuple[float, float, float], float]:
    """Subtitles of a cast: low (hip height), in front of the members' hands, from left of their middle,
    half the size of one humanoid's captions so a line fits across the cast's view (avatar/cast.py
    frames the members from the hips up), leaving faces and signing space clear."""
    places = [_caption_place(h, options) for h in cast.members.values()]
    size = options.caption_size or 0.5 * max(size for _, size, _ in places)
    xs = [float(h.translation[0]) for h in cast.members.values()]
    top = max(p[1] for p, _, _ in places)
    front = max(float(h.translation[2]) for h in cast.members.values())
    middle = (max(xs) + min(xs)) / 2
    return (middle - 0.5 * (max(xs) - min(xs)), 0.54 * top, front + 0.55), size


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


def _caption_place(humanoid: Humanoid, options: EmitOptions) -> tuple[tuple[float, float, float], float, float]:
    """(anchor, text height, offset): the caption starts `offset` metres to the viewer's right of the
    head's axis at eye level, in the screen-aligned Billboard's own frame, so from every viewpoint
    (the side view too) it stands beside the face, never over it.

    That spot is inside both the full-body Front_view and the head-to-waist
    signing framing (Best_view) of a standard avatar, and clear of the
    signing space in front of the chest; the text starts there and runs
    outward (justify BEGIN), so it never covers the face.
    """
    points = [j.center for j in humanoid.joints.values()] + [s.position for s in humanoid.sites.values()]
    top = max((float(p[1]) for p in points), default=1.75)
    height = max(top, 0.5)
    local = np.array([0.0, top - 0.08 * height, 0.0])  # the head's axis at eye level: the full-body views' frame
    # top is about the head's top, too near it from the side (the plate's upper edge left the Side_view)
    world = np.asarray(humanoid.translation, float) + np.asarray(humanoid.scale, float) * local
    scale = float(np.mean(humanoid.scale))
    size = options.caption_size or 0.045 * height * scale
    return tuple(float(v) for v in world), size, 0.09 * height * scale


_NO_BODY = "cannot find the humanoid node in the output scene to attach the animation to"


def _wrap(scene: Scene, body: Node | None, touch: Node | None, wrap: str | None) -> Node:
    """The humanoid put in a new Group (with the TouchSensor) or Transform (`wrap`); returns that holder."""
    if body is None:
        raise fail(_NO_BODY)
    holder = body_holder(body, touch, wrap)
    if not replace(scene, body, holder):
        raise fail(_NO_BODY)
    return holder


def body_holder(body, touch: Node | None, wrap: str | None) -> Node:
    """The Group (with the TouchSensor) or Transform (`wrap`) that holds the humanoid."""
    children = ([touch] if touch is not None else []) + [body]
    return (Node("Transform", {"children": NodeList(children)}, def_name=wrap)
            if wrap is not None else Node("Group", {"children": NodeList(children)}))


def _beside(scene: Scene, body: Node | None, markers: list[Node]) -> None:
    if body is None:
        raise fail(_NO_BODY)
    if not insert_after(scene, body, markers) and \
            not replace(scene, body, Node("Group", {"children": NodeList([body, *markers])})):
        raise fail(_NO_BODY)
