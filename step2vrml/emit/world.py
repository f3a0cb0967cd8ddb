"""The output scene (a private copy), its humanoid and the clips in; the world around the humanoid added to it out: world-fixed viewpoints, a floor and an overview of the path.

- Viewpoints: an H-Anim humanoid carries its viewpoints in its `viewpoints`
  field, inside its own transform, so they travel with the body and a walk
  looks like walking on the spot. They move out into a Transform at the top
  of the scene holding the humanoid's rest transform (translation, rotation,
  scale as the file gives them): each keeps its position for the humanoid
  standing at its start, and none moves with the body. Their nodes (DEF
  names, descriptions) are kept, so pages and scripts bind them as before.
- Path view: when a clip moves the body more than PATH_VIEW_MIN_M, a
  `Path_view` viewpoint fixed in the world frames the whole path from the
  humanoid's left, a little ahead and above; it comes first among the
  viewpoints (their sibling, so a page can still start at another), so
  players bind it at load. It does not follow the body: no view does.
- Floor: unless `EmitOptions.floor` is off, a thin neutral Box with a 0.5 m
  grid of lines just above it, at the avatar's sole height (its feet's
  lowest point at rest, `avatar.extent.sole_height`), covering the body's
  path and the world objects with a margin.
The nodes are plain VRML97/X3D grouping, Shape and Viewpoint nodes; the
converters and X3DOM take them as they are.
"""

from __future__ import annotations

import math

import numpy as np

from ..avatar.extent import sole_height
from ..avatar.model import Humanoid
from ..avatar.scene import Node, NodeList, Proto, Scene, Values
from ..motion import quat
from ..motion.tracks import Animation
from .common import EmitOptions, Names, numbers

FLOOR_MARGIN_M = 1.5  # beyond the path and the objects on every side
FLOOR_THICKNESS_M = 0.02
GRID_STEP_M = 0.5
GRID_LIFT_M = 0.002  # the grid lines sit this far above the floor's top, so they are never hidden in it
FLOOR_COLOR = (0.6, 0.6, 0.57)
GRID_COLOR = (0.36, 0.36, 0.34)
PATH_VIEW_MIN_M = 1.0
FIELD_OF_VIEW = 0.785398  # VRML's default; the path view is fitted to it
DECIMALS = 4


def _vals(items, bracketed: bool = False) -> Values:
    return Values(list(items), bracketed)


def add_world(scene: Scene, humanoid_node: Node, humanoid: Humanoid, animations: list[Animation],
              options: EmitOptions, names: Names) -> list[Node]:
    """Put the world's nodes at the head of the scene (after its PROTO declarations); returns them."""
    world = world_nodes(_take_viewpoints(humanoid_node), humanoid, animations, options, names)
    at = next((i for i, st in enumerate(scene.statements) if isinstance(st, Node)), len(scene.statements))
    at = max([i + 1 for i, st in enumerate(scene.statements[:at]) if isinstance(st, Proto)], default=at)
    scene.statements[at:at] = world
    return world


def world_nodes(views: list, humanoid: Humanoid, animations: list[Animation], options: EmitOptions,
                names: Names) -> list[Node]:
    """The viewpoints' holder (with the path view first when the body travels) and the floor, each when there is one."""
    world: list[Node] = []
    path = _path(humanoid, animations)
    views = list(views)
    if _travels(path):
        views.insert(0, _path_view(humanoid, path, names))  # first: bound at load; beside the others (pages)
    if views:
        world.append(_holder(humanoid, views, names))
    if options.floor:
        world.append(_floor(humanoid, path, animations, names))
    return world


def has_path_view(humanoid: Humanoid, animations: list[Animation]) -> bool:
    """Whether the world gets a path view: some clip moves the body more than PATH_VIEW_MIN_M."""
    return _travels(_path(humanoid, animations))


def _travels(path: np.ndarray) -> bool:
    return float(np.max(np.linalg.norm(path[:, [0, 2]] - path[0, [0, 2]], axis=1))) > PATH_VIEW_MIN_M


def _path(humanoid: Humanoid, animations: list[Animation]) -> np.ndarray:
    """(n, 3) every place the body's origin is keyed at, the rest position first."""
    points = [np.asarray(humanoid.translation, float).reshape(1, 3)]
    points += [a.translation.positions for a in animations if a.translation is not None]
    return np.vstack(points)


def _take_viewpoints(humanoid_node: Node) -> list:
    views = humanoid_node.fields.get("viewpoints")
    if not isinstance(views, NodeList) or not views.nodes:
        return []
    taken = list(views.nodes)
    humanoid_node.fields["viewpoints"] = NodeList([])
    return taken


def _holder(humanoid: Humanoid, views: list, names: Names) -> Node:
    fields = {"translation": _vals(numbers(humanoid.translation, DECIMALS)),
              "rotation": _vals(numbers(humanoid.rotation, DECIMALS)),
              "scale": _vals(numbers(humanoid.scale, DECIMALS)),
              "children": NodeList(views)}
    return Node("Transform", fields, def_name=names.fresh("step2vrml_Viewpoints"))


