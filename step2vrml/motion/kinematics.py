"""Forward kinematics: a Humanoid at rest plus a pose (local joint rotations) in, world rotations, positions and segment directions out.

H-Anim joints are nested Transforms whose `center` is given in humanoid
coordinates at rest, and every joint's frame at rest is aligned with the
humanoid's (+Z front, +Y up, +X left). A joint's local rotation turns it
about its own center, in its parent's frame, so a point p carried by joint j
lands at   P_j(p) = P_parent(c_j) + W_parent * L_j * (p - c_j),
with W = the product of the local rotations from the root down (root first).
The body transform (the Humanoid node's translation and rotation about the
humanoid origin) goes on top of everything.
"""

from __future__ import annotations

import numpy as np

from ..avatar.model import Humanoid, Joint
from ..diagnostics import did_you_mean, fail
from . import quat

Pose = dict[str, np.ndarray]  # joint `name` (as in the file) -> local rotation (4,) w x y z; missing = identity

UP = np.array([0.0, 1.0, 0.0])


def resolve_joint(humanoid: Humanoid, name: str) -> Joint:
    """The joint a name means (file, H-Anim 1.1/2.0 name or alias); StepError with a did-you-mean if none."""
    joint = humanoid.joint(name)
    if joint is None:
        names = humanoid.script_names() or list(humanoid.joints)
        raise fail(f"humanoid '{humanoid.name}' has no joint '{name}'{did_you_mean(name, names)}")
    return joint


def _local(pose: Pose | None, name: str) -> np.ndarray:
    if pose is None or name not in pose:
        return quat.identity()
    return np.asarray(pose[name], dtype=float)


def _check_pose(humanoid: Humanoid, pose: Pose | None) -> None:
    # A pose is built by the evaluator from resolved names; a stray key is a bug upstream.
    for name in pose or ():
        if name not in humanoid.joints:
            raise ValueError(f"pose names joint {name!r}, which humanoid {humanoid.name!r} does not have")


def world_rotations(humanoid: Humanoid, pose: Pose | None = None) -> dict[str, np.ndarray]:
    """Each joint's accumulated rotation W_j = L_root * ... * L_parent * L_j (humanoid frame), by `name`."""
    _check_pose(humanoid, pose)
    out: dict[str, np.ndarray] = {}

    def visit(name: str) -> np.ndarray:
        if name not in out:
            parent = humanoid.joints[name].parent
            base = visit(parent) if parent is not None else quat.identity()
            out[name] = quat.normalize(quat.mul(base, _local(pose, name)))
        return out[name]

    for name in humanoid.joints:
        visit(name)
    return out


