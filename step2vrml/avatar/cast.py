"""Named avatars and their places in; one scene holding every humanoid (each under its own DEF prefix, placed and faced) and the humanoids' models out.

A *cast* is several humanoids in one scene, the original STEP engine's
agents. Decisions written down here for the whole pipeline:

- Each member has a name, how scripts address it (`turn(anna, r_elbow, up,
  fast)`): a STEP atom, `[a-z][A-Za-z0-9_]*`, unique in the cast.
- DEF names: H-Anim requires unique DEF names when a scene holds several
  humanoids, each humanoid's joints, segments and sites sharing one prefix
  that is not another humanoid's. A member's prefix is `<name>_`: every DEF
  inside its humanoid node loses the avatar's `hanim_` (when it has it) and
  gains `anna_` (`hanim_l_elbow` -> `anna_l_elbow`, `hanim_Humanoid` ->
  `anna_Humanoid`, `app_skin` -> `anna_app_skin`), USEs follow, and the
  humanoid's `name` field becomes the member's name (what `step2vrml
  validate` expects of a humanoid whose DEFs share `<name>_`). Viewpoint
  descriptions inside the humanoid become `<name>_<description>`.
- Placement: `position` (metres, world) and `facing` are folded into the
  Humanoid node's own translation and rotation, the H-Anim way of placing
  a humanoid, so body travel and getPosition stay in world coordinates and
  world objects keep one frame. `facing` is degrees about +Y (0: the
  humanoid's front toward +Z, the viewer of the front views; 90: toward +X),
  a horizontal direction word (front, back, left, right, left_front...:
  world axes as in STEP, left = +X), or another member's name (face them).
- The scene around the humanoids (WorldInfo, NavigationInfo, Background,
  PROTO declarations) is the first member's avatar's; every member's
  humanoid stands where that avatar's humanoid stood, in cast order. The
  members' avatars must share one encoding (all VRML-style or all X3D XML).
  A `Cast_view` Viewpoint (`step2vrml_Cast_view`) framing every member's
  upper body comes first, so players bind it at load.
- An avatar named by several members is read once (`load` is called once
  per distinct avatar) and its humanoid copied per member.
- Scene file (`--scene FILE`, TOML): one `[[humanoid]]` table per member
  with `name`, `avatar` (a shipped name, or a file relative to the scene
  file), `position = [x, y, z]` (default the origin) and `facing` (default
  0). Without a scene file, `-a NAME=AVATAR` members stand in a row along X,
  ROW_SPACING_M apart, centred on the origin, all facing front.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..diagnostics import SOURCES, Span, did_you_mean, fail
from .humanoid import HUMANOID_TYPES, find_humanoids, rotation_matrix
from .model import Humanoid
from .scene import Node, NodeList, Scene, Use, Values

NAME_RE = re.compile(r"^[a-z][A-Za-z0-9_]*$")
MAX_CAST = 16  # humanoids in one scene: more is a mistake (and a slow page)
MAX_DISTANCE_M = 1000.0  # a member farther from the origin than this is a typo
ROW_SPACING_M = 1.0
KEYS = ("name", "avatar", "position", "facing")
_HORIZONTAL = {"front": (0.0, 1.0), "back": (0.0, -1.0), "left": (1.0, 0.0), "right": (-1.0, 0.0)}  # (x, z)
CAST_VIEW_DEF = "step2vrml_Cast_view"
CAST_VIEW = "Cast_view"


@dataclass
class Place:
    """One member of a cast: its name, its avatar and where it stands."""

    name: str  # how scripts address it, [a-z][A-Za-z0-9_]*
    avatar: str  # shipped avatar name or avatar file
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)  # metres, world coordinates
    facing: float | str = 0.0  # degrees about +Y (0: toward +Z), a horizontal direction word, or a member's name
    span: Span | None = None  # where it was given (scene file table, or None for -a)


@dataclass
class Cast:
    """The humanoids of a cast scene, by member name, in cast order; their models point into that scene."""

    members: dict[str, Humanoid]
    places: dict[str, Place]

    @property
    def first(self) -> Humanoid:
        return next(iter(self.members.values()))


# ---------------------------------------------------------------- reading places


def row(members: list[tuple[str, str]]) -> list[Place]:
    """`-a NAME=AVATAR` members in a row along X, centred on the origin, facing front."""
    n = len(members)
    return [Place(name, avatar, ((i - (n - 1) / 2) * ROW_SPACING_M, 0.0, 0.0)) for i, (name, avatar) in
            enumerate(members)]


def named_member(spec: str, required: bool = True) -> tuple[str, str]:
    """(name, avatar) of `-a NAME=AVATAR`; an avatar that exists as written (a file named a=b.wrl) has no name."""
    name, sep, avatar = spec.partition("=")
    if sep and name.strip() and avatar.strip() and not Path(spec).is_file():
        return name.strip(), avatar.strip()
    if required:
        raise fail(f"-a '{spec}': with several humanoids each needs a name: -a NAME=AVATAR, e.g. -a anna=default")
    return "h", spec


def read_scene_file(path: str) -> list[Place]:
    """The members of a TOML scene file; avatar files are relative to the scene file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise fail(f"cannot read scene file '{path}': {getattr(exc, 'strerror', None) or exc}") from None
    SOURCES.add(path, text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        found = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
        where = Span(path, int(found[1]), int(found[2])) if found else Span(path, 1, 1)
        raise fail(f"the scene file is not valid TOML: {str(exc).split(' (at ')[0]}", where) from None
    lines = [i for i, line in enumerate(text.splitlines(), 1) if line.strip().startswith("[[humanoid]]")]
    extra = sorted(set(data) - {"humanoid"})
    if extra:
        raise fail(f"unknown scene file key '{extra[0]}'{did_you_mean(extra[0], ['humanoid'])}", Span(path, 1, 1),
                   hint="a scene file holds [[humanoid]] tables: name, avatar, position, facing")
    tables = data.get("humanoid")
    if not isinstance(tables, list) or not tables:
        raise fail("the scene file has no [[humanoid]] table", Span(path, 1, 1),
                   hint='write [[humanoid]] name = "anna" avatar = "default" position = [0, 0, 0] facing = 0')
    return [_place(table, Span(path, lines[i] if i < len(lines) else 1, 1), Path(path).parent)
            for i, table in enumerate(tables)]


def _place(table: dict, span: Span, folder: Path) -> Place:
    for key in table:
        if key not in KEYS:
            raise fail(f"unknown [[humanoid]] key '{key}'{did_you_mean(key, KEYS)}", span,
                       hint="keys: " + ", ".join(KEYS))
    for key in ("name", "avatar"):
        if not isinstance(table.get(key), str) or not table[key]:
            raise fail(f"[[humanoid]] needs a {key} (a string)", span)
    avatar = table["avatar"]
    beside = folder / avatar
    if beside.is_file():
        avatar = str(beside)
    position = table.get("position", [0, 0, 0])
    if not (isinstance(position, list) and len(position) == 3
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in position)):
        raise fail(f"[[humanoid]] {table['name']}: position must be [x, y, z] in metres", span)
    facing = table.get("facing", 0)
    if isinstance(facing, bool) or not isinstance(facing, (int, float, str)):
        raise fail(f"[[humanoid]] {table['name']}: facing must be degrees, a direction word or a member's name",
                   span)
    return Place(table["name"], avatar, tuple(float(v) for v in position),
                 float(facing) if not isinstance(facing, str) else facing, span)


