"""An avatar's humanoid and evaluated clips in; a BVH motion-capture file out (`--format bvh`): the joint hierarchy, then frames sampled from the tracks.

BVH's conventions live here and nowhere else:

- units: centimetres (BVH has no unit field; centimetres are what
  MotionBuilder and most motion-capture data use), Y up, the humanoid
  facing +Z, as in H-Anim;
- the hierarchy is the avatar's own (its joint names, `_` for any character
  BVH cannot hold); a joint's OFFSET is its centre minus its parent's
  centre; a joint without child joints ends in an `End Site` one segment
  length along its rest direction;
- the root (HumanoidRoot) has OFFSET 0 and six channels, `Xposition
  Yposition Zposition Zrotation Xrotation Yrotation`: its centre's position
  in the world and its world rotation (the body's travel and turn
  composed in); every other joint has `Zrotation Xrotation Yrotation`;
- Euler angles in degrees, ZXY: the joint's rotation matrix is
  R = Rz(z) Rx(x) Ry(y), applied to a vector in the order the channels are
  listed (Z outermost). Decomposition: x = asin(R21), y = atan2(-R20, R22),
  z = atan2(-R01, R11); at gimbal lock (|cos x| ~ 0) y = 0;
- frames every 1/fps seconds from 0 to the clip's end (`--fps`, 30 by
  default), sampled the way a player interpolates (`motion/sample.py`).

BVH holds one motion: with several clips the first is written and a warning
says so. World objects and captions have no place in BVH and are left out.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..avatar.model import Humanoid
from ..avatar.scene import Scene
from ..diagnostics import Diagnostic, warning
from ..motion import quat
from ..motion.sample import sample_positions, sample_rotations
from ..motion.tracks import Animation
from .common import EmitOptions, baked_list, number

SUFFIX = ".bvh"
CM = 100.0  # BVH units per metre
ANGLE_DECIMALS = 4
POSITION_DECIMALS = 3


def emit(scene: Scene | None, humanoid: Humanoid, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    clips = baked_list(animations)
    if hasattr(humanoid, "members"):  # a cast (avatar/cast.py): BVH has one skeleton
        first = next(iter(humanoid.members))
        if warnings is not None and len(humanoid.members) > 1:
            warnings.append(warning(f"BVH holds one skeleton: writing '{first}', leaving out "
                                    f"{', '.join(repr(n) for n in list(humanoid.members)[1:])}"))
        clips = [c.cast.get(first, c) for c in clips]
        humanoid = humanoid.members[first]
    if len(clips) > 1 and warnings is not None:
        warnings.append(warning(f"BVH holds one motion: writing clip '{clips[0].name}', leaving out "
                                f"{', '.join(repr(c.name) for c in clips[1:])}"))
    root = humanoid.root
    if root is None:
        raise ValueError("the humanoid has no joints")
    names = bvh_names(humanoid)
    lines = ["HIERARCHY"]
    order: list[str] = []
    _hierarchy(humanoid, root.name, names, 0, lines, order)
    frames = frame_values(humanoid, clips[0], order, options.fps)
    lines += ["MOTION", f"Frames: {len(frames)}", f"Frame Time: {1.0 / options.fps:.6f}"]
    decimals = [POSITION_DECIMALS] * 3 + [ANGLE_DECIMALS] * (frames.shape[1] - 3)
    # each distinct (value, decimals) is formatted once: most repeat (the joints a clip leaves still)
    text: dict[tuple[float, int], str] = {}
    for row in frames.tolist():
        lines.append(" ".join([text.get(key) or text.setdefault(key, str(number(*key)))
                               for key in zip(row, decimals)]))
    return "\n".join(lines) + "\n"


def bvh_names(humanoid: Humanoid) -> dict[str, str]:
    """Joint `name` -> a BVH-safe name, unique."""
    out: dict[str, str] = {}
    taken: set[str] = set()
    for name in humanoid.joints:
        base = re.sub(r"[^A-Za-z0-9_]", "_", name) or "joint"
        safe, n = base, 1
        while safe in taken:
            n += 1
            safe = f"{base}_{n}"
        taken.add(safe)
        out[name] = safe
    return out


def _vec(v) -> str:
    return " ".join(str(number(c * CM, POSITION_DECIMALS)) for c in v)


def _hierarchy(humanoid: Humanoid, name: str, names: dict[str, str], depth: int,
               lines: list[str], order: list[str]) -> None:
    joint = humanoid.joints[name]
    pad = "\t" * depth
    order.append(name)
    if joint.parent is None:
        lines += [f"ROOT {names[name]}", "{", "\tOFFSET 0 0 0",
                  "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    else:
        offset = np.asarray(joint.center, float) - np.asarray(humanoid.joints[joint.parent].center, float)
        lines += [f"{pad}JOINT {names[name]}", f"{pad}{{", f"{pad}\tOFFSET {_vec(offset)}",
                  f"{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation"]
    children = [c for c in joint.children if c in humanoid.joints]
    for child in children:
        _hierarchy(humanoid, child, names, depth + 1, lines, order)
    if not children:
        tip = np.zeros(3)
        if joint.rest_direction is not None and joint.segment_length:
            tip = np.asarray(joint.rest_direction, float) * float(joint.segment_length)
        lines += [f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {_vec(tip)}", f"{pad}\t}}"]
    lines.append(f"{pad}}}")


def zxy_degrees(rotations: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions w x y z -> (n, 3) degrees (z, x, y) with R = Rz Rx Ry."""
    q = np.asarray(rotations, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    r00, r01 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z)
    r10, r11 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z)
    r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    ex = np.arcsin(np.clip(r21, -1.0, 1.0))
    free = np.hypot(r20, r22) > 1e-9
    # At gimbal lock (x = +-90 degrees) only z +- y is defined: y = 0 takes it all into z.
    ey = np.where(free, np.arctan2(-r20, r22), 0.0)
    ez = np.where(free, np.arctan2(-r01, r11), np.arctan2(r10, r00))
    return np.degrees(np.stack([ez, ex, ey], axis=1))


