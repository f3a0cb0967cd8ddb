"""The signing arm's numeric solve (gsl/signing.step arm_rotations): shoulder, arm vectors, wrist target and palm in, shoulder, elbow and wrist rotation terms out.

arm_solve(Out, position(SX,SY,SZ), vector(UpperArm), vector(Forearm),
position(Target), rotation(Palm), RS, RE, RW) is the builtin behind
arm_rotations/7. signing.step says what each step means (the comfortable
target, the hanging elbow's pole, the two-bone solve, the wrist that cancels
the arm); this is those rules as they were written in STEP, ported so that
every float operation is the one the `is` evaluator and the vector builtins
did, in the same order (same bits: tests/test_armik.py checks it against the
former STEP rules on a grid of targets). Where the STEP passed a result
through a vector builtin, the result loses its -0.0 here too (`_z`); where
it came from `is`, it keeps it. Out is the hand's own side, +1 or -1 (kept
as given: `Out * UX` with an integer is the same float as with a float).

Every input is a number (arithmetic expressions are evaluated); a bad
argument, an arm of zero length or a solve that leaves the floats is a
StepError at the call. A target out of reach is not an error: the wrist
goes as far toward it as the arm reaches (99.5 % of its length).

This is the one arm IK in Python: the numpy two-link solver that stood beside
it (motion/ik.py, whose `reach` copied this elbow rule and which only tests
imported) is gone, so the rule lives here and in signing.step's words only.
The thesis's own `touch` (2.4.4) is solved in STEP (stdlib/touch.step), as
the thesis wrote it.
"""

from __future__ import annotations

import math

from ..diagnostics import fail
from .arith import eval_arith
from .builtins import BUILTINS
from .syntax import Number, Struct, Term, Var
from .terms import describe
from .vectors import cross_normal, rotate_point

Vec = tuple[float, float, float]
Quat = tuple[float, float, float, float]  # w x y z, as signing.step's q(W, X, Y, Z)
FOLD_COS = 0.8192  # cos 35 degrees: a human elbow folds to 145 degrees of flexion
COMFORT_LEAN = 3.0  # the comfortable direction leans forward by 3 (1 + VZ)
REACH = 0.995  # the farthest the wrist goes, as a share of the arm's length
SWIVEL_TAN = 0.364  # tan 20 degrees: the elbow swung out to the hand's own side
_ARGS = ("the side (+1 or -1)", "position(X, Y, Z)", "vector(X, Y, Z)", "vector(X, Y, Z)",
         "position(X, Y, Z)", "rotation(X, Y, Z, Angle)")


class _Call:
    """One arm_solve call: its goal, so every error quotes it at its span."""

    def __init__(self, args, b, span):
        self.goal = Struct("arm_solve", args, span)
        self.b = b

    def error(self, message: str):
        return fail(f"{message} in '{describe(self.goal)}'", self.goal.span)

    def arg_error(self, n: int, message: str):
        return fail(f"argument {n} of '{describe(self.goal)}' {message}", self.goal.span)

    def number(self, term: Term, n: int) -> float | int:
        t = self.b.deref(term)
        if type(t) is Var:
            raise self.arg_error(n, "is not bound")
        value = eval_arith(t, self.b, self.goal)
        if type(value) is int and abs(value) > 2**53:
            raise self.arg_error(n, f"holds a number too large for the arm ({value})")
        return value

    def parts(self, n: int, functors: tuple[str, ...], arity: int) -> list[float | int]:
        t = self.b.deref(self.goal.args[n - 1])
        if type(t) is Var:
            raise self.arg_error(n, "is not bound")
        if type(t) is not Struct or t.functor not in functors or len(t.args) != arity:
            raise self.arg_error(n, f"should be {_ARGS[n - 1]}, not '{describe(t)}'")
        return [self.number(a, n) for a in t.args]


def _z(x: float) -> float:
    """A vector builtin's result: -0.0 becomes 0.0 (vectors._number)."""
    return x + 0.0


def _normalize(v: Vec) -> Vec:
    """normalize_vector/2 (the caller makes sure v is not zero)."""
    k = 1.0 / math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (_z(v[0] * k), _z(v[1] * k), _z(v[2] * k))


def comfortable(x, y, z, l1: float, l2: float) -> Vec:
    """The shoulder-to-target vector moved out of the sphere the elbow cannot fold into (signing.step)."""
    if x * x + y * y + z * z >= l1 * l1 + l2 * l2 - 2 * FOLD_COS * l1 * l2:
        return x, y, z
    dmin2 = l1 * l1 + l2 * l2 - 2 * FOLD_COS * l1 * l2
    if x * x + y * y + z * z > 1.0e-12:
        vx, vy, vz = _normalize((x, y, z))
        c = COMFORT_LEAN * (1.0 + vz)
        gx, gy, gz = _normalize((vx, vy, vz + c))
    else:
        gx, gy, gz = 0.0, 0.0, 1.0
    b = x * gx + y * gy + z * gz
    t = -b + math.sqrt(max(0.0, b * b + dmin2 - (x * x + y * y + z * z)))
    return x + t * gx, y + t * gy, z + t * gz


