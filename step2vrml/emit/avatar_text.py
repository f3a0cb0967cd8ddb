"""An avatar scene, its humanoid, the clips, the options and a target in; the output file's text out, the avatar's own part written once per process and copied in after.

A process that compiles many clips onto one avatar (the resident compiler's
children, the gallery's workers, `--clip` runs) would copy, convert and
write the same avatar every time: most of an emit. The memo keeps, per key,
what `assemble.prepare` and the writer made of the avatar: the text of each
top-level statement, of the humanoid and of each of its viewpoints, the DEF
names in use, and the conversion's warnings. A hit builds only what varies
with the clips (the world's path view and floor, the body's holder and
object markers, the WorldInfo, the clips' nodes and ROUTEs), puts
`Prewritten` stand-ins (avatar/prewritten.py) where the avatar's nodes
stood, and runs the same writer: the bytes are the fresh emit's.

The key is everything the avatar's part depends on: the target, a snapshot
of the whole scene's content (every node, field value with its Python types,
DEF, USE, PROTO, ROUTE and header fact, and which nodes are one object, so
a change to the avatar misses), where the humanoid stands, and the options
and clip facts that change the avatar's part: strip_animation, floor, start
(a click wraps the humanoid), whether a Transform must carry the body,
whether the world gets a path view. A clip that drives a joint without a DEF
name (assemble would give it one) is compiled fresh.

Safety: an entry is kept only when, on the request that made it, the text
from the entry equals the fresh text and its warnings the fresh warnings;
a cast, a humanoid not at the top level, an avatar PROTO named like a node
the clips add, or anything the snapshot does not know is compiled fresh.
The entries hold private copies: no later emit changes them.
Entries also go to the user cache (step2vrml/cache.py: named by the
sha256 of the pickled key and the code stamp, written atomically, a
corrupt or stale one a miss), so a cold command reads the avatar's text
instead of writing it. Without the user cache an entry is made the second
time its key comes (a one-shot command pays only for the key), or the first
time when `EAGER` is set: by `resident.warm` for the avatars its children
will use, by the gallery's workers. STEP2VRML_EMIT_MEMO=off (or `ENABLED = False`) turns the memo off.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
from collections import Counter, OrderedDict
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

from .. import cache

from ..avatar.model import Humanoid
from ..avatar.prewritten import Prewritten
from ..avatar.scene import IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scene, Use, Values
from ..diagnostics import Diagnostic, fail
from ..motion.tracks import Animation
from .assemble import Prepared, Target, _check_clip_names, _targets, assemble, body_holder, finish, needs_wrap, prepare
from .common import EmitOptions, Names
from .tree import find_def
from .world import has_path_view, world_nodes

ENABLED = os.environ.get("STEP2VRML_EMIT_MEMO", "on").lower() not in ("off", "0", "no")
MAX_ENTRIES = 24  # 3 shipped avatars x 4 targets x with and without a path view
MAX_SEEN = 4096  # keys met once, remembered (by hash) until the set starts afresh
# node types the per-clip part is made of: an avatar PROTO of one of these names would change how they are written
LIVE_TYPES = frozenset({
    "Transform", "Group", "Viewpoint", "Shape", "Appearance", "Material", "Box", "IndexedLineSet",
    "Coordinate", "TouchSensor", "TimeSensor", "OrientationInterpolator", "PositionInterpolator",
    "Billboard", "Text", "FontStyle", "Sphere", "TimeTrigger", "WorldInfo"})

# write(scene, warnings, watch) -> (text, {id(node or statement) in watch: its Prewritten})
Write = Callable[[Scene, list, frozenset], tuple[str, dict]]


@dataclasses.dataclass
class _Entry:
    header: Scene  # the converted scene's header facts, no statements
    items: list[tuple]  # ("as is", statement) | ("text", Prewritten) | ("world", index) | ("body", None)
    body: Prewritten  # the humanoid, where it stands for this key (top level or in its holder)
    views: list[Prewritten]  # the avatar's viewpoints, in the world's holder
    names_at_start: frozenset[str]
    convert_names: frozenset[str]  # DEF names the conversion added
    convert_warnings: list[Diagnostic]


_MEMO: OrderedDict[tuple, _Entry | None] = OrderedDict()  # None: compiled fresh for this key
_SEEN: set[int] = set()  # hash() of the keys met once: the second emit with one makes its entry
EAGER = False  # True: the first emit makes the entry (a process that will emit again: resident.warm, the gallery)
counts: Counter = Counter()  # "hit", "miss", "fresh" (no key, or a clip that needs a fresh compile)


def clear() -> None:
    _MEMO.clear()
    _SEEN.clear()
    counts.clear()


def emit_text(scene: Scene, humanoid, animations: list[Animation], options: EmitOptions, target: Target,
              warnings: list[Diagnostic], write: Write) -> str:
    """The text `write` makes of `assemble(...)`, through the memo where it applies."""
    if not animations:
        raise fail("nothing to compile: no clip was given")
    _check_clip_names(animations)
    key = _key(scene, humanoid, animations, options, target) if ENABLED else None
    if key is not None and key not in _MEMO:
        counts["miss"] += 1
        disk = _disk_name(key)
        found = cache.load(*disk) if disk is not None else None
        if found is not None:
            counts["disk"] += 1
            _MEMO[key] = found[0]
        elif EAGER or disk is not None or hash(key) in _SEEN:
            text = _learn(key, scene, humanoid, animations, options, target, warnings, write)
            if disk is not None:
                cache.save(*disk, _MEMO[key])
            return text
        else:
            if len(_SEEN) >= MAX_SEEN:
                _SEEN.clear()
            _SEEN.add(hash(key))  # a one-shot command emits once: making an entry would only cost it
            return write(assemble(scene, humanoid, animations, options, target, warnings), warnings,
                         frozenset())[0]
    entry = None if key is None else _MEMO[key]
    text = None if entry is None else _from_entry(entry, scene, humanoid, animations, options, target,
                                                  warnings, write)
    if text is None:
        if ENABLED:
            counts["fresh"] += 1
        return write(assemble(scene, humanoid, animations, options, target, warnings), warnings, frozenset())[0]
    counts["hit"] += 1
    _MEMO.move_to_end(key)
    return text


def _disk_name(key: tuple) -> tuple[Path, str] | None:
    """(user cache folder, entry name) for the key; None when the cache is off or the key does not pickle."""
    where = cache.folder()
    if where is None:
        return None
    try:
        data = pickle.dumps(key, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # noqa: BLE001 - a value that does not pickle: this key stays in memory only
        return None
    return where, cache.key("emit-avatar", [data])


def _key(scene: Scene, humanoid, animations, options: EmitOptions, target: Target) -> tuple | None:
    if not isinstance(humanoid, Humanoid) or humanoid.node is None:
        return None  # a cast, or a model without a node: assemble says what is wrong
    top = next((i for i, st in enumerate(scene.statements) if st is humanoid.node), None)
    if top is None:
        return None
    try:
        snapshot = _snapshot(scene)
    except Unknown:
        return None
    return (target, options.strip_animation, options.floor, options.start,
            needs_wrap(scene, humanoid, animations), has_path_view(humanoid, animations), top, snapshot)


def _learn(key: tuple, scene: Scene, humanoid: Humanoid, animations, options, target, warnings, write) -> str:
    """The fresh text; and the memo entry made from it, when the entry gives the same text and warnings."""
    mark = len(warnings)
    prepared = prepare(scene, humanoid, animations, options, target, warnings)
    layout = _layout(prepared, has_path_view(humanoid, animations))
    header = dataclasses.replace(prepared.scene, statements=[], components=list(prepared.scene.components),
                                 meta=list(prepared.scene.meta))
    convert_warnings = warnings[prepared.warnings_before_convert:]
    convert_names = frozenset(prepared.names.taken - prepared.names_before_convert)
    out = finish(prepared, animations, options, target)
    text, found = write(out, warnings, frozenset(layout[1]) if layout else frozenset())
    entry = None
    if layout is not None and all(i in found for i in layout[1]):
        items, watched, body, views = layout
        entry = _Entry(header, [(kind, found[v] if kind == "text" else v) for kind, v in items], found[body],
                       [found[v] for v in views], prepared.names_at_start, convert_names, convert_warnings)
        trial: list[Diagnostic] = []
        again = _from_entry(entry, scene, humanoid, animations, options, target, trial, write)
        if again != text or trial != warnings[mark:]:
            entry = None
    _MEMO[key] = entry
    while len(_MEMO) > MAX_ENTRIES:
        _MEMO.popitem(last=False)
    return text


def _layout(prepared: Prepared, path_view: bool):
    """(items, watched ids, id of the humanoid, ids of its viewpoints) of the prepared scene, or None when it does not fit."""
    scene = prepared.scene
    if prepared.cast is not None or _declares(scene) & LIVE_TYPES:
        return None
    body = find_def(scene, prepared.humanoid_def)
    world_names = [w.def_name for w in prepared.world]
    items, found_body, views = [], False, []
    for st in scene.statements:
        if isinstance(st, Node) and st.def_name in world_names and st is not body:
            index = world_names.index(st.def_name)
            items.append(("world", index))
            if index == 0 and prepared.world[0].def_name.startswith("step2vrml_Viewpoints"):
                children = st.fields.get("children")
                if not isinstance(children, NodeList):
                    return None
                views = [id(v) for v in children.nodes[1 if path_view else 0:]]
        elif st is body:
            items.append(("body", None))
            found_body = True
        elif isinstance(st, (Node, Use, Proto, ExternProto)):
            items.append(("text", id(st)))
        elif isinstance(st, (Route, Import)):
            items.append(("as is", st))
        else:
            return None
    if not found_body or sorted(i for kind, i in items if kind == "world") != list(range(len(world_names))):
        return None
    watched = {i for kind, i in items if kind == "text"} | {id(body)} | set(views)
    return items, watched, id(body), views


def _declares(scene: Scene) -> set[str]:
    """Every PROTO and EXTERNPROTO name of the scene, top level and inside nodes."""
    names = {st.name for st in scene.statements if isinstance(st, (Proto, ExternProto))}
    for node in scene.nodes():
        names |= {st.name for st in node.inner if isinstance(st, (Proto, ExternProto))}
    return names


class _NoDef(Exception):
    """A node the clips drive has no DEF name: assemble's copy would get one."""