def frame_times(duration: float, fps: float) -> np.ndarray:
    count = int(math.floor(duration * fps + 1e-6)) + 1
    return np.arange(count) / fps


def frame_values(humanoid: Humanoid, animation: Animation, order: list[str], fps: float) -> np.ndarray:
    """(frames, 3 + 3 * joints): root position (cm), then z x y degrees of each joint in `order`."""
    at = frame_times(animation.duration, fps)
    n = len(at)
    root = humanoid.joints[order[0]]

    def rotations_of(name: str) -> np.ndarray:
        track = animation.tracks.get(name)
        if track is not None:
            return sample_rotations(track.times, track.rotations, at)
        return np.repeat(quat.identity()[None, :], n, axis=0)

    body_t = (sample_positions(animation.translation.times, animation.translation.positions, at)
              if animation.translation is not None else np.tile(np.asarray(humanoid.translation, float), (n, 1)))
    static_body = quat.from_axis_angle(humanoid.rotation[:3], humanoid.rotation[3]) \
        if np.linalg.norm(humanoid.rotation[:3]) > 1e-12 else quat.identity()
    body_r = (sample_rotations(animation.body_rotation.times, animation.body_rotation.rotations, at)
              if animation.body_rotation is not None else np.repeat(static_body[None, :], n, axis=0))
    shift = (sample_positions(animation.root_translation.times, animation.root_translation.positions, at)
             if animation.root_translation is not None else np.zeros((n, 3)))
    scale = np.asarray(humanoid.scale, float)
    centre = np.asarray(root.center, float)
    position = np.array([body_t[k] + quat.rotate(body_r[k], scale * (centre + shift[k])) for k in range(n)])
    root_world = np.array([quat.mul(body_r[k], r) for k, r in enumerate(rotations_of(root.name))])
    columns = [position * CM, zxy_degrees(root_world)]
    columns += [zxy_degrees(rotations_of(name)) for name in order[1:]]
    return np.hstack(columns)
