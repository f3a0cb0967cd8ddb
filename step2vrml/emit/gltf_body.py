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
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import pygltflib as g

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

    def fill(self, gltf: g.GLTF2, buf) -> tuple[dict[str, int], dict[str, dict]]:
        """Put the body in an empty document and buffer; returns (joint name -> node, bones)."""
        gltf.nodes = list(self.nodes)
        gltf.meshes = list(self.meshes)
        gltf.materials = list(self.materials)
        gltf.accessors = list(self.accessors)
        gltf.bufferViews = [g.BufferView(buffer=b, byteOffset=o, byteLength=n, target=t) for b, o, n, t in self.views]
        buf.data = bytearray(self.data)
        return dict(self.index), {bone: dict(where) for bone, where in self.bones.items()}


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