def _read_only(node: Node | None) -> Node | None:
    if node is not None and not node.def_name:
        raise _NoDef
    return node


def _from_entry(entry: _Entry, scene: Scene, humanoid: Humanoid, animations, options: EmitOptions,
                target: Target, warnings: list[Diagnostic], write: Write) -> str | None:
    """The output text built from the entry and this request's clips; None when the clips need a fresh compile."""
    mark = len(warnings)
    names = Names(entry.names_at_start)
    try:  # the caller's own nodes, only read: every one the clips drive has its DEF
        targets, humanoid_def, wrap = _targets(scene, _read_only, humanoid, animations, names, options, warnings)
    except _NoDef:
        del warnings[mark:]
        return None
    world = world_nodes(entry.views, humanoid, animations, options, names)
    names.taken |= entry.convert_names
    warnings.extend(entry.convert_warnings)
    statements = [entry.body if kind == "body" else world[value] if kind == "world" else value
                  for kind, value in entry.items]
    out = dataclasses.replace(entry.header, statements=statements, components=list(entry.header.components),
                              meta=list(entry.header.meta))
    prepared = Prepared(out, names, targets, humanoid_def, wrap, None, world, entry.names_at_start,
                        frozenset(), mark)

    def place_body(scene: Scene, parts, wrap: str | None) -> None:
        at = next(i for i, st in enumerate(scene.statements) if st is entry.body)
        if parts.touch is not None or wrap is not None:
            scene.statements[at] = body_holder(entry.body, parts.touch, wrap)
        scene.statements[at + 1:at + 1] = parts.markers

    finish(prepared, animations, options, target, place_body)
    return write(out, warnings, frozenset())[0]


