"""The rule engine's control constructs (`,` `;` `->` `\\+` not/1 once/1 ignore/1 forall/2 call/N findall/3 and cut): a goal's arguments and the machine's continuation in, the continuation to run (or _FAIL: backtrack) out.

The Engine (engine.py) mixes them in and binds them by name and arity; a
continuation is a linked frame (goal, depth, cut barrier, next frame), and
the choice-point stack entries are tuples tagged with the _CP_ kinds below.
Cut inside the condition of `->`, inside `\\+`, call/N and findall/3 is
local: each gets its own cut barrier.
"""

from __future__ import annotations

from ..diagnostics import fail
from .syntax import Atom, Struct, Term, Var
from .terms import Bindings, describe, plain_name

_FAIL = object()  # "no continuation": backtrack
_CP_GOAL, _CP_CLAUSES, _CP_GEN, _CP_FINDALL = range(4)


class _CutTo:
    """A continuation entry (not a term): cut the choice-point stack back to `height`."""

    __slots__ = ("height",)

    def __init__(self, height: int):
        self.height = height


class _Collect:
    """A continuation entry for findall/3: record a copy of the template, then fail for the next."""

    __slots__ = ("results", "template")

    def __init__(self, results: list, template: Term):
        self.results = results
        self.template = template


class Control:
    """The control constructs, as Engine methods (the engine supplies _cut and the choice-point stack).

    Each takes (goal, args, depth, cut barrier, next frame, choice points, bindings)
    and returns the continuation to run, or _FAIL."""

    def _conj(self, goal, args, depth, cb, nxt, cps, b):
        return (args[0], depth, cb, (args[1], depth, cb, nxt))

    def _disj(self, goal, args, depth, cb, nxt, cps, b):
        left = b.deref(args[0])
        if type(left) is Struct and left.functor == "->" and len(left.args) == 2:
            return self._ite(left.args[0], left.args[1], args[1], depth, cb, nxt, cps, b)
        cps.append((_CP_GOAL, len(b.trail), (args[1], depth, cb, nxt)))
        return (left, depth, cb, nxt)

    def _if_then(self, goal, args, depth, cb, nxt, cps, b):
        return self._ite(args[0], args[1], None, depth, cb, nxt, cps, b)

    def _ite(self, cond, then, otherwise, depth, cb, nxt, cps, b):
        """(C -> T ; E): C runs with a local cut; its success cuts E and C's own choice points."""
        height = len(cps)
        if otherwise is not None:
            cps.append((_CP_GOAL, len(b.trail), (otherwise, depth, cb, nxt)))
        return (cond, depth, len(cps), (_CutTo(height), depth, cb, (then, depth, cb, nxt)))

    def _naf(self, goal, args, depth, cb, nxt, cps, b):
        return self._ite(args[0], Atom("fail"), Atom("true"), depth, cb, nxt, cps, b)

    def _once(self, goal, args, depth, cb, nxt, cps, b):
        return self._ite(args[0], Atom("true"), None, depth, cb, nxt, cps, b)

    def _ignore(self, goal, args, depth, cb, nxt, cps, b):
        return self._ite(args[0], Atom("true"), Atom("true"), depth, cb, nxt, cps, b)

    def _forall(self, goal, args, depth, cb, nxt, cps, b):
        # forall(C, A) is \+ (C, \+ A)
        inner = Struct(",", (args[0], Struct("\\+", (args[1],), goal.span)), goal.span)
        return self._ite(inner, Atom("fail"), Atom("true"), depth, cb, nxt, cps, b)

    def _cut_goal(self, goal, args, depth, cb, nxt, cps, b):
        self._cut(cps, cb)
        return nxt

    def _call(self, goal, args, depth, cb, nxt, cps, b):
        target = b.deref(args[0])
        if len(args) > 1:
            target = self._add_args(target, args[1:], goal)
        return self._meta_call(target, depth, nxt, cps, b, goal)

    def _add_args(self, target: Term, extra: tuple[Term, ...], goal: Term) -> Term:
        if type(target) is Atom:
            return Struct(target.name, tuple(extra), goal.span)
        if type(target) is Struct:
            return Struct(target.functor, target.args + tuple(extra), target.span or goal.span)
        return self._not_callable(target, goal)

    def _meta_call(self, target: Term, depth, nxt, cps, b: Bindings, goal: Term | None = None):
        """Run a goal given as data: cut inside it is local (opaque), as for call/1."""
        target = b.deref(target)
        if type(target) in (Atom, Struct):
            return (target, depth, len(cps), nxt)
        return self._not_callable(target, goal or target)

    def _not_callable(self, target: Term, goal: Term):
        span = goal.span or target.span
        if type(target) is Var:
            raise fail(f"the goal '{plain_name(target.name)}' is not bound when '{describe(goal)}' is called", span)
        raise fail(f"'{describe(target)}' is not callable (a goal must be an atom or a compound term)", span)

    def _findall(self, goal, args, depth, cb, nxt, cps, b):
        results: list[Term] = []
        cps.append((_CP_FINDALL, len(b.trail), results, args[2], nxt))
        body = b.deref(args[1])
        if type(body) not in (Atom, Struct):
            return self._not_callable(body, goal)
        return (body, depth + 1, len(cps), (_Collect(results, args[0]), depth, 0, None))