def check_places(places: list[Place]) -> None:
    """Names valid and unique, positions finite and near, facings resolvable; a located error otherwise."""
    if len(places) > MAX_CAST:
        raise fail(f"a cast of {len(places)} humanoids is more than the limit of {MAX_CAST}", places[MAX_CAST].span)
    seen: dict[str, Place] = {}
    for place in places:
        if not NAME_RE.match(place.name):
            raise fail(f"humanoid name '{place.name}' must be a lower-case word ([a-z][A-Za-z0-9_]*): "
                       "scripts address it as an atom", place.span)
        if place.name in seen:
            raise fail(f"two humanoids are named '{place.name}'", place.span, hint="name each humanoid differently")
        seen[place.name] = place
        if not all(math.isfinite(v) and abs(v) <= MAX_DISTANCE_M for v in place.position):
            raise fail(f"humanoid '{place.name}': position {list(place.position)} is not within "
                       f"{MAX_DISTANCE_M:g} m of the origin", place.span)
    for place in places:
        _yaw(place, seen)  # fails early on a bad facing


def _yaw(place: Place, places: dict[str, Place]) -> float:
    """The member's facing as an angle about +Y, radians."""
    facing = place.facing
    if isinstance(facing, (int, float)):
        if not math.isfinite(facing):
            raise fail(f"humanoid '{place.name}': facing must be a finite number of degrees", place.span)
        return math.radians(facing)
    if facing in places:
        other = places[facing]
        dx, dz = other.position[0] - place.position[0], other.position[2] - place.position[2]
        if facing == place.name or math.hypot(dx, dz) < 1e-9:
            raise fail(f"humanoid '{place.name}' cannot face '{facing}': they stand at one place", place.span)
        return math.atan2(dx, dz)
    words = facing.split("_")
    if all(w in _HORIZONTAL for w in words) and len(set(words)) == len(words):
        x = sum(_HORIZONTAL[w][0] for w in words)
        z = sum(_HORIZONTAL[w][1] for w in words)
        if math.hypot(x, z) > 1e-9:
            return math.atan2(x, z)
    known = list(places) + ["front", "back", "left", "right", "left_front", "right_front", "left_back", "right_back"]
    raise fail(f"humanoid '{place.name}': unknown facing '{facing}'{did_you_mean(facing, known)}", place.span,
               hint="facing is degrees about +Y (0: toward +Z), a direction (front, left, right_front...) "
                    "or another humanoid's name")


