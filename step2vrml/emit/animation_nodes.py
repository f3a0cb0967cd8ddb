"""Animations and the DEF names they drive in; the TimeSensors, interpolators, caption displays and ROUTEs that play them out.

The nodes are encoding-neutral scene-tree nodes (`avatar/scene.py`); the
writers spell them in VRML97, ClassicVRML or XML. Per clip:

- `step2vrml_<clip>_Timer` TimeSensor (cycleInterval = duration). It is
  written idle (`startTime 0 stopTime 1`: the stop time lies in the past, and
  a later startTime makes the stop time ignored), so it starts at phase 0
  when an event sets its startTime, not at whatever phase 1970 gives it;
- one `step2vrml_<clip>_<joint>_Rot` OrientationInterpolator per track ->
  the joint's `set_rotation`; a track on a shared clock (`--clocks shared`,
  `clocking.py`) is driven by its `step2vrml_<clip>_Clock<i>`
  ScalarInterpolator, itself driven by `step2vrml_<clip>_Seconds` (the
  Timer's fraction times the clip's length): a clock's keys are the clip's
  seconds (better to compress than fractions of an arbitrary clip length)
  and its values tau, as are the keys of the tracks it drives (whole numbers
  at the ends of eased moves), to at most CLOCK_DECIMALS (the same rounding
  of a piece's ends on both sides, so a join stays exact); `..._Body_Pos` / `..._Body_Rot` -> the Humanoid
  node (travel and turns in the scene), `..._Root_Pos` -> HumanoidRoot
  (motion within the body's frame);
- per caption a Transform (`..._Caption<i>`) holding a screen-aligned
  Billboard with Text on a plate, its text height shrunk where needed so the
  plate stays inside every viewpoint of the avatar (`caption_fit.py`),
  hidden by scale 0 outside its time window: a PositionInterpolator with step
  keys drives its scale from the clip's Timer, so no Script is needed;
- per world object one marker for the whole file, `step2vrml_object_<name>`:
  a Transform at the object's position holding a Sphere, which the caller
  puts beside the humanoid (object positions are in the frame the body
  travels in). An object whose name contains "ball" (any case: ball,
  red_ball, Football) is an orange sphere of radius 0.11 m (a football);
  any other is a small neutral grey sphere (radius 0.04 m) that marks the
  point without hiding the avatar. The marker starts where the object is
  just after t=0; when some clip moves it (setPosition), every clip that
  has the object drives its translation with a `..._object_<name>_Pos`
  PositionInterpolator, so starting any clip puts the object where that
  clip has it.

One starter per file sets the first clip's startTime: on load, a TimeSensor
that becomes active as the world loads (VRML97: its `cycleTime`; X3D: its
`isActive` through a TimeTrigger, because X3DOM stamps cycleTime with the
cycle's nominal start instead of the load time); on click, a TouchSensor the
caller puts beside the humanoid (`touchTime`). Further clips stay idle until a
page script sets their startTime (the gallery does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..avatar.scene import Node, NodeList, Route
from ..motion.tracks import CLOCK_DECIMALS, Animation, Caption, Clock, PositionTrack, RotationTrack
from .caption_fit import View, fitted_size, plate_extent
from .common import (
    POSITION_DECIMALS, TIME_DECIMALS, EmitOptions, Names, id_part, key_items, number, numbers,
    position_items, prepare_rotation_items, rotation_items, vals,
)

Starter = Literal["cycleTime", "TimeTrigger"]
LOADER_CYCLE = 10**12  # seconds: the load-time starter never begins a second cycle
CAPTION_COLOR = (1, 1, 1)  # white text...
CAPTION_PLATE = (0.0, 0.0, 0.0)  # ...on a dark plate, like TV subtitles: readable on any background
CAPTION_PLATE_TRANSPARENCY = 0.25
BALL_COLOR = (1, 0.45, 0)  # orange
BALL_RADIUS = 0.11  # metres: a football
OBJECT_COLOR = (0.6, 0.6, 0.6)  # neutral grey for any other object
OBJECT_RADIUS = 0.04  # metres


@dataclass
class Targets:
    """The DEF names the animation drives, and where captions go (world coordinates, metres)."""

    joints: dict[str, str]  # joint `name` (track key) -> DEF name of its Joint / HAnimJoint node
    humanoid: str  # DEF name of the node whose translation/rotation move the whole body
    root: str | None  # DEF name of the HumanoidRoot joint; None when the humanoid has none
    caption_position: tuple[float, float, float] = (0.16, 1.75, 0.0)  # beside the head (assemble.py)
    caption_size: float = 0.09  # text height, metres
    views: tuple[View, ...] = ()  # the avatar's viewpoints (world): every caption plate fits inside each
    caption_offset: float = 0.0  # metres to the viewer's right of the anchor where the text starts


@dataclass
class Parts:
    """What `build_parts` makes: nodes to add at the top level, their ROUTEs, the touch sensor."""

    nodes: list[Node] = field(default_factory=list)
    routes: list[Route] = field(default_factory=list)
    touch: Node | None = None  # start-on-click TouchSensor; goes in a Group beside the humanoid
    markers: list[Node] = field(default_factory=list)  # world-object Transforms; go beside the humanoid
    timers: list[str] = field(default_factory=list)  # Timer DEF name per clip, in clip order


def node(type_: str, def_name: str | None = None, **fields) -> Node:
    return Node(type_, dict(fields), def_name=def_name)


def build_parts(animations: list[Animation], targets: Targets, names: Names,
                options: EmitOptions, starter: Starter, cast: dict[str, Targets] | None = None) -> Parts:
    """Nodes and ROUTEs for every clip, plus the starter of the first clip.

    With a cast (avatar/cast.py), `cast` holds each member's Targets and each
    clip's `Animation.cast` its tracks: one Timer drives every member, whose
    interpolators are named `step2vrml_<clip>_<member>_...`; `targets` then
    only places the captions."""
    parts = Parts()
    parts.markers, moving = object_markers(animations, names)
    for animation in animations:
        group, routes, timer = _clip(animation, targets, moving, names, options, cast or {})
        parts.nodes.append(group)
        parts.routes.extend(routes)
        parts.timers.append(timer)
    if parts.timers:
        _starter(parts, names, options, starter)
    return parts


def _clip(animation: Animation, targets: Targets, moving: dict[str, str], names: Names,
          options: EmitOptions, cast: dict[str, Targets]) -> tuple[Node, list[Route], str]:
    prefix = f"step2vrml_{id_part(animation.name)}"
    timer = names.fresh(f"{prefix}_Timer")
    duration = animation.duration
    children: list[Node] = [node(
        "TimeSensor", timer,
        cycleInterval=vals([number(duration, TIME_DECIMALS)]),
        loop=vals([bool(options.loop)]),
        startTime=vals([0]), stopTime=vals([1]),
    )]
    routes: list[Route] = []

    clocks = {}
    if animation.clocks:
        seconds = names.fresh(f"{prefix}_Seconds")
        children.append(node("ScalarInterpolator", seconds, key=vals([0, 1], True),
                             keyValue=vals([0, number(duration, TIME_DECIMALS)], True)))
        routes.append(Route(timer, "fraction_changed", seconds, "set_fraction"))
    for name, clock in animation.clocks.items():
        clocks[name] = names.fresh(f"{prefix}_{id_part(name)}")
        children.append(_clock(clocks[name], clock))
        routes.append(Route(seconds, "value_changed", clocks[name], "set_fraction"))

    def drive(interp: Node, target: str, target_field: str, clock: str | None = None) -> None:
        children.append(interp)
        routes.append(Route(clocks[clock] if clock else timer, "fraction_changed" if clock is None
                            else "value_changed", interp.def_name, "set_fraction"))
        routes.append(Route(interp.def_name, "value_changed", target, target_field))

    if animation.cast:
        for member, tracks in animation.cast.items():
            _drive_humanoid(tracks, cast[member], f"{prefix}_{id_part(member)}", duration, names, drive)
    else:
        _drive_humanoid(animation, targets, prefix, duration, names, drive)
    for name, track in animation.objects.items():
        if name in moving:
            drive(_position(names.fresh(f"{prefix}_object_{id_part(name)}_Pos"), track, duration),
                  moving[name], "set_translation")
    for i, caption in enumerate(animation.captions, 1):
        display, show = _caption(names.fresh(f"{prefix}_Caption{i}"), caption, duration, targets)
        children.append(display)
        drive(show, display.def_name, "set_scale")
    group = node("Group", names.fresh(f"{prefix}_Clip"), children=NodeList(children))
    return group, routes, timer


def _drive_humanoid(animation: Animation, targets: Targets, prefix: str, duration: float, names: Names,
                    drive) -> None:
    """The interpolators of one humanoid's joint and body tracks, handed to `drive(interp, target, field)`."""
    prepare_rotation_items([(track.rotations, track.resolution) for track in animation.tracks.values()])
    for joint, track in animation.tracks.items():
        target = targets.joints.get(joint)
        if target is not None:
            drive(_orientation(names.fresh(f"{prefix}_{id_part(joint)}_Rot"), track, duration),
                  target, "set_rotation", track.clock)
    if animation.translation is not None:
        drive(_position(names.fresh(f"{prefix}_Body_Pos"), animation.translation, duration),
              targets.humanoid, "set_translation")
    if animation.body_rotation is not None:
        drive(_orientation(names.fresh(f"{prefix}_Body_Rot"), animation.body_rotation, duration),
              targets.humanoid, "set_rotation")
    if animation.root_translation is not None and targets.root is not None:
        drive(_position(names.fresh(f"{prefix}_Root_Pos"), animation.root_translation, duration),
              targets.root, "set_translation")


