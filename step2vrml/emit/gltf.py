"""An avatar's humanoid and evaluated clips in; a glTF 2.0 asset out, binary `.glb` (`--format glb`) or JSON `.gltf` with its buffer embedded (`--format gltf`).

glTF's conventions live here and nowhere else:

- one node per H-Anim joint, in the avatar's hierarchy, named as the file
  names the joint; a joint's node sits at its centre: translation = its
  own translation field + (centre - parent's centre), so a rotation turns
  about the centre as H-Anim's `center` does; above the root joint one node
  for the Humanoid (its translation, rotation and scale; the body's travel
  and turn are animated on it);
- a joint's segment geometry becomes the joint node's mesh, its vertices
  moved into the joint's frame (`geometry.py`); Materials become PBR
  metallic-roughness (metallic 0);
- quaternions are written x y z w (the evaluator's are w x y z); key times
  in seconds, float32, strictly increasing (glTF requires it: a repeated
  time, a step in a track, moves to the next float32 up, a few nanoseconds);
  every sampler LINEAR; one glTF animation per clip, its captions and
  duration in the animation's `extras`;
- the scene's `extras.vrm.humanBones` maps VRM 1.0 humanoid bones onto the
  joint nodes (`vrm_bones.py`), and `extras.hanim` keeps the H-Anim
  humanoid's name, version and each joint node's canonical H-Anim name.

The container (accessors, buffer views, the GLB chunks) is pygltflib's.
"""

from __future__ import annotations

import base64

import numpy as np
import pygltflib as g

from ..avatar.model import Humanoid, Joint
from ..avatar.scene import Node, Scene, Values
from ..diagnostics import Diagnostic, warning
from ..motion.tracks import Animation
from . import gltf_body as body_memo
from .common import EmitOptions, baked_list
from .geometry import Mesh, ShapeCache, bake, segment_shapes, trs
from .vrm_bones import human_bones

SUFFIX = ".glb"
GENERATOR = "step2vrml"