# ---------------------------------------------------------------- building the scene


def build_cast(places: list[Place], load: Callable[[str], tuple[Scene, list[Humanoid]]]) -> tuple[Scene, Cast]:
    """One scene holding every member's humanoid (see the module docstring) and the cast of their models."""
    check_places(places)
    loaded: dict[str, tuple[Scene, list[Humanoid]]] = {}
    for place in places:
        if place.avatar not in loaded:
            loaded[place.avatar] = load(place.avatar)
    base_scene = loaded[places[0].avatar][0]
    for place in places[1:]:
        if loaded[place.avatar][0].encoding != base_scene.encoding:
            raise fail(f"humanoid '{place.name}': its avatar '{place.avatar}' is {loaded[place.avatar][0].encoding} "
                       f"but '{places[0].avatar}' is {base_scene.encoding}: a cast shares one encoding",
                       place.span, hint="use the .wrl (or the .x3d) files of all the avatars")
    by_name = {p.name: p for p in places}
    nodes = [_member_node(p, loaded[p.avatar][1][0], _yaw(p, by_name)) for p in places]
    scene = copy.deepcopy(Scene(base_scene.encoding, list(base_scene.statements), base_scene.filename,
                                base_scene.header, base_scene.version, base_scene.profile,
                                list(base_scene.components), list(base_scene.meta)))
    target = _humanoid_nodes(scene)[0]
    _check_names(scene, target, nodes)
    if not _splice(scene, target, nodes):
        raise fail(f"cannot find the humanoid of '{places[0].avatar}' in its scene")
    models = {id(h.node): h for h in find_humanoids(scene)}
    members = {p.name: models[id(n)] for p, n in zip(places, nodes)}
    _insert_view(scene, _cast_view(members))
    return scene, Cast(members, by_name)


def _humanoid_nodes(scene: Scene) -> list[Node]:
    return [n for n in scene.nodes() if n.type in HUMANOID_TYPES]


def _member_node(place: Place, humanoid: Humanoid, yaw: float) -> Node:
    """A private copy of the avatar's humanoid node, renamed to the member's prefix and placed."""
    node = copy.deepcopy(humanoid.node)
    prefix = f"{place.name}_"
    renamed: dict[int, str] = {}
    for part in node.walk():
        if part.def_name:
            part.def_name = renamed[id(part)] = prefix + part.def_name.removeprefix("hanim_")
        if part.type == "Viewpoint" and isinstance(part.fields.get("description"), Values):
            desc = part.fields["description"].items
            part.fields["description"] = Values([f"{place.name}_{desc[0]}" if desc else place.name])
    _follow_uses(node, renamed, set())
    node.fields["name"] = Values([place.name])
    _place_node(node, place, yaw)
    return node


def _follow_uses(node: Node, renamed: dict[int, str], seen: set[int]) -> None:
    if id(node) in seen:
        return
    seen.add(id(node))
    for value in node.fields.values():
        items = value.nodes if isinstance(value, NodeList) else [value]
        for item in items:
            if isinstance(item, Use):
                item.name = renamed.get(id(item.node), item.name)
            elif isinstance(item, Node):
                _follow_uses(item, renamed, seen)


