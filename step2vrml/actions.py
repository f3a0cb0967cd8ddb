"""The primitive actions: a primitive's arguments and the start time in, segments scheduled on the timeline and the end time out.

Semantics (decided for the whole team, see also evaluate.py and operators.py;
the arguments are read by arguments.py):
- `turn(H, J, Dir, T)`: a named direction turns J by the shortest arc taking
  its rest segment direction (the avatar's geometry) to the direction, read
  in the parent's rest frame (`motion.kinematics.local_rotation_for_direction`),
  so ancestors' rotations compose on top. A joint whose segment direction
  the avatar does not define (a root, a leaf with no `_tip` site) takes the
  direction from its parent toward it (or +Y for a root) as its rest
  direction, with a warning. `rotation(X, Y, Z, Angle)` is the local rotation
  itself (axis-angle, radians, right-handed, in the joint's rest frame).
  When the avatar gives both llimit and ulimit (X-Y-Z angles in the
  limitOrientation frame) and a target is outside them, the turn reaches
  the nearest allowed rotation (the nearest segment direction for a named
  direction; motion/limits.py), with a warning naming the joint, the asked
  and the reached direction in degrees, at the user's script line.
- `move(H, Part, Dir, T)` translates HumanoidRoot (also written `root`,
  `body`) inside the body frame; any other joint is not translated (warning;
  H-Anim joints keep their translation at zero) but the action takes its time.
- `move(H, Dir, T)` and `move_body(H, Dir, T)` move the whole body (the
  Humanoid node): `increment(X,Y,Z)` relative, `position(X,Y,Z)` absolute,
  both in world coordinates; a named direction moves BODY_STEP_M (0.7 m)
  along it, read in the body's current facing (`front` is the humanoid's own
  front after a `turn_body`). For HumanoidRoot a named direction moves
  MOVE_STEP_M (0.1 m) in the humanoid frame.
- `turn_body(H, Dir, T)`: a named direction yaws the body (about +Y) so its
  front faces the direction projected on the ground plane (absolute, not
  relative to the current facing); `rotation(...)` is the body's rotation itself.
- `wait(T)` lets T pass; `set_tempo(BPM)` changes the tempo for the actions
  evaluated after it and takes no time.
- `pose_reset(H[, T])`: every body joint (not a finger, not below skullbase)
  that is not at rest at that moment returns to rest over T (default
  `fast`); `finger_pose_reset`/`finger_reset` do the same for the finger
  joints; both take their time even when nothing moves.
- `speak(Text)` / `say(Text)` record a caption at the current time and take
  no time.
- Durations: a speed word (`fast` = 1 beat ...), a number of beats,
  `time(N, beat)`, `time(N, second)`, `time(N, millisecond)`; beats follow
  the tempo (set_tempo, and `--tempo N` on top: every beat scaled by 60/N).
  `path_part(T, K, N)`: key K (0 to N - 1) of a path of N keys lasting T in
  all (any duration above), the keys equally spaced along the path, one ease
  over the whole of it: the key lasts T (ease⁻¹((K+1)/N) − ease⁻¹(K/N)) and
  its motion plays that slice of the one ease (`motion.timing.path_part`),
  so a sequence of the N parts moves on through every key without stopping
  and eases only at the path's two ends (notation/realise.py writes them).
"""

from __future__ import annotations

import math
import re

import numpy as np

from .arguments import (Label, checked_position, joint_arg, label, named_direction, not_one, number,
                        path_part_of, rotation_arg, seconds, triple, unbound)
from .avatar.names import ROOT_ALIASES
from .diagnostics import fail
from .motion import quat
from .motion.directions import BODY_STEP_M, MOVE_STEP_M
from .motion.kinematics import local_rotation_for_direction, rest_direction
from .motion.limits import JointLimits, describe_direction, describe_rotation, nearest_allowed
from .step.syntax import Atom, Number, String, Struct, Term, Var, format_term, list_items

FINGER_RE = re.compile(r"^[lr]_(thumb|index|middle|ring|pinky)[0-3]$")
_TURN_DIRECTION_HELP = "a direction word (front, left_front2, ...) or rotation(X, Y, Z, Angle)"


# ---------------------------------------------------------------- channels and limits


# Channels of the selected humanoid: in a cast, keys and targets carry its prefix (agents.py).
def joint_channel(ev, joint):
    p = ev.agent.prefix
    return ev.timeline.channel(p + "joint:" + joint.name, "rotation", quat.identity(), p + joint.name)


def body_rotation(ev):
    p = ev.agent.prefix
    return ev.timeline.channel(p + "body_rotation", "rotation", ev.initial_body_rotation, p + "body")


def body_translation(ev):
    p = ev.agent.prefix
    return ev.timeline.channel(p + "body_translation", "position", ev.initial_body_translation, p + "body")


def root_translation(ev):
    p = ev.agent.prefix
    return ev.timeline.channel(p + "root_translation", "position", np.zeros(3), p + "root")


