"""A primitive's argument terms and the evaluator in, checked values out: numbers, whole counts, durations (path parts too), named directions, rotations and joints, each bad one a located error.

Durations follow the tempo: a speed word (`fast` = 1 beat ...), a number of
beats, `time(N, beat|second|millisecond)` or `path_part(T, K, N)` (its
meaning: actions.py). A term is read through the bindings; an unbound
variable is an error naming what was expected (and, for a capitalised joint
name, how to quote it).
"""

from __future__ import annotations

import math

import numpy as np

from .avatar.names import ROOT_ALIASES, is_standard_joint
from .diagnostics import Span, did_you_mean, fail
from .motion import quat
from .motion.directions import direction, direction_problem
from .motion.timing import DURATION_WORDS, MAX_PATH_KEYS, SPEED_BEATS, duration_seconds, path_part
from .step.arith import ARITH_FUNCTORS, eval_arith
from .step.syntax import Atom, Number, Struct, Term, Var, format_term
from .step.terms import plain_name

MAX_POSITION_M = 1e6  # farther than this from the origin is a mistake, not a place


def var_name(var: Var) -> str:
    """A variable as the user wrote it (renaming appends '#<n>'), for messages."""
    return plain_name(var.name)


def unbound(what: str, var: Var) -> str:
    """'<what> is not bound (variable 'X')', with a hint when X is a capitalised joint name."""
    name = var_name(var)
    note = ""
    if name in ROOT_ALIASES or is_standard_joint(name):
        note = f"; a capitalised word is a variable: write the joint name in quotes, '{name}'"
    return f"{what} is not bound (variable '{name}'){note}"


def not_one(term: Term) -> str:
    return f"variable '{var_name(term)}' is not bound" if isinstance(term, Var) else f"'{label(term)}' is not one"


def label(term: Term, limit: int = 60) -> str:
    text = format_term(term)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Label:
    """label(term), written only when shown: a segment's name is read only by an overlap warning,
    and every turn made one (the term's text is fixed, so later is the same as now)."""

    __slots__ = ("term",)

    def __init__(self, term: Term) -> None:
        self.term = term

    def __str__(self) -> str:
        return label(self.term)


def number(ev, term: Term, b, span: Span | None, what: str) -> float:
    """An arithmetic argument, evaluated (unbound variable -> error naming `what`)."""
    term = b.deref(term)
    if type(term) is Number and type(term.value) is float and term.value - term.value == 0.0:
        return term.value  # most arguments: a finite float already
    if isinstance(term, Var):
        raise fail(unbound(what, term), term.span or span)
    try:
        value = float(eval_arith(term, b))
    except OverflowError:
        raise fail(f"{what} is too large a number", term.span or span) from None
    if not math.isfinite(value):
        raise fail(f"{what} must be a finite number, not {value}", term.span or span)
    return value


def count(ev, term: Term, b, span: Span | None, what: str) -> int:
    value = number(ev, term, b, span, what)
    if value < 0 or value != int(value):
        raise fail(f"{what} must be a whole number >= 0, not {value:g}", b.deref(term).span or span)
    return int(value)


def seconds(ev, term: Term, b, span: Span | None) -> float:
    """A duration in seconds at the current tempo (see the module docstring)."""
    term = b.deref(term)
    where = term.span or span
    tempo = ev.tempo_bpm * ev.tempo_scale
    if isinstance(term, Var):
        raise fail(unbound("the duration", term), where)
    if isinstance(term, Atom):
        out = duration_seconds(term.name, None, tempo) if term.name in SPEED_BEATS else None
        if out is None:
            raise fail(f"unknown duration '{term.name}'{did_you_mean(term.name, SPEED_BEATS)}", where,
                       hint="a duration is a speed word (" + ", ".join(SPEED_BEATS)
                       + "), a number of beats, or time(N, second)")
    elif isinstance(term, Struct) and term.functor == "time" and len(term.args) == 2:
        amount = number(ev, term.args[0], b, where, "the amount of time")
        unit = b.deref(term.args[1])
        out = duration_seconds(unit.name, amount, tempo) if isinstance(unit, Atom) else None
        if out is None or unit.name in SPEED_BEATS:
            name = format_term(unit)
            raise fail(f"unknown time unit '{name}'{did_you_mean(name, DURATION_WORDS)}", unit.span or where,
                       hint="write time(N, second), time(N, millisecond) or time(N, beat)")
    elif isinstance(term, Number) or (isinstance(term, Struct) and term.functor in ARITH_FUNCTORS):
        out = duration_seconds("beat", number(ev, term, b, where, "the duration"), tempo)
    elif isinstance(term, Struct) and term.functor == "path_part" and len(term.args) == 3:
        a, z = path_part_of(ev, term, b, where)
        return seconds(ev, term.args[0], b, where) * (z - a)
    else:
        raise fail(f"'{label(term)}' is not a duration", where,
                   hint="a duration is a speed word (fast, slow, ...), a number of beats, time(N, second) "
                   "or path_part(T, K, N)")
    if out < 0:
        raise fail(f"a duration cannot be negative ({out:g} s)", where)
    return out


