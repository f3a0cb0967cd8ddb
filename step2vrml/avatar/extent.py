"""A humanoid's segment geometry in, the points of its rest shape out: the sole height (the floor) and each foot's heel and toe.

H-Anim 1.1 and 2.0 segments are drawn in humanoid coordinates at rest
(joints carry only a center), so the Coordinate points under a segment are
where the skin is at rest. Transforms nested inside a segment are applied
(translation, rotation, scale about their center); `USE`d geometry is
followed once. Avatars without coordinate geometry (boxes, spheres) give no
points, and the callers fall back to the joint centers.
"""

from __future__ import annotations

import numpy as np

from ..motion import quat
from .model import Humanoid
from .scene import Node, NodeList, Use, Values

MAX_POINTS = 2_000_000  # a bound on what one avatar's skin may hold


def _floats(node: Node, name: str, default: list[float]) -> list[float]:
    value = node.fields.get(name)
    return value.floats() if isinstance(value, Values) and value.items else default


def _transform(node: Node, points: np.ndarray) -> np.ndarray:
    """Points of a Transform's children, expressed in the Transform's parent frame."""
    t = np.array(_floats(node, "translation", [0.0, 0.0, 0.0])[:3])
    c = np.array(_floats(node, "center", [0.0, 0.0, 0.0])[:3])
    s = np.array(_floats(node, "scale", [1.0, 1.0, 1.0])[:3])
    r = _floats(node, "rotation", [0.0, 0.0, 1.0, 0.0])[:4]
    q = quat.from_axis_angle(r[:3], r[3]) if np.linalg.norm(r[:3]) > 0 else quat.identity()
    m = quat.to_matrix(q)
    return t + c + ((points - c) * s) @ m.T


def points_under(node: Node | Use | None, seen: set[int] | None = None, skip_joints: bool = True) -> np.ndarray:
    """(n, 3) Coordinate points under a node, in the node's frame (joints below it left out)."""
    seen = set() if seen is None else seen
    if isinstance(node, Use):
        node = node.node
    if not isinstance(node, Node) or id(node) in seen:
        return np.empty((0, 3))
    seen.add(id(node))
    if skip_joints and node.type in ("Joint", "HAnimJoint") and len(seen) > 1:
        return np.empty((0, 3))
    parts = []
    if node.type in ("Coordinate", "HAnimCoordinate") or "point" in node.fields and node.type.endswith("Coordinate"):
        pts = _floats(node, "point", [])
        if pts:
            parts.append(np.asarray(pts[: len(pts) // 3 * 3], dtype=float).reshape(-1, 3))
    for value in node.fields.values():
        children = value.nodes if isinstance(value, NodeList) else [value] if isinstance(value, (Node, Use)) else []
        for child in children:
            sub = points_under(child, seen, skip_joints)
            if len(sub):
                parts.append(sub)
        if sum(len(p) for p in parts) > MAX_POINTS:
            break
    out = np.vstack(parts) if parts else np.empty((0, 3))
    return _transform(node, out) if node.type == "Transform" and len(out) else out


def segment_points(humanoid: Humanoid, joint_names: list[str], cache: dict | None = None) -> np.ndarray:
    """(n, 3) rest points of the segments the named joints carry, humanoid coordinates.

    `cache` (a dict the caller keeps for one humanoid) holds each segment's points once read, for a
    caller that asks for overlapping sets of joints (the gait's legs: each foot, its rigid part, both)."""
    wanted = set(joint_names)
    cache = {} if cache is None else cache
    parts = []
    for name, seg in humanoid.segments.items():
        if seg.joint in wanted and seg.node is not None:
            if name not in cache:
                cache[name] = points_under(seg.node)
            parts.append(cache[name])
    parts = [p for p in parts if len(p)]
    return np.vstack(parts) if parts else np.empty((0, 3))


def foot_joints(humanoid: Humanoid, side: str) -> list[str]:
    """The `name`s of the side's ankle ("l"/"r") and every joint below it (the foot)."""
    ankle = humanoid.joint(f"{side}_ankle")
    out, stack = [], [ankle.name] if ankle is not None else []
    while stack:
        name = stack.pop()
        out.append(name)
        stack.extend(humanoid.joints[name].children)
    return out


def sole_height(humanoid: Humanoid, cache: dict | None = None) -> float:
    """The lowest point of the feet at rest (y, humanoid coordinates): where the floor goes.

    The feet's skin when the avatar draws them with coordinate geometry (the
    rest of the body may hang lower in odd files: a cape, a stray vertex),
    else the lowest joint center or site less 2 cm of sole. `cache`: as for `segment_points`.
    """
    pts = segment_points(humanoid, foot_joints(humanoid, "l") + foot_joints(humanoid, "r"), cache)
    if len(pts):
        return float(np.min(pts[:, 1]))
    ys = [float(j.center[1]) for j in humanoid.joints.values()] + [float(s.position[1]) for s in humanoid.sites.values()]
    return min(ys) - 0.02 if ys else 0.0
