"""The handshape library's joint rotations (gsl/handshapes.step): a finger's or thumb's flexion and abduction in degrees in, one rotation(X, Y, Z, Angle) term out.

finger_rotation(S, A, F, R): abduction A and flexion F (degrees) as one
rotation vector, axis (A, 0, S * F) scaled to the combined angle;
thumb_rotation(S, F, AB, R): the thumb's flexion F about (0, 0.54, 0.84)
and its abduction AB about -X. S is the hand's side (+1 right, -1 left). At
rest (an angle under 1e-9 radians) both give the identity rotation(0.0, 0.0,
1.0, 0.0). They were STEP rules of ~6 `is` goals each, run for every finger
joint of every handshape (a third of a signed utterance's inference steps);
here each is the same float operations in the same order as the `is`
evaluator did them (integers stay integers where `is` kept them: S * F), so
the answers are the same bits. Arguments are arithmetic expressions; an
unbound or non-numeric one, or a result that leaves the floats, is a
StepError at the call.
"""

from __future__ import annotations

import math

from ..diagnostics import fail
from .arith import eval_arith
from .builtins import BUILTINS
from .syntax import Number, Struct
from .terms import describe

_REST = Struct("rotation", (Number(0.0), Number(0.0), Number(1.0), Number(0.0)))
_MAX_INT = 2**53  # degrees and sides beyond this are no angle (and int * int could grow without bound)


def finger_angles(s, a, f) -> tuple[float, ...] | None:
    """(X, 0.0, Z, Angle) of finger_rotation, None at rest."""
    ra0 = a * math.pi / 180
    rf0 = s * f * math.pi / 180
    angle = math.sqrt(ra0 * ra0 + rf0 * rf0)
    if not angle > 1.0e-9:
        return None
    return ra0 / angle, 0.0, rf0 / angle, angle


def thumb_angles(s, f, ab) -> tuple[float, ...] | None:
    """(X, Y, Z, Angle) of thumb_rotation, None at rest."""
    x0 = -ab * math.pi / 180
    fr = s * f * math.pi / 180
    y0, z0 = 0.54 * fr, 0.84 * fr
    angle = math.sqrt(x0 * x0 + y0 * y0 + z0 * z0)
    if not angle > 1.0e-9:
        return None
    return x0 / angle, y0 / angle, z0 / angle, angle


def _builtin(name: str, solve):
    def run(engine, args, b, span):
        goal = Struct(name, args, span)
        values = []
        for n, term in enumerate(args[:3], 1):
            value = eval_arith(term, b, goal)
            if type(value) is int and abs(value) > _MAX_INT:
                raise fail(f"argument {n} of '{describe(goal)}' is too large a number of degrees", span)
            values.append(value)
        try:
            out = solve(*values)
        except (OverflowError, ValueError):
            out = (math.inf,)
        if out is not None and not all(math.isfinite(v) for v in out):
            raise fail(f"arithmetic overflow in '{describe(goal)}'", span)
        mark = len(b.trail)
        if out is not None and b.unify(args[3], Struct("rotation", tuple(Number(v) for v in out))):
            return True
        b.undo(mark)  # as the rule's second clause: a bound R that is not this rotation may be the rest
        return b.unify(args[3], _REST)

    BUILTINS[(name, 4)] = run


_builtin("finger_rotation", finger_angles)
_builtin("thumb_rotation", thumb_angles)
