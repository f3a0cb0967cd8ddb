"""The gait primitives: `gait_walk/4` and `gait_run/5` arguments and the start time in, a walk or run solved for the avatar's legs (motion/gait.py) scheduled on the timeline and the end time out.

- `gait_walk(H, StepLength, Steps, StepDuration)`: Steps steps of StepLength
  metres along the body's current front, each StepDuration long (a duration
  as for `turn`), then a closing step that brings the feet together: the
  body ends Steps * StepLength ahead, standing. The stance foot stays
  planted (leg inverse kinematics from the avatar's own hip, knee and ankle
  centers), the hips drop where the legs spread, the arms counter-swing.
- `gait_run(H, StepLength, Steps, StepDuration, ElbowAngle)`: the same as a
  run, with a flight phase in every step, braking into the stop over its
  last step split into two shortening strides; ElbowAngle is the thesis's
  `rotation(1, 0, 0, ElbowAngle)` on both elbows (negative: the forearm
  forward; -1.5708 holds it at 90 degrees to the upper arm).
The gait starts from the standing pose: joints it drives that are not at rest
when it starts blend into it over its first key interval. Its keys are linear
timeline segments (already dense enough), so a player reproduces the solved
motion; joint limits are not applied (the gait stays within a human range).
The standard library's `walk_forward/3`, `run/3`, `run_e/4` and `run_to/3`
call these; the thesis's own pose-swinging walk stays in `walk_pose/1`.
"""

from __future__ import annotations

import math

import numpy as np

from . import actions
from .arguments import count, label, number, seconds
from .diagnostics import fail
from .motion import quat
from .step.syntax import Struct

MIN_STEP_S = 0.1  # a step shorter than this cannot be followed by the legs (or the eye)
MAX_STEP_LEGS = {"walk": 1.2, "run": 2.0}  # the longest step, times the leg length (hip height)


def _run(ev, kind: str, args, span, t, b, elbow: float | None) -> float:
    _, length_term, steps_term, dur_term = args[:4]
    name = label(Struct(f"gait_{kind}", args))
    length = number(ev, length_term, b, span, "the step length")
    steps = count(ev, steps_term, b, span, "the step count")
    step_s = seconds(ev, dur_term, b, span)
    if steps > ev.limits.max_iterations:
        raise fail(f"{steps} steps are more than the limit of {ev.limits.max_iterations}", span)
    if steps == 0:
        return t
    if step_s < MIN_STEP_S:
        raise fail(f"a step of {step_s:g} s is too short for {name} (at least {MIN_STEP_S:g} s)",
                   b.deref(dur_term).span or span)
    for side in "lr":
        for part in ("hip", "knee", "ankle"):
            if ev.humanoid.joint(f"{side}_{part}") is None:
                raise fail(f"{name} needs the joint '{side}_{part}', which the avatar '{ev.humanoid.name}' lacks",
                           span)
    from .motion import gait, gaitkeys  # noqa: PLC0415 - lazy: a script that does not walk never needs the solver

    legs = gait.legs(ev.humanoid)
    leg_len = min(float(leg.hip_c[1] - leg.heel[1]) for leg in legs.values())
    longest = MAX_STEP_LEGS[kind] * leg_len
    if not (0.0 < length <= longest):
        raise fail(f"the step length {length:g} m is out of range for this avatar: {kind} steps are "
                   f"more than 0 and at most {longest:.2f} m ({MAX_STEP_LEGS[kind]:g} times the leg length)",
                   b.deref(length_term).span or span)
    end = ev.check_end(t + gait.duration(kind, steps, step_s), span)  # before the work, which grows with it
    solved = gait.synthesize(ev.humanoid, kind, length, steps, step_s, elbow, legs)
    joints, (body_times, offsets) = gaitkeys.reduced(solved)
    for joint_name, (times, rots) in joints.items():
        ch = actions.joint_channel(ev, ev.humanoid.joints[joint_name])
        _schedule(ev, ch, t, times, rots, span, name)
    facing = actions.body_rotation(ev).value_at(t)
    body = actions.body_translation(ev)
    start = body.value_at(t)
    _schedule(ev, body, t, body_times, start + quat.rotate(facing, offsets), span, name)
    return end


def _schedule(ev, ch, t: float, times: np.ndarray, values: np.ndarray, span, name: str) -> None:
    """One linear segment per key interval, from t + times[i - 1] to t + times[i], to values[i]."""
    ev.timeline.schedule_run(ch, t + times, values, span, name)


def gait_walk(ev, args, span, t, b, depth):
    return _run(ev, "walk", args, span, t, b, None)


def gait_run(ev, args, span, t, b, depth):
    angle = number(ev, args[4], b, span, "the elbow angle")
    if not -math.pi <= angle <= math.pi:
        raise fail(f"the elbow angle {angle:g} is not within -pi..pi radians", b.deref(args[4]).span or span)
    return _run(ev, "run", args, span, t, b, -angle)


PRIMITIVES = {
    ("gait_walk", 4): gait_walk,
    ("gait_run", 5): gait_run,
}