# ------------------------------------------------------------------ the avatar's content, as a key

class Unknown(Exception):
    """Something in the scene tree the snapshot has no rule for."""


def _snapshot(scene: Scene) -> tuple:
    """Everything of the scene a writer or a conversion reads, as nested tuples (== when the content is the same)."""
    return snapshot(scene)[0]


_UNCHANGED: dict[int, tuple[Scene, tuple | None]] = {}  # id -> (scene, its snapshot once taken), in `unchanged`


@contextmanager
def unchanged(scene: Scene) -> Iterator[None]:
    """Within it the caller promises `scene` does not change, so its snapshot is taken once: one clip
    written in five formats (the gallery) would otherwise walk the whole avatar five times."""
    _UNCHANGED[id(scene)] = (scene, None)
    try:
        yield
    finally:
        _UNCHANGED.pop(id(scene), None)


def snapshot(scene: Scene) -> tuple[tuple, dict[int, int]]:
    """(`_snapshot`, the number of each node in it by id()): a node's number names it in another key (gltf.py).

    Raises Unknown for a tree item it has no rule for."""
    held = _UNCHANGED.get(id(scene))
    if held is None or held[0] is not scene:
        return _take_snapshot(scene)
    if held[1] is None:
        _UNCHANGED[id(scene)] = held = (scene, _take_snapshot(scene))
    return held[1]