def _shape(geometry: Node, color: tuple[float, float, float], emissive: bool = False) -> Node:
    # A headlight grazes a floor seen from eye height: half the colour is emitted so the floor never goes black.
    glow = color if emissive else tuple(0.5 * c for c in color)
    fields = {"emissiveColor": _vals(numbers(glow, 3))} if emissive else {
        "diffuseColor": _vals(numbers(color, 3)), "emissiveColor": _vals(numbers(glow, 3))}
    material = Node("Material", fields)
    return Node("Shape", {"appearance": Node("Appearance", {"material": material}), "geometry": geometry})


def _floor(humanoid: Humanoid, path: np.ndarray, animations: list[Animation], names: Names) -> Node:
    scale = float(np.mean(humanoid.scale))
    y = float(humanoid.translation[1]) + scale * sole_height(humanoid)
    xz = [path[:, [0, 2]]] + [t.positions[:, [0, 2]] for a in animations for t in a.objects.values()]
    xz = np.vstack(xz)
    low = np.floor((xz.min(axis=0) - FLOOR_MARGIN_M) / GRID_STEP_M) * GRID_STEP_M
    high = np.ceil((xz.max(axis=0) + FLOOR_MARGIN_M) / GRID_STEP_M) * GRID_STEP_M
    center, size = (low + high) / 2.0, high - low
    box = Node("Box", {"size": _vals(numbers([size[0], FLOOR_THICKNESS_M, size[1]], DECIMALS))})
    slab = Node("Transform", {"translation": _vals(numbers([center[0], y - FLOOR_THICKNESS_M / 2, center[1]],
                                                             DECIMALS)),
                              "children": NodeList([_shape(box, FLOOR_COLOR)])})
    return Node("Group", {"children": NodeList([slab, _shape(_grid(low, high, y + GRID_LIFT_M), GRID_COLOR, True)])},
                def_name=names.fresh("step2vrml_Floor"))


def _grid(low: np.ndarray, high: np.ndarray, y: float) -> Node:
    points, index = [], []
    xs = np.arange(low[0], high[0] + 1e-9, GRID_STEP_M)
    zs = np.arange(low[1], high[1] + 1e-9, GRID_STEP_M)
    for x in xs:
        index += [len(points), len(points) + 1, -1]
        points += [(x, y, low[1]), (x, y, high[1])]
    for z in zs:
        index += [len(points), len(points) + 1, -1]
        points += [(low[0], y, z), (high[0], y, z)]
    coord = Node("Coordinate", {"point": _vals(numbers(np.ravel(points), DECIMALS), True)})
    return Node("IndexedLineSet", {"coord": coord, "coordIndex": _vals(index, True)})


def _path_view(humanoid: Humanoid, path: np.ndarray, names: Names) -> Node:
    """A viewpoint seeing the whole path from the humanoid's left (at its start), a little ahead and above."""
    top = max([float(j.center[1]) for j in humanoid.joints.values()], default=1.75) * float(np.mean(humanoid.scale))
    start = path[0]
    far = path[int(np.argmax(np.linalg.norm(path[:, [0, 2]] - start[[0, 2]], axis=1)))]
    travel = np.array([far[0] - start[0], 0.0, far[2] - start[2]])
    length = float(np.linalg.norm(travel))
    ahead = travel / length
    left = np.array([ahead[2], 0.0, -ahead[0]])  # the walker's left when it faces along `ahead`
    middle = (start + far) / 2.0
    target = np.array([middle[0], float(start[1]) + 0.5 * top, middle[2]])
    span = max(length + 1.5, 1.2 * top)
    distance = span / (2.0 * math.tan(FIELD_OF_VIEW / 2.0)) / 1.4
    eye = target + distance * (0.87 * left + 0.5 * ahead) + np.array([0.0, 0.25 * top, 0.0])
    look = target - eye
    yaw = math.atan2(-look[0], -look[2])
    pitch = math.atan2(look[1], math.hypot(look[0], look[2]))
    q = quat.mul(quat.from_axis_angle((0.0, 1.0, 0.0), yaw), quat.from_axis_angle((1.0, 0.0, 0.0), pitch))
    # expressed in the holder's frame (the humanoid's rest transform), where it stands beside the others
    inverse = quat.conj(_rotation(humanoid))
    eye = quat.rotate(inverse, eye - np.asarray(humanoid.translation, float)) / float(np.mean(humanoid.scale))
    axis, angle = quat.to_axis_angle(quat.mul(inverse, q))
    return Node("Viewpoint", {"position": _vals(numbers(eye, DECIMALS)),
                              "orientation": _vals(numbers([*axis, angle], DECIMALS)),
                              "description": _vals(["Path_view"])},
                def_name=names.fresh("step2vrml_Path_view"))


def _rotation(humanoid: Humanoid) -> np.ndarray:
    r = humanoid.rotation
    return quat.from_axis_angle(r[:3], r[3]) if np.linalg.norm(r[:3]) > 0 else quat.identity()
