"""Two-link inverse kinematics (the thesis's `touch`, 2.4.4): limb lengths, rest directions and a target in, shoulder and elbow rotations out.

With upper length u, forearm length f and shoulder-to-target distance d, the
target is reachable iff |u - f| <= d <= u + f. The law of cosines gives the
angle alpha at the elbow between upper arm and forearm and the angle beta at
the shoulder between the upper arm and the target direction. The limb bends
in the plane through the shoulder, the target and a pole direction: the elbow
lies on the pole's side of the shoulder-target line. The thesis's plane, the
one spanned by the rest direction and the target direction (normal = their
cross product), is the default pole (the rest direction), so the shoulder
turns the shortest way and the elbow folds back toward where the arm hung.
Out of reach (d > u + f) the limb points straight at the target (alpha = pi,
beta = 0); too close (d < |u - f|) it folds as far as it can; d ~ 0 folds the
elbow fully and leaves the shoulder at rest (the thesis's alpha = beta = 0).
Rotations are local, H-Anim style: the shoulder's in its parent's rest frame,
the elbow's in the upper arm's rest frame, composing on top of the shoulder's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..avatar.model import Humanoid
from ..diagnostics import fail
from . import quat
from .kinematics import Pose, resolve_joint, site_position, world_positions, world_rotations

D_EPS = 1e-6  # metres: a target closer than this to the shoulder has no direction
LEFT_ARM = ("l_shoulder", "l_elbow", "l_wrist")
RIGHT_ARM = ("r_shoulder", "r_elbow", "r_wrist")
# Elbow pole for an explicit `reach(..., pole=ARM_POLE)`-style fixed plane,
# humanoid frame before the side sign: down, outward and a little back.
ARM_POLE = np.array([0.5, -1.0, -0.25])
# `reach`'s default swivel: the elbow at the lowest point of its circle about
# the shoulder-target line, turned this far out to its own side (the
# signing library's arm_rotations, gsl/signing.step, uses the same rule).
SWIVEL_OUT = np.radians(20.0)


@dataclass(frozen=True, eq=False)
class IKSolution:
    """One two-link solution; vectors are in the frame the target was given in."""

    shoulder_rotation: np.ndarray  # (4,) w x y z, local: in the shoulder's parent (rest) frame
    elbow_rotation: np.ndarray  # (4,) w x y z, local: in the upper arm's rest frame
    reachable: bool  # |u - f| <= d <= u + f
    distance: float  # d, metres, shoulder center to target
    elbow_angle: float  # radians the elbow bends away from straight (pi - alpha), in [0, pi]
    elbow_position: np.ndarray  # (3,) metres, where the elbow ends up
    end_position: np.ndarray  # (3,) metres, where the end effector ends up (== target when reachable)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(3)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < quat.EPS:
        raise ValueError(f"expected a non-zero finite vector, got {v.tolist()}")
    return v / n


def _angles(u: float, f: float, d: float) -> tuple[float, float]:
    """(alpha at the elbow, beta at the shoulder) by the law of cosines, clamped outside the reachable shell."""
    cos_a = (u * u + f * f - d * d) / (2.0 * u * f)
    cos_b = (u * u + d * d - f * f) / (2.0 * u * d)
    return float(np.arccos(np.clip(cos_a, -1.0, 1.0))), float(np.arccos(np.clip(cos_b, -1.0, 1.0)))


def _solve(a_vec, e_vec, to_elbow_parent, target, pole) -> IKSolution:
    """The solver, in the shoulder's parent frame with the shoulder center at the origin.

    a_vec: shoulder-to-elbow vector the shoulder's local rotation acts on;
    e_vec: elbow-to-end vector the elbow's local rotation acts on;
    to_elbow_parent: rotation from the shoulder's frame to the elbow's parent's
    (identity when the elbow is the shoulder's child); pole: elbow side.
    """
    u, f = float(np.linalg.norm(a_vec)), float(np.linalg.norm(e_vec))
    if u < quat.EPS or f < quat.EPS:
        raise ValueError("two-link IK needs non-zero upper and lower lengths")
    a_dir, e_dir = np.asarray(a_vec) / u, np.asarray(e_vec) / f
    target = np.asarray(target, dtype=float).reshape(3)
    d = float(np.linalg.norm(target))
    if d < D_EPS:
        aim, alpha, beta = a_dir, 0.0, 0.0  # no direction to aim at: keep the shoulder, fold the elbow
    else:
        aim = target / d
        alpha, beta = _angles(u, f, d)
    side = quat.perpendicular(aim, hint=pole)  # unit, perpendicular to aim, toward the elbow
    upper = np.cos(beta) * aim + np.sin(beta) * side
    phi = beta - np.pi + alpha  # forearm angle from aim, in the (aim, side) plane
    fore = np.cos(phi) * aim + np.sin(phi) * side
    shoulder = quat.between(a_dir, upper)
    frame = quat.mul(shoulder, to_elbow_parent)  # elbow's parent frame after the shoulder turns
    fore_local = quat.rotate(quat.conj(frame), fore)
    elbow = quat.between(e_dir, fore_local, hint=quat.rotate(quat.conj(frame), side))
    reachable = abs(u - f) - 1e-9 <= d <= u + f + 1e-9
    return IKSolution(
        shoulder_rotation=shoulder,
        elbow_rotation=elbow,
        reachable=bool(reachable),
        distance=d,
        elbow_angle=float(np.pi - alpha),
        elbow_position=u * upper,
        end_position=u * upper + f * fore,
    )


def two_link(
    shoulder,
    upper_len: float,
    fore_len: float,
    target,
    rest_dir,
    pole_hint=None,
    fore_rest_dir=None,
) -> IKSolution:
    """Solve a straight-at-rest two-link limb (both links along `rest_dir`, or the forearm along `fore_rest_dir`).

    `shoulder` and `target` are (3,) points in the shoulder's parent frame
    (humanoid coordinates when the ancestors are at rest); `pole_hint` picks
    the bending plane (default: the rest direction, the thesis's plane).
    Positions in the result are in the same frame.
    """
    shoulder = np.asarray(shoulder, dtype=float).reshape(3)
    rest = _unit(rest_dir)
    fore_rest = rest if fore_rest_dir is None else _unit(fore_rest_dir)
    pole = rest if pole_hint is None else np.asarray(pole_hint, dtype=float).reshape(3)
    sol = _solve(upper_len * rest, fore_len * fore_rest, quat.identity(), np.asarray(target, float) - shoulder, pole)
    return IKSolution(
        shoulder_rotation=sol.shoulder_rotation,
        elbow_rotation=sol.elbow_rotation,
        reachable=sol.reachable,
        distance=sol.distance,
        elbow_angle=sol.elbow_angle,
        elbow_position=shoulder + sol.elbow_position,
        end_position=shoulder + sol.end_position,
    )


def side_of(humanoid: Humanoid, shoulder_name: str) -> float:
    """+1 for a joint on the humanoid's left (+X), -1 on its right, 0 on the midline."""
    joint = resolve_joint(humanoid, shoulder_name)
    root = humanoid.root
    mid = 0.0 if root is None else float(root.center[0])
    return float(np.sign(float(joint.center[0]) - mid))


def default_pole(humanoid: Humanoid, shoulder_name: str) -> np.ndarray:
    """ARM_POLE with its x sign set by the side the shoulder is on (left +X, right -X, midline 0)."""
    side = side_of(humanoid, shoulder_name)
    return np.array([ARM_POLE[0] * side, ARM_POLE[1], ARM_POLE[2]])


def hanging_pole(aim, side: float) -> np.ndarray:
    """The elbow's side for a shoulder-to-target direction `aim` (humanoid frame): it hangs.

    The lowest point of the elbow's circle about `aim`, swung SWIVEL_OUT toward
    the arm's own side (`side` +1 left, -1 right). "Down" leans forward by
    aim_y^3 (nothing much within 40 degrees of level), so a hand straight
    above the shoulder puts the elbow forward and one straight below puts it
    back. Continuous in `aim` except straight behind the shoulder 56 degrees
    above or below level (a continuous pole must vanish somewhere; no hand
    goes there), where the out direction stands in.
    """
    aim = _unit(aim)
    down = np.array([0.0, -1.0, aim[1] ** 3])
    low = down - np.dot(down, aim) * aim
    n = float(np.linalg.norm(low))
    low = low / n if n > 1e-6 else np.array([side, 0.0, 0.0])
    out = np.array([side, 0.0, 0.0])
    out = out - np.dot(out, aim) * aim - np.dot(out, low) * low
    return _unit(low + np.tan(SWIVEL_OUT) * out)


def _descends(humanoid: Humanoid, child: str, ancestor: str) -> bool:
    name = humanoid.joints[child].parent
    while name is not None:
        if name == ancestor:
            return True
        name = humanoid.joints[name].parent
    return False


def reach(
    humanoid: Humanoid,
    pose: Pose | None = None,
    chain: tuple[str, str, str] = LEFT_ARM,
    target=None,
    *,
    end_site: str | None = None,
    pole=None,
) -> dict[str, np.ndarray]:
    """Local rotations {shoulder name: q, elbow name: q} putting the chain's end on `target`.

    `target` is a (3,) point in humanoid coordinates (transform world points
    by the body's translation and rotation first). The chain is (shoulder,
    elbow, wrist) joint names, any spelling `Humanoid.joint` accepts; the end
    effector is the wrist center, or `end_site` (a site carried below the
    elbow, e.g. a fingertip) as the current pose places it. Lengths come from
    the avatar's centers and the pose's current rotations of every other joint
    (a bent spine, a turned wrist) are respected. `pole` (humanoid frame)
    picks the bending plane; the default, `hanging_pole`, lets the elbow hang
    low and a little out -- right for arms; give (0, 0, 1) for a leg's knee.
    Returned keys are the joints' file `name`s.
    """
    if target is None:
        raise ValueError("reach() needs a target point")
    s_joint, e_joint, w_joint = (resolve_joint(humanoid, n) for n in chain)
    if not (_descends(humanoid, e_joint.name, s_joint.name) and _descends(humanoid, w_joint.name, e_joint.name)):
        raise fail(f"'{chain[0]}', '{chain[1]}', '{chain[2]}' is not a chain of joints from parent to child")
    pose = dict(pose or {})
    rots = world_rotations(humanoid, pose)
    points = world_positions(humanoid, pose)
    end = points[w_joint.name] if end_site is None else site_position(humanoid, pose, end_site)
    if end_site is not None and not _carried_below(humanoid, end_site, e_joint.name):
        raise fail(f"site '{end_site}' does not move with '{chain[1]}'")
    s_world, e_world = rots[s_joint.name], rots[e_joint.name]
    parent_rot = rots[s_joint.parent] if s_joint.parent is not None else quat.identity()
    e_parent_rot = rots[e_joint.parent]
    a_vec = quat.rotate(quat.conj(s_world), points[e_joint.name] - points[s_joint.name])
    e_vec = quat.rotate(quat.conj(e_world), end - points[e_joint.name])
    to_elbow_parent = quat.mul(quat.conj(s_world), e_parent_rot)
    into_parent = quat.conj(parent_rot)
    local_target = quat.rotate(into_parent, np.asarray(target, float).reshape(3) - points[s_joint.name])
    if pole is None:  # the hanging elbow, for the target's direction from the shoulder
        aim = np.asarray(target, float).reshape(3) - points[s_joint.name]
        pole_h = hanging_pole(aim, side_of(humanoid, s_joint.name)) if np.linalg.norm(aim) > D_EPS \
            else default_pole(humanoid, s_joint.name)
    else:
        pole_h = np.asarray(pole, float).reshape(3)
    sol = _solve(a_vec, e_vec, to_elbow_parent, local_target, quat.rotate(into_parent, pole_h))
    return {s_joint.name: sol.shoulder_rotation, e_joint.name: sol.elbow_rotation}


def _carried_below(humanoid: Humanoid, site_name: str, elbow: str) -> bool:
    joint = humanoid.sites[site_name].joint
    return joint is not None and joint in humanoid.joints and (joint == elbow or _descends(humanoid, joint, elbow))