def _place_node(node: Node, place: Place, yaw: float) -> None:
    """Fold the member's place into the Humanoid's translation/rotation: world = T(P) Ry(yaw) * own transform."""
    center = np.array(_floats(node, "center", 3, (0.0, 0.0, 0.0)))
    t0 = np.array(_floats(node, "translation", 3, (0.0, 0.0, 0.0)))
    turn = rotation_matrix((0.0, 1.0, 0.0, yaw))
    rotation = turn @ rotation_matrix(_floats(node, "rotation", 4, (0.0, 0.0, 1.0, 0.0)))
    # T(t') T(c) R' ... T(-c) = T(P) Ry T(t0) T(c) R0 ... T(-c)  =>  t' = P + Ry (t0 + c) - c
    translation = np.asarray(place.position) + turn @ (t0 + center) - center
    node.fields["translation"] = Values([_clean(v) for v in translation])
    node.fields["rotation"] = Values([_clean(v) for v in _axis_angle(rotation)])


def _floats(node: Node, name: str, n: int, default: tuple) -> tuple:
    value = node.fields.get(name)
    if isinstance(value, Values) and len(value.items) == n:
        return tuple(float(v) for v in value.items)
    return default


def _axis_angle(m: np.ndarray) -> tuple[float, float, float, float]:
    angle = math.acos(max(-1.0, min(1.0, (np.trace(m) - 1) / 2)))
    if angle < 1e-9:
        return (0.0, 0.0, 1.0, 0.0)
    axis = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    if np.linalg.norm(axis) < 1e-9:  # a half turn: the axis is the matrix's +1 eigenvector
        w, v = np.linalg.eigh((m + m.T) / 2)
        axis = v[:, int(np.argmax(w))]
    axis = axis / np.linalg.norm(axis)
    return (*axis, angle)


def _clean(v: float) -> float | int:
    r = round(float(v), 6)
    return int(r) if r == int(r) else r


def _check_names(scene: Scene, target: Node, nodes: list[Node]) -> None:
    """The members' DEF names must not collide with the rest of the scene's (the avatar's first humanoid aside)."""
    inside = {id(n) for n in target.walk()}
    outside = {n.def_name for n in scene.nodes() if n.def_name and id(n) not in inside}
    for node in nodes:
        for part in node.walk():
            if part.def_name in outside:
                raise fail(f"the DEF name '{part.def_name}' of humanoid '{node.fields['name'].items[0]}' is "
                           "already used in the avatar's scene", hint="rename that humanoid")


def _splice(scene: Scene, target: Node, nodes: list[Node]) -> bool:
    """Put `nodes` where `target` stands (a statement, an MFNode list, or an SFNode field: a new Group)."""
    for i, st in enumerate(scene.statements):
        if st is target:
            scene.statements[i:i + 1] = nodes
            return True
    for holder in scene.nodes():
        for name, value in holder.fields.items():
            if isinstance(value, NodeList) and any(n is target for n in value.nodes):
                i = next(k for k, n in enumerate(value.nodes) if n is target)
                value.nodes[i:i + 1] = nodes
                return True
            if value is target:
                holder.fields[name] = Node("Group", {"children": NodeList(list(nodes))})
                return True
    return False


def _cast_view(members: dict[str, Humanoid]) -> Node:
    """A Viewpoint in front of the cast (+Z) that frames every member from the hips up (signing space and face)."""
    tops, xs, zs = [], [], []
    for h in members.values():
        points = [np.asarray(j.center, float) for j in h.joints.values()] or [np.zeros(3)]
        height = max(max(float(p[1]) for p in points), 0.5) * float(np.mean(h.scale))
        tops.append(height)
        xs.append(float(h.translation[0]))
        zs.append(float(h.translation[2]))
    height = max(tops)
    width = (max(xs) - min(xs)) + 0.5 * height  # the spread plus an arm's reach either side
    tall = 0.63 * height  # hips to above the head
    # both extents within a 45-degree field of view, which players give the canvas's smaller side
    # (the gallery's is portrait): half the extent over tan(22.5 degrees)
    distance = 1.207 * max(width, tall)
    look = np.array([(max(xs) + min(xs)) / 2, 0.77 * height, (max(zs) + min(zs)) / 2])
    eye = look + np.array([0.0, 0.04 * height, max(zs) - look[2] + distance])
    tilt = math.atan2(eye[1] - look[1], eye[2] - look[2])
    return Node("Viewpoint", {"description": Values([CAST_VIEW]),
                              "position": Values([_clean(round(v, 4)) for v in eye]),
                              "orientation": Values([1, 0, 0, _clean(round(-tilt, 4))])},
                def_name=CAST_VIEW_DEF)


def _insert_view(scene: Scene, view: Node) -> None:
    """The cast view before every other node, after the PROTO declarations (players bind the first Viewpoint)."""
    i = next((k for k, st in enumerate(scene.statements) if isinstance(st, Node)), len(scene.statements))
    scene.statements.insert(i, view)