def _clock(def_name: str, clock: Clock) -> Node:
    """The clock's ScalarInterpolator: the clip's seconds in, tau out."""
    return node("ScalarInterpolator", def_name, key=vals(numbers(clock.times, CLOCK_DECIMALS), True),
                keyValue=vals(numbers(clock.values, CLOCK_DECIMALS), True))


def _orientation(def_name: str, track: RotationTrack, duration: float) -> Node:
    """The track's interpolator: keys are clip fractions, or a clock's tau."""
    keys = key_items(track.times, duration) if track.clock is None else numbers(track.times, CLOCK_DECIMALS)
    return node("OrientationInterpolator", def_name,
                key=vals(keys, True),
                keyValue=vals(rotation_items(track.rotations, track.resolution), True))


def _position(def_name: str, track: PositionTrack, duration: float) -> Node:
    return node("PositionInterpolator", def_name,
                key=vals(key_items(track.times, duration), True),
                keyValue=vals(position_items(track.positions), True))


def _caption(def_name: str, caption: Caption, duration: float,
             targets: Targets) -> tuple[Node, Node]:
    """The hidden caption Transform and the step interpolator that shows it in its window."""
    lines = caption.text.splitlines() or [""]
    fitted = fitted_size(targets.caption_position, lines, targets.caption_size, list(targets.views),
                         targets.caption_offset)
    size = number(math.floor(fitted * 1e4) / 1e4, 4)  # rounded down: still inside every frame
    text = node("Text", None,
                string=vals(lines, True),
                fontStyle=node("FontStyle", None, size=vals([size]),
                               justify=vals(["BEGIN", "MIDDLE"], True)))
    look = node("Appearance", None, material=node(
        "Material", None, diffuseColor=vals([0, 0, 0]), emissiveColor=vals(CAPTION_COLOR)))
    shape = node("Shape", None, appearance=look, geometry=text)
    display = _caption_display(def_name, shape, lines, size, targets)
    keys, shown = _window(caption.start / duration, caption.end / duration)
    values = [v for s in shown for v in ((1, 1, 1) if s else (0, 0, 0))]
    show = node("PositionInterpolator", f"{def_name}_Show",
                key=vals(numbers(keys, 5), True), keyValue=vals(values, True))
    return display, show