def emit(scene: Scene | None, humanoid: Humanoid, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> bytes:
    """The `.glb` bytes."""
    gltf = build(humanoid, baked_list(animations), warnings if warnings is not None else [], scene)
    return b"".join(gltf.save_to_bytes())


def emit_json(scene: Scene | None, humanoid: Humanoid, animations: Animation | list[Animation],
              options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    """The `.gltf` text, its one buffer embedded as a base64 data URI."""
    gltf = build(humanoid, baked_list(animations), warnings if warnings is not None else [], scene)
    blob = gltf.binary_blob()
    gltf.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")
    gltf.set_binary_blob(b"")
    return gltf.gltf_to_json(separators=(",", ":"), indent=None) + "\n"


class _Buffer:
    """One growing binary buffer with its views and accessors (4-byte aligned, as glTF asks)."""

    def __init__(self, gltf: g.GLTF2) -> None:
        self.gltf = gltf
        self.data = bytearray()
        self._inputs: dict[bytes, int] = {}

    def accessor(self, array: np.ndarray, kind: str, target: int | None = None,
                 bounds: bool = False) -> int:
        array = np.ascontiguousarray(array)
        component = {np.dtype(np.uint32): g.UNSIGNED_INT, np.dtype(np.uint16): g.UNSIGNED_SHORT}.get(
            array.dtype, g.FLOAT)
        self.data += b"\0" * (-len(self.data) % 4)
        view = g.BufferView(buffer=0, byteOffset=len(self.data), byteLength=array.nbytes, target=target)
        self.data += array.tobytes()
        self.gltf.bufferViews.append(view)
        flat = array.reshape(len(array), -1)
        acc = g.Accessor(bufferView=len(self.gltf.bufferViews) - 1, componentType=component,
                         count=len(array), type=kind)
        if bounds:
            acc.min = [float(v) for v in flat.min(axis=0)]
            acc.max = [float(v) for v in flat.max(axis=0)]
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def times(self, times: np.ndarray) -> int:
        """A key-time accessor, shared by every track with the same times."""
        strict = strictly_increasing(times)
        key = strict.tobytes()
        if key not in self._inputs:
            self._inputs[key] = self.accessor(strict, g.SCALAR, bounds=True)
        return self._inputs[key]


def strictly_increasing(times: np.ndarray) -> np.ndarray:
    """float32 seconds, each repeated time moved to the next float32 above the one before."""
    out = np.asarray(times, dtype=np.float32).copy()
    for i in range(1, len(out)):
        if out[i] <= out[i - 1]:
            out[i] = np.nextafter(out[i - 1], np.float32(np.inf))
    return out


def _xyzw(rotations: np.ndarray) -> np.ndarray:
    q = np.asarray(rotations, dtype=np.float64)[:, [1, 2, 3, 0]]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q.astype(np.float32)


def _field(node: Node | None, name: str, default: list[float]) -> list[float]:
    value = node.get(name) if node is not None else None
    if isinstance(value, Values) and len(value.items) == len(default):
        try:
            return [float(v) for v in value.items]
        except (TypeError, ValueError):
            pass
    return default


def _axis_angle_xyzw(axis_angle) -> list[float]:
    x, y, z, angle = (float(v) for v in axis_angle)
    norm = float(np.sqrt(x * x + y * y + z * z))
    if norm < 1e-12 or abs(angle) < 1e-12:
        return [0.0, 0.0, 0.0, 1.0]
    s = np.sin(angle / 2) / norm
    return [float(x * s), float(y * s), float(z * s), float(np.cos(angle / 2))]


def _rest_translation(humanoid: Humanoid, joint: Joint) -> np.ndarray:
    own = np.asarray(_field(joint.node, "translation", [0.0, 0.0, 0.0]))
    parent = humanoid.joints.get(joint.parent) if joint.parent else None
    base = np.asarray(parent.center, float) if parent is not None else np.zeros(3)
    return own + np.asarray(joint.center, float) - base


def build(humanoid, animations: list[Animation], warnings: list[Diagnostic], scene: Scene | None = None) -> g.GLTF2:
    """The glTF document for one humanoid (or a cast of several, avatar/cast.py) and its clips.

    A cast gives one subtree per member under its own body node, placed as
    its Humanoid node places it, and each clip animates every member from
    the clip's per-member tracks (`Animation.cast`). Given the `scene` the
    humanoid's nodes are in, one humanoid's nodes and meshes come from the
    memo of an earlier build with the same content (`gltf_body.py`)."""
    gltf = body_memo.Document(asset=g.Asset(version="2.0", generator=GENERATOR), scene=0)
    buf = _Buffer(gltf)
    members = dict(humanoid.members) if hasattr(humanoid, "members") else {None: humanoid}
    bodies, indexes, bones = [], {}, {}
    body, key = body_memo.lookup(scene, humanoid) if None in members else (None, None)
    if body is not None:  # the avatar's nodes and meshes as an earlier build made them
        bodies.append(0)
        indexes[None], bones = body.fill(gltf, buf)
    for name, member in members.items() if body is None else ():
        bodies.append(len(gltf.nodes))
        mark = len(warnings)
        indexes[name] = _skeleton(gltf, member)
        _meshes(gltf, buf, member, indexes[name], warnings)
        by_canonical = {j.canonical: n for n, j in member.joints.items()}
        for bone, canonical in human_bones([j.canonical for j in member.joints.values()]).items():
            bones.setdefault(bone if name is None else f"{name}:{bone}",
                             {"node": indexes[name][by_canonical[canonical]]})
        if name is None and len(warnings) == mark:  # an avatar with losses is built afresh, its warnings too
            body_memo.keep(key, gltf, buf, indexes[name], bones)
    for animation in animations:
        clips = {key: animation.cast.get(key, animation) if key is not None else animation for key in members}
        _animation(gltf, buf, members, clips, indexes, bodies, animation)
    first = next(iter(members.values()))
    gltf.scenes.append(g.Scene(name=first.name or "Humanoid", nodes=bodies, extras={
        "hanim": {"humanoid": first.name, "version": first.version,
                  **({"cast": [k for k in members]} if None not in members else {})},
        "vrm": {"specVersion": "1.0", "humanBones": bones},
    }))
    gltf.buffers.append(g.Buffer(byteLength=len(buf.data)))
    gltf.set_binary_blob(bytes(buf.data))
    return gltf


def _skeleton(gltf: g.GLTF2, humanoid: Humanoid) -> dict[str, int]:
    """The body node and one node per joint, in the avatar's hierarchy; joint name -> node index."""
    body = len(gltf.nodes)
    gltf.nodes.append(g.Node(name=humanoid.name or "Humanoid",
                             translation=[float(v) for v in humanoid.translation],
                             rotation=_axis_angle_xyzw(humanoid.rotation),
                             scale=[float(v) for v in humanoid.scale]))
    index: dict[str, int] = {}
    for name, joint in humanoid.joints.items():
        index[name] = len(gltf.nodes)
        gltf.nodes.append(g.Node(
            name=name, translation=[float(v) for v in _rest_translation(humanoid, joint)],
            rotation=_axis_angle_xyzw(_field(joint.node, "rotation", [0.0, 0.0, 1.0, 0.0])),
            extras={"hanim": joint.canonical}))
    for name, joint in humanoid.joints.items():
        parent = index[joint.parent] if joint.parent in index else body
        gltf.nodes[parent].children.append(index[name])
    return index


def _meshes(gltf: g.GLTF2, buf: _Buffer, humanoid: Humanoid, index: dict[str, int],
            warnings: list[Diagnostic]) -> None:
    """Each segment's Shapes as child nodes of its joint's node, one glTF mesh per Shape (USEs share it)."""
    cache = ShapeCache(warnings)
    writer = _MeshWriter(gltf, buf)
    for segment in humanoid.segments.values():
        if segment.node is None or segment.joint not in humanoid.joints:
            continue
        joint = humanoid.joints[segment.joint]
        for k, placed in enumerate(segment_shapes(segment.node, joint.center, cache)):
            node = g.Node(name=f"{segment.name}_shape{k + 1}" if k else segment.name)
            parts = trs(placed.matrix)
            if parts is None:
                node.mesh = writer.mesh(bake(placed), None)
            else:
                node.mesh = writer.mesh(placed.mesh, id(placed.shape))
                translation, rotation, scale = parts
                if not np.allclose(translation, 0):
                    node.translation = translation
                if not np.allclose(rotation, [0, 0, 0, 1]):
                    node.rotation = rotation
                if not np.allclose(scale, 1):
                    node.scale = scale
            if node.mesh is None:
                continue
            gltf.nodes[index[segment.joint]].children.append(len(gltf.nodes))
            gltf.nodes.append(node)
    cache.report()
    skin = humanoid.node.get("skin") if humanoid.node is not None else None
    if skin is not None and getattr(skin, "nodes", [skin]):
        warnings.append(warning("the humanoid's skin (a skinned mesh) is not converted to glTF; "
                                "only segment geometry is", humanoid.span))


class _MeshWriter:
    """glTF meshes and materials, each written once."""

    def __init__(self, gltf: g.GLTF2, buf: _Buffer) -> None:
        self.gltf, self.buf = gltf, buf
        self._meshes: dict[int, int] = {}
        self._materials: dict[tuple, int] = {}

    def mesh(self, mesh: Mesh, key: int | None) -> int | None:
        if key is not None and key in self._meshes:
            return self._meshes[key]
        if not len(mesh.indices):
            return None
        buf = self.buf
        primitive = g.Primitive(
            attributes=g.Attributes(
                POSITION=buf.accessor(mesh.positions, g.VEC3, g.ARRAY_BUFFER, bounds=True),
                NORMAL=buf.accessor(mesh.normals, g.VEC3, g.ARRAY_BUFFER)),
            indices=buf.accessor(mesh.indices.reshape(-1), g.SCALAR, g.ELEMENT_ARRAY_BUFFER),
            material=self.material(mesh))
        self.gltf.meshes.append(g.Mesh(primitives=[primitive]))
        number = len(self.gltf.meshes) - 1
        if key is not None:
            self._meshes[key] = number
        return number

    def material(self, mesh: Mesh) -> int:
        key = (mesh.color, mesh.roughness, mesh.double_sided)
        if key not in self._materials:
            self._materials[key] = len(self.gltf.materials)
            self.gltf.materials.append(g.Material(
                pbrMetallicRoughness=g.PbrMetallicRoughness(
                    baseColorFactor=list(mesh.color), metallicFactor=0.0, roughnessFactor=mesh.roughness),
                doubleSided=mesh.double_sided,
                alphaMode=g.BLEND if mesh.color[3] < 1.0 else g.OPAQUE))
        return self._materials[key]


def _animation(gltf: g.GLTF2, buf: _Buffer, members: dict, clips: dict, indexes: dict, bodies: list[int],
               animation: Animation) -> None:
    out = g.Animation(name=animation.name, extras={
        "duration": float(animation.duration),
        "captions": [{"start": c.start, "end": c.end, "text": c.text} for c in animation.captions]})

    def channel(node: int, path: str, times: np.ndarray, values: np.ndarray, kind: str) -> None:
        out.samplers.append(g.AnimationSampler(input=buf.times(times), output=buf.accessor(values, kind),
                                               interpolation=g.ANIM_LINEAR))
        out.channels.append(g.AnimationChannel(sampler=len(out.samplers) - 1,
                                               target=g.AnimationChannelTarget(node=node, path=path)))

    for body, (key, humanoid) in zip(bodies, members.items()):
        clip, index = clips[key], indexes[key]
        for name, track in clip.tracks.items():
            if name in index:
                channel(index[name], "rotation", track.times, _xyzw(track.rotations), g.VEC4)
        if clip.translation is not None:
            channel(body, "translation", clip.translation.times, clip.translation.positions.astype(np.float32),
                    g.VEC3)
        if clip.body_rotation is not None:
            channel(body, "rotation", clip.body_rotation.times, _xyzw(clip.body_rotation.rotations), g.VEC4)
        root = humanoid.root
        if clip.root_translation is not None and root is not None:
            shifted = clip.root_translation.positions + np.asarray(root.center, float)
            channel(index[root.name], "translation", clip.root_translation.times, shifted.astype(np.float32),
                    g.VEC3)
    if out.channels:
        gltf.animations.append(out)
