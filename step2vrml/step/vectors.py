"""The thesis's pure vector built-ins: (engine, argument terms, bindings, span) in, True/False out.

vector_cross_product/4, direction_vector/3, position_rotation/3,
cosine_law/4, vector_length/2, normalize_vector/2, vector_add/3,
vector_sub/3, vector_scale/3, dot_product/3. Vectors and points are
vector(X,Y,Z) or position(X,Y,Z) terms whose components may be arithmetic
expressions; results are floats (never -0.0). The plain-tuple functions
(cross_normal, rotate_point, cosine_law_angle, perpendicular) are for Python
callers too.
"""

from __future__ import annotations

import math

from ..diagnostics import fail
from .arith import eval_arith
from .builtins import BUILTINS
from .syntax import Number, Struct, Term, Var
from .terms import describe

Vec = tuple[float, float, float]
_VECTOR_FUNCTORS = ("vector", "position")


def _vec(term: Term, n: int, b, goal: Struct) -> tuple[Vec, str]:
    t = b.deref(term)
    if type(t) is Var:
        raise fail(f"argument {n} of '{describe(goal)}' is not bound", goal.span)
    if type(t) is not Struct or t.functor not in _VECTOR_FUNCTORS or len(t.args) != 3:
        raise fail(f"argument {n} of '{describe(goal)}' should be vector(X, Y, Z), not '{describe(t)}'", goal.span)
    x, y, z = (_scalar(a, b, goal) for a in t.args)
    return (x, y, z), t.functor


def _scalar(term: Term, b, goal: Struct) -> float:
    value = eval_arith(term, b, goal)
    try:
        return float(value)
    except OverflowError:
        raise fail(f"a number too large for a float in '{describe(goal)}'", goal.span) from None


def _number(x: float, goal: Struct) -> Number:
    if not math.isfinite(x):
        raise fail(f"arithmetic overflow in '{describe(goal)}'", goal.span)
    return Number(x + 0.0)


def _make_vec(v: Vec, goal: Struct, functor: str = "vector") -> Struct:
    return Struct(functor, tuple(_number(c, goal) for c in v))


def _cross(a: Vec, c: Vec) -> Vec:
    return (a[1] * c[2] - a[2] * c[1], a[2] * c[0] - a[0] * c[2], a[0] * c[1] - a[1] * c[0])


def _dot(a: Vec, c: Vec) -> float:
    return a[0] * c[0] + a[1] * c[1] + a[2] * c[2]


def _norm(a: Vec) -> float:
    return math.sqrt(_dot(a, a))


def _scaled(a: Vec, k: float) -> Vec:
    return (a[0] * k, a[1] * k, a[2] * k)


def perpendicular(v: Vec) -> Vec:
    """A unit vector perpendicular to v, chosen stably: v crossed with the axis it is least along (+Y for zero v)."""
    if _norm(v) == 0.0:
        return (0.0, 1.0, 0.0)
    axis = min(range(3), key=lambda i: abs(v[i]))
    e = tuple(1.0 if i == axis else 0.0 for i in range(3))
    p = _cross(v, e)
    return _scaled(p, 1.0 / _norm(p))


def cross_normal(a: Vec, c: Vec) -> tuple[Vec, float]:
    """Unit normal of the plane of a and c and the angle from a to c in [0, pi];
    parallel, anti-parallel or zero vectors get a stable perpendicular of a (or c)."""
    n = _cross(a, c)
    length = _norm(n)
    angle = math.atan2(length, _dot(a, c))
    if length > 1e-12 * _norm(a) * _norm(c) and length > 0.0:
        return _scaled(n, 1.0 / length), angle
    return perpendicular(a if _norm(a) > 0.0 else c), angle


def rotate_point(p: Vec, axis: Vec, angle: float) -> Vec:
    """Rodrigues' rotation of p about the axis through the origin, right-handed; a zero axis leaves p."""
    length = _norm(axis)
    if length == 0.0:
        return p
    k = _scaled(axis, 1.0 / length)
    cos, sin = math.cos(angle), math.sin(angle)
    kxp = _cross(k, p)
    kp = _dot(k, p) * (1.0 - cos)
    return tuple(p[i] * cos + kxp[i] * sin + k[i] * kp for i in range(3))