def _caption_display(def_name: str, text: Node, lines: list[str], size: float, targets: Targets) -> Node:
    """The hidden Transform facing the viewer: the text starting at its origin, a dark plate behind it.

    Players have no text-extent query, so the plate's width is estimated
    from the longest line (caption_fit.CHAR_WIDTH text heights a character).
    The Billboard is screen-aligned (axisOfRotation 0 0 0), so the caption
    reads upright from every viewpoint, the top view too.
    """
    width, height = plate_extent(lines, size)
    plate = node("Shape", None,
                 appearance=node("Appearance", None, material=node(
                     "Material", None, diffuseColor=vals(list(CAPTION_PLATE)),
                     emissiveColor=vals(list(CAPTION_PLATE)),
                     transparency=vals([CAPTION_PLATE_TRANSPARENCY]))),
                 geometry=node("Box", None, size=vals(numbers((width, height, 0.002), 4))))
    behind = node("Transform", None, translation=vals(numbers((width / 2 - size / 2, 0, -0.01), 4)),
                  children=NodeList([plate]))
    beside = node("Transform", None, translation=vals(numbers((targets.caption_offset, 0, 0), 4)),
                  children=NodeList([behind, text]))
    return node("Transform", def_name,
                translation=vals(numbers(targets.caption_position, 4)),
                scale=vals([0, 0, 0]),
                children=NodeList([node("Billboard", None, axisOfRotation=vals([0, 0, 0]),
                                        children=NodeList([beside]))]))