def _take_snapshot(scene: Scene) -> tuple[tuple, dict[int, int]]:
    out: list = [scene.encoding, scene.header, scene.version, scene.profile, tuple(scene.components),
                 tuple(scene.meta), scene.filename]
    seen: dict[int, int] = {}
    for st in scene.statements:
        _statement(st, out, seen)
    return tuple(out), seen


def _statement(st, out: list, seen: dict[int, int]) -> None:
    kind = type(st)
    if kind is Node:
        _node(st, out, seen)
    elif kind is Use:
        out.append(("U", st.name, st.node.type if st.node is not None else None, seen.get(id(st.node))))
    elif kind is Route:
        out.append(("R", st.from_node, st.from_field, st.to_node, st.to_field))
    elif kind is Import:
        out.append(("I", st.keyword, st.text))
    elif kind is Proto:
        out.append(("P", st.name, len(st.interface), len(st.body)))
        for decl in st.interface:
            _decl(decl, out, seen)
        for item in st.body:
            _statement(item, out, seen)
    elif kind is ExternProto:
        out.append(("E", st.name, tuple(st.urls), len(st.interface)))
        for decl in st.interface:
            _decl(decl, out, seen)
    else:
        raise Unknown(kind)


def _node(node: Node, out: list, seen: dict[int, int]) -> None:
    again = seen.get(id(node))
    if again is not None:  # one object in two places: a copy keeps that
        out.append(("again", again))
        return
    seen[id(node)] = len(seen)
    out.append(("N", node.type, node.def_name, node.container_field, tuple(node.fields),
                len(node.interface), len(node.inner)))
    for value in node.fields.values():
        _value(value, out, seen)
    for decl in node.interface:
        _decl(decl, out, seen)
    for st in node.inner:
        _statement(st, out, seen)


def _decl(decl: FieldDecl, out: list, seen: dict[int, int]) -> None:
    out.append(("F", decl.access, decl.type, decl.name))
    _value(decl.default, out, seen)


def _value(value, out: list, seen: dict[int, int]) -> None:
    kind = type(value)
    if kind is Values:
        items = value.items
        out.append((value.bracketed, tuple(items), tuple(map(type, items))))
    elif kind is NodeList:
        out.append(("L", value.bracketed, len(value.nodes)))
        for item in value.nodes:
            _statement(item, out, seen)
    elif kind is Node or kind is Use:
        _statement(value, out, seen)
    elif kind is IS:
        out.append(("IS", value.name))
    elif value is None:
        out.append(None)
    else:
        raise Unknown(kind)