def cosine_law_angle(a: float, c: float, opposite: float) -> float:
    """The angle between sides a and c of a triangle whose third side is `opposite`; 0.0 when a or c is ~0."""
    if abs(a) < 1e-12 or abs(c) < 1e-12:
        return 0.0
    scale = max(abs(a), abs(c), abs(opposite))  # so that squaring cannot overflow
    a, c, opposite = a / scale, c / scale, opposite / scale
    cos = (a * a + c * c - opposite * opposite) / (2.0 * a * c)
    return math.acos(max(-1.0, min(1.0, cos)))


def _vector_builtin(name: str, arity: int):
    def register(fn):
        def run(engine, args, b, span):
            return fn(args, b, Struct(name, args, span))

        BUILTINS[(name, arity)] = run
        return fn

    return register


@_vector_builtin("vector_cross_product", 4)
def _vector_cross_product(args, b, goal) -> bool:
    normal, angle = cross_normal(_vec(args[0], 1, b, goal)[0], _vec(args[1], 2, b, goal)[0])
    return b.unify(args[2], _make_vec(normal, goal)) and b.unify(args[3], _number(angle, goal))


@_vector_builtin("direction_vector", 3)
def _direction_vector(args, b, goal) -> bool:
    p1, p2 = _vec(args[0], 1, b, goal)[0], _vec(args[1], 2, b, goal)[0]
    return b.unify(args[2], _make_vec(tuple(p2[i] - p1[i] for i in range(3)), goal))


@_vector_builtin("position_rotation", 3)
def _position_rotation(args, b, goal) -> bool:
    point, functor = _vec(args[0], 1, b, goal)
    rot = b.deref(args[1])
    if type(rot) is not Struct or rot.functor != "rotation" or len(rot.args) != 4:
        expected = "should be rotation(X, Y, Z, Angle)"
        raise fail(f"argument 2 of '{describe(goal)}' {expected}, not '{describe(rot)}'", goal.span)
    ax, ay, az, angle = (_scalar(a, b, goal) for a in rot.args)
    return b.unify(args[2], _make_vec(rotate_point(point, (ax, ay, az), angle), goal, functor))


@_vector_builtin("cosine_law", 4)
def _cosine_law(args, b, goal) -> bool:
    a, c, opposite = (_scalar(t, b, goal) for t in args[:3])
    return b.unify(args[3], _number(cosine_law_angle(a, c, opposite), goal))


@_vector_builtin("vector_length", 2)
def _vector_length(args, b, goal) -> bool:
    return b.unify(args[1], _number(_norm(_vec(args[0], 1, b, goal)[0]), goal))


@_vector_builtin("normalize_vector", 2)
def _normalize_vector(args, b, goal) -> bool:
    v = _vec(args[0], 1, b, goal)[0]
    length = _norm(v)
    if length == 0.0:
        raise fail(f"the zero vector has no direction in '{describe(goal)}'", goal.span)
    return b.unify(args[1], _make_vec(_scaled(v, 1.0 / length), goal))


@_vector_builtin("vector_add", 3)
def _vector_add(args, b, goal) -> bool:
    (v, functor), w = _vec(args[0], 1, b, goal), _vec(args[1], 2, b, goal)[0]
    return b.unify(args[2], _make_vec(tuple(v[i] + w[i] for i in range(3)), goal, functor))


@_vector_builtin("vector_sub", 3)
def _vector_sub(args, b, goal) -> bool:
    (v, functor), w = _vec(args[0], 1, b, goal), _vec(args[1], 2, b, goal)[0]
    return b.unify(args[2], _make_vec(tuple(v[i] - w[i] for i in range(3)), goal, functor))


@_vector_builtin("vector_scale", 3)
def _vector_scale(args, b, goal) -> bool:
    """vector_scale(V, K, W) or vector_scale(K, V, W): W = K * V."""
    first = b.deref(args[0])
    vec_at, k_at = (0, 1) if type(first) is Struct and first.functor in _VECTOR_FUNCTORS else (1, 0)
    v, functor = _vec(args[vec_at], vec_at + 1, b, goal)
    return b.unify(args[2], _make_vec(_scaled(v, _scalar(args[k_at], b, goal)), goal, functor))


@_vector_builtin("dot_product", 3)
def _dot_product(args, b, goal) -> bool:
    return b.unify(args[2], _number(_dot(_vec(args[0], 1, b, goal)[0], _vec(args[1], 2, b, goal)[0]), goal))