def path_part_of(ev, term: Term, b, span: Span | None) -> tuple[float, float] | None:
    """The (a, b) slice of one ease over a whole path that a `path_part(T, K, N)` duration plays
    (`motion.timing.path_part`); None for any other duration. The whole T is read by `seconds`."""
    term = b.deref(term)
    if not (isinstance(term, Struct) and term.functor == "path_part" and len(term.args) == 3):
        return None
    where = term.span or span
    whole = b.deref(term.args[0])
    if isinstance(whole, Struct) and whole.functor == "path_part":
        raise fail("a path part's first argument is the whole path's duration, not another part",
                   whole.span or where)
    n = count(ev, term.args[2], b, where, "path_part's number of keys N")
    k = count(ev, term.args[1], b, where, "path_part's key K")
    if not 1 <= n <= MAX_PATH_KEYS:
        raise fail(f"path_part's number of keys N must be 1 to {MAX_PATH_KEYS}, not {n}",
                   b.deref(term.args[2]).span or where)
    if k >= n:
        raise fail(f"path_part's key K counts from 0 and must be below N = {n}, not {k}",
                   b.deref(term.args[1]).span or where)
    return path_part(k, n)


def named_direction(term: Atom, span: Span | None) -> np.ndarray:
    vec = direction(term.name)
    if vec is None:
        message, hint = direction_problem(term.name)
        raise fail(message, term.span or span, hint=hint)
    return vec


def triple(ev, term: Struct, b, span) -> np.ndarray:
    return np.array([number(ev, a, b, span, f"{term.functor}'s {axis}") for a, axis in zip(term.args, "XYZ")])


def rotation_arg(ev, term: Term, b, span) -> np.ndarray | None:
    """rotation(X, Y, Z, Angle) as a quaternion; None when the term is not a rotation(...)."""
    if isinstance(term, Struct) and term.functor == "rotation" and len(term.args) == 4:
        axis = triple(ev, Struct("rotation", term.args[:3], term.span), b, term.span or span)
        angle = number(ev, term.args[3], b, term.span or span, "the rotation angle")
        key = (axis.tobytes(), angle.hex())  # by bits: -0.0 is not 0.0 here
        q = ev.rotation_cache.get(key)  # scripts repeat their rotations (every finger of a handshape)
        if q is None:
            biggest = float(np.max(np.abs(axis)))
            q = ev.rotation_cache[key] = quat.from_axis_angle(axis / biggest if biggest > 0 else axis, angle)
        return q  # scaled: no overflow
    return None


def joint_arg(ev, term: Term, b, span, action: str):
    """The avatar's Joint a name means, or None when the avatar lacks it (warning; error for a typo)."""
    term = b.deref(term)
    where = term.span or span
    if isinstance(term, Var):
        raise fail(unbound(f"the joint of {action}", term), where)
    if not isinstance(term, Atom):
        raise fail(f"expected a joint name in {action}, not '{label(term)}'", where)
    joint = ev.humanoid.joint(term.name)
    if joint is None:
        ev.missing_joint(term.name, where)
    return joint


def checked_position(p: np.ndarray, span: Span | None) -> np.ndarray:
    if not np.all(np.abs(p) <= MAX_POSITION_M):
        where = "(" + ", ".join(f"{v:.6g}" for v in p) + ")"
        raise fail(f"the position {where} is more than {MAX_POSITION_M:g} m from the origin", span)
    return p