def limited(ev, joint, q: np.ndarray, asked_vec: np.ndarray | None, asked_name: str, span) -> np.ndarray:
    """q, or the nearest rotation the joint's llimit/ulimit allow (motion/limits.py), with a warning that
    names the joint, the asked and the reached direction in degrees (resolved values, never variables)."""
    lim = JointLimits.of(joint)
    if lim is None:
        return q
    rest = rest_direction(ev.humanoid, joint.name)[0] if asked_vec is not None else None
    reached = nearest_allowed(lim, q, rest)
    if reached is None:
        return q
    if asked_vec is not None:
        got = quat.rotate(reached, rest)
        off = math.degrees(math.acos(max(-1.0, min(1.0, float(np.dot(got, asked_vec))))))
        if off < 0.5:
            return reached  # the direction itself is reached: only the twist about the segment moved
        asked = f"{asked_name} ({describe_direction(asked_vec)})"
        what = describe_direction(got)
    else:
        off = math.degrees(quat.angle_between(reached, q))
        asked, what = describe_rotation(q), describe_rotation(reached)
    ev.warn(f"{joint.name}: asked {asked}, reached {what} ({off:.0f} degrees off; the avatar's joint limits "
            f"allow no nearer)", ev.user_span(span), ("limit", joint.name, asked, what))
    return reached


# ---------------------------------------------------------------- primitives


def _turn_target(ev, joint, term: Term, b, span, t: float) -> tuple[np.ndarray, np.ndarray | None]:
    """(the local rotation, the asked direction in the parent's rest frame or None for rotation(...))."""
    term = b.deref(term)
    where = term.span or span
    if isinstance(term, Atom):
        vec = named_direction(term, where)
        if joint is None:
            return quat.identity(), vec
        _, source = rest_direction(ev.humanoid, joint.name)
        if source != "model":
            ev.undefined_direction(joint, source, where)
        current = joint_channel(ev, joint).value_at(t)
        key = (joint.name, term.name, current.tobytes())  # scripts repeat their turns: solve each once
        q = ev.direction_cache.get(key)
        if q is None:
            q = ev.direction_cache[key] = local_rotation_for_direction(
                ev.humanoid, joint.name, vec, pose={joint.name: current})
        return q, vec
    q = rotation_arg(ev, term, b, where)
    if q is None:
        what = not_one(term)
        raise fail(f"expected {_TURN_DIRECTION_HELP}: {what}", where)
    return q, None


def turn(ev, args, span, t, b, depth):
    h, part, dir_term, dur_term = args
    name = Label(Struct("turn", args))
    dur = seconds(ev, dur_term, b, span)
    joint = joint_arg(ev, part, b, span, "turn")
    q, vec = _turn_target(ev, joint, dir_term, b, span, t)
    end = ev.check_end(t + dur, span)
    if joint is not None:
        named = b.deref(dir_term)
        q = limited(ev, joint, q, vec, named.name if isinstance(named, Atom) else "", span)
        ev.timeline.schedule(joint_channel(ev, joint), t, end, q, span, name, part=path_part_of(ev, dur_term, b, span))
    return end


def _move_target(ev, term: Term, b, span, current: np.ndarray, step: float, frame: np.ndarray) -> np.ndarray:
    term = b.deref(term)
    where = term.span or span
    if isinstance(term, Atom):
        return current + step * quat.rotate(frame, named_direction(term, where))
    if isinstance(term, Struct) and len(term.args) == 3 and term.functor in ("position", "increment"):
        v = triple(ev, term, b, where)
        return checked_position(v if term.functor == "position" else current + v, where)
    what = not_one(term)
    raise fail(f"expected a direction word, position(X, Y, Z) or increment(X, Y, Z): {what}", where)


def move_part(ev, args, span, t, b, depth):
    h, part, dir_term, dur_term = args
    name = Label(Struct("move", args))
    dur = seconds(ev, dur_term, b, span)
    part_term = b.deref(part)
    is_root = isinstance(part_term, Atom) and part_term.name in ROOT_ALIASES
    joint = None if is_root else joint_arg(ev, part, b, span, "move")
    if joint is not None and joint.parent is None:
        is_root = True
    end = ev.check_end(t + dur, span)
    if is_root:
        ch = root_translation(ev)
        target = _move_target(ev, dir_term, b, span, ch.value_at(t), MOVE_STEP_M, quat.identity())
        ev.timeline.schedule(ch, t, end, target, span, name, part=path_part_of(ev, dur_term, b, span))
    else:
        _move_target(ev, dir_term, b, span, np.zeros(3), MOVE_STEP_M, quat.identity())  # still checked
        if joint is not None:
            ev.warn(f"only the whole body or HumanoidRoot can be moved; '{joint.name}' is not translated", span)
    return end


