"""A humanoid and the scene its nodes are in, in; the glTF nodes, meshes, materials, accessors and buffer bytes an earlier build made of it out (the glTF side of the emit memo, avatar_text.py).

A build of one humanoid starts with its skeleton and meshes (gltf.py
`_skeleton`, `_meshes`): most of a `.glb`'s cost, and the same for every
clip on that avatar. `keep` stores them after a build; `lookup` gives them
to a later build when the key matches: the scene's content snapshot
(avatar_text.snapshot) with, by their numbers in it, the nodes of the
humanoid, each joint (name, H-Anim name, parent, centre) and segment, and
the humanoid's name, version and rest transform. Only a build whose meshes
made no warning is kept (a warning's place in the file is not in the key).

What is shared and what is copied: the pygltflib Node, Mesh, Material and
Accessor objects are shared (nothing in the build or in pygltflib's writers
changes them); the lists holding them, the buffer bytes and the BufferViews
(pygltflib's `save_to_bytes` rewrites their offsets) are new per build.

The JSON of a document (`Document.gltf_to_json`, which pygltflib's
`save_to_bytes` calls too) is pygltflib's own, but the dicts of a body's
shared objects are made once per body: pygltflib turns every object of
every build into dicts again, most of a `.glb`'s time on a memo hit.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from dataclasses import dataclass, field, fields

import pygltflib as g
from pygltflib import JsonEncoder, _asdict_inner, delete_empty_keys, json_serial

from . import avatar_text

MAX_ENTRIES = 8


@dataclass
class Body:
    """The first part of a glTF document: one humanoid's nodes and meshes and their buffer."""

    nodes: list
    meshes: list
    materials: list
    accessors: list
    views: list[tuple[int, int, int, int | None]]  # BufferView (buffer, byteOffset, byteLength, target)
    data: bytes
    index: dict[str, int]  # joint name -> node
    bones: dict[str, dict]  # VRM bone -> {"node": index}
    written: dict[int, dict] = field(default_factory=dict)  # id of a shared object -> its JSON dict, as cleaned

    def fill(self, gltf: "Document", buf) -> tuple[dict[str, int], dict[str, dict]]:
        """Put the body in an empty document and buffer; returns (joint name -> node, bones)."""
        gltf.body = self
        gltf.nodes = list(self.nodes)
        gltf.meshes = list(self.meshes)
        gltf.materials = list(self.materials)
        gltf.accessors = list(self.accessors)
        gltf.bufferViews = [g.BufferView(buffer=b, byteOffset=o, byteLength=n, target=t) for b, o, n, t in self.views]
        buf.data = bytearray(self.data)
        return dict(self.index), {bone: dict(where) for bone, where in self.bones.items()}


SHARED_LISTS = ("nodes", "meshes", "materials", "accessors")  # the Document fields whose objects a Body shares


class Document(g.GLTF2):
    """A pygltflib document that knows the Body it was filled from (None: built afresh)."""

    body: Body | None = None  # a plain attribute, not a dataclass field: never written

    def gltf_to_json(self, separators=None, indent="  ") -> str:
        """pygltflib's GLTF2.gltf_to_json, with the dicts of the body's objects made once."""
        if self.body is None:
            return super().gltf_to_json(separators=separators, indent=indent)
        return json.dumps(_as_dict(self, self.body.written), cls=JsonEncoder, default=json_serial, indent=indent,
                          allow_nan=False, skipkeys=True, separators=separators)


def _as_dict(doc: Document, written: dict[int, dict]) -> dict:
    """delete_empty_keys(gltf_asdict(doc)), each shared object's dict made and cleaned only the first time.

    delete_empty_keys cleans each dict in a top-level list once, so a dict
    cleaned before is taken as it is (cleaning twice could drop a dict that the
    first pass emptied). The Body holds its objects, so their ids stay theirs."""
    shared = {id(obj) for name in SHARED_LISTS for obj in getattr(doc.body, name)}
    data: dict = {}
    made: set[int] = set()
    for f in fields(doc):
        value = getattr(doc, f.name)
        if f.name in SHARED_LISTS:
            items = []
            for obj in value:
                if id(obj) in shared:
                    if id(obj) not in written:
                        written[id(obj)] = delete_empty_keys(_asdict_inner(obj, dict))
                    made.add(id(written[id(obj)]))
                    items.append(written[id(obj)])
                else:
                    items.append(_asdict_inner(obj, dict))
            data[f.name] = items
        else:
            data[f.name] = _asdict_inner(value, dict)
    for key, value in list(data.items()):  # delete_empty_keys' top level, the cleaned dicts left as they are
        if value is None or (hasattr(value, "__iter__") and len(value) == 0):
            del data[key]
        elif isinstance(value, dict) and key != "extensions":
            delete_empty_keys(value)
        elif isinstance(value, list):
            for item in value:
                if isinstance(item, dict) and id(item) not in made:
                    delete_empty_keys(item)
    return data


_MEMO: OrderedDict[tuple, Body] = OrderedDict()


def clear() -> None:
    _MEMO.clear()


def lookup(scene, humanoid) -> tuple[Body | None, tuple | None]:
    """(the body an earlier build kept, or None; the key to `keep` this build's under, or None)."""
    key = _key(scene, humanoid)
    body = _MEMO.get(key) if key is not None else None
    if body is not None:
        _MEMO.move_to_end(key)
        avatar_text.counts["glb hit"] += 1
    return body, key


def keep(key: tuple | None, gltf: g.GLTF2, buf, index: dict[str, int], bones: dict[str, dict]) -> None:
    """Remember the document's body (built just now, nothing of the clips in it yet)."""
    if key is None:
        return
    views = [(v.buffer, v.byteOffset, v.byteLength, v.target) for v in gltf.bufferViews]
    _MEMO[key] = Body(list(gltf.nodes), list(gltf.meshes), list(gltf.materials), list(gltf.accessors), views,
                      bytes(buf.data), dict(index), {bone: dict(where) for bone, where in bones.items()})
    avatar_text.counts["glb miss"] += 1
    while len(_MEMO) > MAX_ENTRIES:
        _MEMO.popitem(last=False)


def _key(scene, humanoid) -> tuple | None:
    if scene is None or not avatar_text.ENABLED or humanoid.node is None:
        return None
    try:
        content, seen = avatar_text.snapshot(scene)
    except avatar_text.Unknown:
        return None

    def at(node) -> int | None:
        return None if node is None else seen.get(id(node), -1)

    joints = tuple((name, j.canonical, j.parent, tuple(float(v) for v in j.center), at(j.node))
                   for name, j in humanoid.joints.items())
    segments = tuple((name, s.joint, at(s.node)) for name, s in humanoid.segments.items())
    if at(humanoid.node) == -1 or any(j[-1] == -1 for j in joints) or any(s[-1] == -1 for s in segments):
        return None  # a node the scene does not hold: its content is not in the snapshot
    return (content, at(humanoid.node), humanoid.name, humanoid.version,
            tuple(float(v) for v in humanoid.translation), tuple(float(v) for v in humanoid.rotation),
            tuple(float(v) for v in humanoid.scale), joints, segments)