def elbow_pole(out, ux: float, uy: float, uz: float) -> Vec:
    """The elbow's side for the unit shoulder-target direction U: it hangs, swung out (signing.step)."""
    b3 = uy * uy * uy
    k = -uy + b3 * uz
    bx, by, bz = -k * ux, -1.0 - k * uy, b3 - k * uz
    if bx * bx + by * by + bz * bz > 1.0e-12:
        lx, ly, lz = _normalize((bx, by, bz))
    else:
        lx, ly, lz = out, 0.0, 0.0
    ku, kl = out * ux, out * lx
    ox, oy, oz = out - ku * ux - kl * lx, -ku * uy - kl * ly, -ku * uz - kl * lz
    return _normalize((lx + SWIVEL_TAN * ox, ly + SWIVEL_TAN * oy, lz + SWIVEL_TAN * oz))


def quat_of(x, y, z, a) -> Quat:
    """signing.step's quat_of/2: axis-angle to a quaternion (identity for a zero axis)."""
    n = math.sqrt(x * x + y * y + z * z)
    if not n > 1.0e-12:
        return 1.0, 0.0, 0.0, 0.0
    s = math.sin(a / 2) / n
    return math.cos(a / 2), x * s, y * s, z * s


def quat_mul(p: Quat, q: Quat) -> Quat:
    """signing.step's quat_mul/3, term for term."""
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def rotation_of(q: Quat) -> tuple:
    """signing.step's rotation_of/2: back to axis-angle, the angle in [0, pi]."""
    f = -1 if q[0] < 0 else 1
    w, x, y, z = q[0] * f, q[1] * f, q[2] * f, q[3] * f
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1.0e-9:
        return 0.0, 1.0, 0.0, 0.0
    return x / s, y / s, z / s, 2 * math.atan2(s, w)


def solve(out, shoulder, upper, fore, target, palm) -> tuple[tuple, tuple, tuple]:
    """(RS, RE, RW) as axis-angle 4-tuples; raises ValueError for a degenerate arm or target."""
    upper, fore = tuple(float(c) for c in upper), tuple(float(c) for c in fore)  # as the vector builtins read them
    l1 = math.sqrt(upper[0] * upper[0] + upper[1] * upper[1] + upper[2] * upper[2])
    l2 = math.sqrt(fore[0] * fore[0] + fore[1] * fore[1] + fore[2] * fore[2])
    if not (l1 > 0.0 and l2 > 0.0):
        raise ValueError("the upper arm and the forearm need non-zero lengths")
    dx, dy, dz = comfortable(target[0] - shoulder[0], target[1] - shoulder[1], target[2] - shoulder[2], l1, l2)
    d0 = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not d0 > 0.0:
        raise ValueError("the target is at the shoulder, so the arm has no direction")
    if not d0 < math.inf:
        raise ValueError("the target is too far from the shoulder to solve (the distance overflows)")
    reach = REACH * (l1 + l2)
    d = min(d0, reach)  # the STEP min: d0 unless reach is smaller
    ux, uy, uz = _normalize((dx, dy, dz))
    px, py, pz = elbow_pole(out, ux, uy, uz)
    a = (l1 * l1 - l2 * l2 + d * d) / (2 * d)
    hgt = math.sqrt(max(0.0, l1 * l1 - a * a))
    ex, ey, ez = a * ux + hgt * px, a * uy + hgt * py, a * uz + hgt * pz
    fx, fy, fz = d * ux - ex, d * uy - ey, d * uz - ez
    rs = _arc(upper, (ex, ey, ez))
    fl = tuple(_z(c) for c in rotate_point((fx, fy, fz), rs[:3], -rs[3]))
    re = _arc(fore, fl)
    qa = quat_mul(quat_of(*rs), quat_of(*re))
    qi = (qa[0], -qa[1], -qa[2], -qa[3])
    rw = rotation_of(quat_mul(qi, quat_of(*palm)))
    for value in (*rs, *re, *rw):
        if not math.isfinite(value):
            raise ValueError("the solve left the floats (an arm or target too large)")
    return rs, re, rw


def _arc(v1: Vec, v2: Vec) -> tuple:
    """shortest_arc/3 (vector_cross_product/4): the unit normal and the angle, -0.0 made 0.0."""
    (x, y, z), angle = cross_normal(v1, v2)
    return _z(x), _z(y), _z(z), _z(angle)


def _rotation(values) -> Struct:
    return Struct("rotation", tuple(Number(v) for v in values))


def _arm_solve(engine, args, b, span):
    call = _Call(args, b, span)
    out = call.number(args[0], 1)
    if out not in (1, -1):
        raise call.arg_error(1, f"should be the side, 1 or -1, not {out!r}")
    shoulder = call.parts(2, ("position",), 3)
    upper = call.parts(3, ("vector",), 3)
    fore = call.parts(4, ("vector",), 3)
    target = call.parts(5, ("position",), 3)
    palm = call.parts(6, ("rotation",), 4)
    try:
        rs, re, rw = solve(out, shoulder, upper, fore, target, palm)
    except ZeroDivisionError:
        raise call.error("the arm cannot be solved (a direction of zero length)") from None
    except (ValueError, OverflowError) as exc:
        raise call.error(str(exc.args[0])) from None
    return b.unify(args[6], _rotation(rs)) and b.unify(args[7], _rotation(re)) and b.unify(args[8], _rotation(rw))


BUILTINS[("arm_solve", 9)] = _arm_solve