def object_markers(animations: list[Animation], names: Names) -> tuple[list[Node], dict[str, str]]:
    """A marker per world object (first-seen order), and object name -> marker DEF for those some clip moves."""
    first: dict[str, PositionTrack] = {}
    moved: set[str] = set()
    for animation in animations:
        for name, track in animation.objects.items():
            first.setdefault(name, track)
            if not np.allclose(track.positions, track.positions[0], rtol=0, atol=1e-9):
                moved.add(name)
    markers, moving = [], {}
    for name, track in first.items():
        marker = _marker(names.fresh(f"step2vrml_object_{id_part(name)}"), name, _start_position(track))
        markers.append(marker)
        if name in moved:
            moving[name] = marker.def_name
    return markers, moving


def marker_style(name: str) -> tuple[tuple[float, float, float], float]:
    """(diffuse colour, sphere radius in metres) of an object's marker: a ball is orange and football-sized."""
    if "ball" in name.lower():
        return BALL_COLOR, BALL_RADIUS
    return OBJECT_COLOR, OBJECT_RADIUS


def _start_position(track: PositionTrack) -> np.ndarray:
    """Where the object is just after t=0 (a setPosition at t=0 counts), for the marker's resting place."""
    i = max(int(np.searchsorted(track.times, 1e-9, side="right")) - 1, 0)
    return track.positions[i]


def _marker(def_name: str, name: str, position: np.ndarray) -> Node:
    color, radius = marker_style(name)
    look = node("Appearance", None, material=node("Material", None, diffuseColor=vals(color)))
    sphere = node("Sphere", None, radius=vals([number(radius, 4)]))
    return node("Transform", def_name, translation=vals(numbers(position, POSITION_DECIMALS)),
                children=NodeList([node("Shape", None, appearance=look, geometry=sphere)]))


def _window(start: float, end: float) -> tuple[list[float], list[bool]]:
    """Step keys (fractions) and visibility that show a caption from `start` to `end`."""
    start, end = float(np.clip(start, 0, 1)), float(np.clip(end, 0, 1))
    keys, shown = [0.0], [start <= 0]
    if start > 0:
        keys += [start, start]
        shown += [False, True]
    if end < 1:
        keys += [end, end]
        shown += [True, False]
    keys.append(1.0)
    shown.append(end >= 1)
    return keys, shown


def _starter(parts: Parts, names: Names, options: EmitOptions, starter: Starter) -> None:
    first = parts.timers[0]
    if options.start == "click":
        touch = names.fresh("step2vrml_Touch")
        parts.touch = node("TouchSensor", touch)
        parts.routes.insert(0, Route(touch, "touchTime", first, "set_startTime"))
        return
    loader = names.fresh("step2vrml_Loader")
    parts.nodes.append(node("TimeSensor", loader, cycleInterval=vals([LOADER_CYCLE]),
                            loop=vals([True])))
    if starter == "cycleTime":
        parts.routes.insert(0, Route(loader, "cycleTime", first, "set_startTime"))
        return
    trigger = names.fresh("step2vrml_Start")
    parts.nodes.append(node("TimeTrigger", trigger))
    parts.routes[:0] = [Route(loader, "isActive", trigger, "set_boolean"),
                        Route(trigger, "triggerTime", first, "set_startTime")]