def move_body(ev, args, span, t, b, depth):
    h, dir_term, dur_term = args
    name = Label(Struct("move_body", args))
    dur = seconds(ev, dur_term, b, span)
    ch = body_translation(ev)
    facing = body_rotation(ev).value_at(t)
    target = _move_target(ev, dir_term, b, span, ch.value_at(t), BODY_STEP_M, facing)
    end = ev.check_end(t + dur, span)
    ev.timeline.schedule(ch, t, end, target, span, name, part=path_part_of(ev, dur_term, b, span))
    return end


def turn_body(ev, args, span, t, b, depth):
    h, dir_term, dur_term = args
    name = Label(Struct("turn_body", args))
    dur = seconds(ev, dur_term, b, span)
    term = b.deref(dir_term)
    where = term.span or span
    if isinstance(term, Atom):
        vec = named_direction(term, where)
        if math.hypot(vec[0], vec[2]) < 1e-9:
            raise fail(f"turn_body turns the body about the vertical only: '{term.name}' has no horizontal part",
                       where)
        q = quat.from_axis_angle((0.0, 1.0, 0.0), math.atan2(vec[0], vec[2]))
    else:
        q = rotation_arg(ev, term, b, where)
        if q is None:
            what = not_one(term)
            raise fail(f"expected {_TURN_DIRECTION_HELP}: {what}", where)
    end = ev.check_end(t + dur, span)
    ev.timeline.schedule(body_rotation(ev), t, end, q, span, name, part=path_part_of(ev, dur_term, b, span))
    return end


def wait(ev, args, span, t, b, depth):
    return ev.check_end(t + seconds(ev, args[0], b, span), span)


def set_tempo(ev, args, span, t, b, depth):
    bpm = number(ev, args[0], b, span, "the tempo")
    if bpm <= 0:
        raise fail(f"the tempo must be a positive number of beats per minute, not {bpm:g}", span)
    old = ev.tempo_bpm
    ev.tempo_bpm = bpm

    def undo() -> None:
        ev.tempo_bpm = old

    ev.timeline.on_undo(undo)
    return t


def is_finger(joint) -> bool:
    return bool(FINGER_RE.match(joint.canonical) or FINGER_RE.match(joint.name))


def _reset(ev, args, span, t, b, joints, what: str) -> float:
    dur = seconds(ev, args[1], b, span) if len(args) > 1 else seconds(ev, Atom("fast"), b, span)
    part = path_part_of(ev, args[1], b, span) if len(args) > 1 else None
    end = ev.check_end(t + dur, span)
    for joint in joints:
        ch = ev.timeline.channels.get(ev.agent.prefix + "joint:" + joint.name)
        if ch is not None and quat.angle_between(ch.value_at(t), quat.identity()) > 1e-9:
            ev.timeline.schedule(ch, t, end, quat.identity(), span, what, part=part)
    return end


def pose_reset(ev, args, span, t, b, depth):
    return _reset(ev, args, span, t, b, ev.body_joints, "pose_reset")


def finger_reset(ev, args, span, t, b, depth):
    return _reset(ev, args, span, t, b, ev.finger_joints, "finger_reset")


def speak(ev, args, span, t, b, depth):
    term = b.deref(args[-1])
    if isinstance(term, String):
        text = term.value
    elif isinstance(term, Atom):
        text = term.name
    elif isinstance(term, Number):
        text = format_term(term)
    elif isinstance(term, Var):
        raise fail(unbound("the text to speak", term), term.span or span)
    else:
        raise fail(f"the text to speak must be a string, an atom or a number, not '{label(term)}'",
                   term.span or span)
    if ev.is_cast and len(args) == 2:
        text = f"{ev.agent.name}: {text}"  # a dialogue's subtitles say who signs (agents.py)
    ev.timeline.caption(t, text, span)
    return t


def par_turn(ev, args, span, t, b, depth):
    h, dirs, dur = args
    items, tail = list_items(b.resolve(dirs))
    if tail != Atom("[]"):
        raise fail("par_turn expects a list of body_direction(Joint, Direction)", span)
    end = t
    for item in items:
        if not (isinstance(item, Struct) and item.functor == "body_direction" and len(item.args) == 2):
            raise fail(f"expected body_direction(Joint, Direction) in par_turn, not '{label(item)}'",
                       item.span or span)
        end = max(end, turn(ev, (h, item.args[0], item.args[1], dur), item.span or span, t, b, depth))
    return end


PRIMITIVES = {
    ("turn", 4): turn,
    ("move", 4): move_part,
    ("move", 3): move_body,
    ("move_body", 3): move_body,
    ("turn_body", 3): turn_body,
    ("wait", 1): wait,
    ("set_tempo", 1): set_tempo,
    ("pose_reset", 1): pose_reset,
    ("pose_reset", 2): pose_reset,
    ("finger_pose_reset", 1): finger_reset,
    ("finger_pose_reset", 2): finger_reset,
    ("finger_reset", 1): finger_reset,
    ("finger_reset", 2): finger_reset,
    ("speak", 1): speak,
    ("speak", 2): speak,
    ("say", 1): speak,
    ("say", 2): speak,
    ("par_turn", 3): par_turn,
}