def _positions_in_body(humanoid: Humanoid, pose: Pose | None, rots: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Joint centers in the humanoid frame after the pose (no body transform)."""
    out: dict[str, np.ndarray] = {}

    def visit(name: str) -> np.ndarray:
        if name not in out:
            joint = humanoid.joints[name]
            center = np.asarray(joint.center, dtype=float)
            if joint.parent is None:
                out[name] = center.copy()  # a root turns about its own center
            else:
                parent = humanoid.joints[joint.parent]
                offset = center - np.asarray(parent.center, dtype=float)
                out[name] = visit(joint.parent) + quat.rotate(rots[joint.parent], offset)
        return out[name]

    for name in humanoid.joints:
        visit(name)
    return out


def _body_transform(points: dict[str, np.ndarray], body_translation, body_rotation, root_translation):
    t = np.asarray(body_translation, dtype=float).reshape(3)
    r = quat.identity() if body_rotation is None else np.asarray(body_rotation, dtype=float)
    shift = np.asarray(root_translation, dtype=float).reshape(3)
    return {k: t + quat.rotate(r, p + shift) for k, p in points.items()}


def world_positions(
    humanoid: Humanoid,
    pose: Pose | None = None,
    body_translation=(0.0, 0.0, 0.0),
    body_rotation=None,
    root_translation=(0.0, 0.0, 0.0),
) -> dict[str, np.ndarray]:
    """Each joint center's (3,) position after the pose, by `name`.

    `root_translation` is HumanoidRoot's translation (inside the body frame);
    `body_translation` / `body_rotation` (w x y z, about the humanoid origin;
    None = identity) are the Humanoid node's, so the default is humanoid coordinates.
    """
    rots = world_rotations(humanoid, pose)
    points = _positions_in_body(humanoid, pose, rots)
    return _body_transform(points, body_translation, body_rotation, root_translation)


def chain_from_root(humanoid: Humanoid, name: str) -> list[str]:
    """The joint names from the root down to `name` (a joint's position depends on these joints only)."""
    chain = [name]
    while humanoid.joints[chain[-1]].parent is not None:
        chain.append(humanoid.joints[chain[-1]].parent)
    return chain[::-1]


def joint_world_position(
    humanoid: Humanoid,
    pose: Pose | None,
    name: str,
    body_translation=(0.0, 0.0, 0.0),
    body_rotation=None,
    root_translation=(0.0, 0.0, 0.0),
) -> np.ndarray:
    """`world_positions(...)[name]`, computed along the joint's chain to the root only (the same arithmetic)."""
    _check_pose(humanoid, pose)
    chain = chain_from_root(humanoid, name)
    rot = quat.identity()
    point = None
    for i, joint_name in enumerate(chain):
        joint = humanoid.joints[joint_name]
        center = np.asarray(joint.center, dtype=float)
        if i == 0:
            point = center.copy()
        else:
            offset = center - np.asarray(humanoid.joints[chain[i - 1]].center, dtype=float)
            point = point + quat.rotate(rot, offset)  # rot is the parent's world rotation
        rot = quat.normalize(quat.mul(rot, _local(pose, joint_name)))
    return _body_transform({name: point}, body_translation, body_rotation, root_translation)[name]


def site_position(
    humanoid: Humanoid,
    pose: Pose | None,
    site_name: str,
    body_translation=(0.0, 0.0, 0.0),
    body_rotation=None,
    root_translation=(0.0, 0.0, 0.0),
) -> np.ndarray:
    """(3,) position of a site after the pose; it moves rigidly with the joint that carries its segment."""
    site = humanoid.sites.get(site_name)
    if site is None:
        raise fail(f"humanoid '{humanoid.name}' has no site '{site_name}'{did_you_mean(site_name, humanoid.sites)}")
    rest = np.asarray(site.position, dtype=float)
    if site.joint is None or site.joint not in humanoid.joints:
        point = rest  # a site outside any joint stays where the body frame puts it
    else:
        rots = world_rotations(humanoid, pose)
        centers = _positions_in_body(humanoid, pose, rots)
        joint = humanoid.joints[site.joint]
        point = centers[site.joint] + quat.rotate(rots[site.joint], rest - np.asarray(joint.center, dtype=float))
    return _body_transform({"p": point}, body_translation, body_rotation, root_translation)["p"]


def rest_direction(humanoid: Humanoid, joint_name: str) -> tuple[np.ndarray, str]:
    """(unit rest direction of the segment a joint carries, where it came from).

    The source is "model" when the avatar defines it (toward the child joint or
    the `_tip` site); otherwise the segment is taken to continue its chain:
    "parent", the direction from the parent's center to this joint's center;
    and for a root with nothing to go by, "up" (+Y), the spine's way. The
    evaluator should warn when the source is not "model".
    """
    joint = resolve_joint(humanoid, joint_name)
    if joint.rest_direction is not None:
        d = np.asarray(joint.rest_direction, dtype=float)
        n = float(np.linalg.norm(d))
        if n > quat.EPS:
            return d / n, "model"
    if joint.parent is not None:
        d = np.asarray(joint.center, dtype=float) - np.asarray(humanoid.joints[joint.parent].center, dtype=float)
        n = float(np.linalg.norm(d))
        if n > 1e-6:
            return d / n, "parent"
    return UP.copy(), "up"


def segment_direction(
    humanoid: Humanoid, pose: Pose | None, joint_name: str, fallback: bool = False
) -> np.ndarray | None:
    """World (humanoid-frame) direction of the segment a joint carries: its rest direction turned by W_j.

    None when the avatar does not define the rest direction, unless
    `fallback` asks for the `rest_direction` substitute.
    """
    joint = resolve_joint(humanoid, joint_name)
    if joint.rest_direction is None and not fallback:
        return None
    d, _ = rest_direction(humanoid, joint.name)
    return quat.rotate(world_rotations(humanoid, pose)[joint.name], d)


def local_rotation_for_direction(
    humanoid: Humanoid, joint_name: str, target_dir, pose: Pose | None = None
) -> np.ndarray:
    """(4,) local rotation making the joint's segment point along `target_dir`, read in the parent's rest frame.

    This is the shortest arc from the rest direction (see `rest_direction`)
    to the target, independent of the ancestors' current rotations: the
    thesis's semantics, where `turn(H, l_elbow, front, T)` points the forearm
    front only while the shoulder is at rest. The pose matters only for a
    half-turn (target opposite the rest direction), which has no unique
    shortest arc: it then swings through the side the joint is currently
    turned to, so raising a forward-held arm to `up` keeps going forward;
    from rest it swings through the front (`quat.between`).
    """
    joint = resolve_joint(humanoid, joint_name)
    target = np.asarray(target_dir, dtype=float).reshape(3)
    if not np.all(np.isfinite(target)) or np.linalg.norm(target) < quat.EPS:
        raise fail(f"cannot turn '{joint_name}' toward a zero-length direction {target.tolist()}")
    rest, _ = rest_direction(humanoid, joint.name)
    hint = None
    if pose is not None and joint.name in pose:
        hint = quat.rotate(np.asarray(pose[joint.name], dtype=float), rest)
        if abs(float(np.dot(hint, rest))) > 1.0 - 1e-9:
            hint = None  # current direction on the rest line: no side to prefer
    return quat.between(rest, target, hint=hint)
