"""The STEP rule engine: clauses and a goal in, solutions (bindings, one per answer, by backtracking) out.

A small Prolog. Goals run depth-first, clauses in order, with cut. The
machine is iterative: a continuation (linked frames of goals still to run)
and a stack of choice points replace Python recursion, so a recursion a
million levels deep ends in our `max_depth` StepError, never RecursionError.
Cut removes the choice points made since its clause was called; inside the
condition of `->`, inside `\\+`, call/N and findall/3 it is local.
Clauses are compiled to Python once (clauses.py) and indexed on their first
argument, which keeps deterministic recursions free of choice points. Both
are made once per process for the same Clause objects (the standard library's),
so building a second Engine costs a lookup per predicate; everything an
evaluation changes (bindings, the fresh-variable counter, steps, clauses
added) belongs to its Engine.
Builtins live in builtins.py, lists.py and vectors.py; the control
constructs (`,` `;` `->` `\\+` call/N findall/3 ...) in control.py; terms and
the substitution in terms.py; `is` in arith.py.

Documented choices: no occurs check (`X = f(X)` succeeds and makes a cyclic
term; resolving it is a StepError, unifying two of them terminates); `1 = 1.0`
fails (`=:=` compares values); user clauses for a library predicate
(member/2...) replace the built-in one, while control constructs and the core
builtins (`=`, `is`, comparisons, type tests) cannot be redefined.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Callable, Iterable, Iterator, Mapping

from . import armik, fingers, lists, vectors  # noqa: F401  (they register their builtins)
from ..diagnostics import Span, StepError, did_you_mean, fail
from .arith import eval_arith
from .builtins import BUILTINS, PROTECTED
from .clauses import Clause, Predicate, build, clause_of, shared_predicate
from .clauses import compiled as compiled_of
from .control import _CP_CLAUSES, _CP_GEN, _CP_GOAL, _FAIL, Control, _Collect, _CutTo
from .syntax import Atom, Struct, Term, Var, make_list
from .terms import Bindings, describe, plain_name, to_python

__all__ = ["Limits", "Clause", "Bindings", "Builtin", "Engine", "eval_arith", "to_python", "clause_of"]

Builtin = Callable[["Engine", tuple[Term, ...], "Bindings", Span | None], Iterator[None]]

# Nested solves (a registered builtin calling engine.solve) recurse in Python;
# past this many the answer is a StepError rather than a blown stack.
MAX_NESTING = 1_000
_RECURSION_LIMIT = 8_000  # a few Python frames per nested solve, plus the caller's own

STEPS_HINT = ("the limit is Limits.max_steps (for a clip, plus 1000 per term of its top-level actions); "
              "raise it with --max-steps N")

@dataclass(frozen=True)
class Limits:
    """Resource bounds, each one evaluation's in all (never per goal or per loop, so nesting
    cannot multiply them); the engine enforces depth, steps and built sizes, the evaluator the rest."""

    max_depth: int = 2_000  # nested goal/script depth (each clause body is one level)
    # inference steps (calls and retries) plus actions run; the real scripts take under
    # 3,000, and 200,000 stop a runaway in about 2 s (bench/engine_limits.py)
    max_steps: int = 200_000
    max_iterations: int = 10_000  # repeat/until iterations (evaluator)
    max_term_size: int = 1_000_000  # characters of one built atom/string, items of one built list
    max_built: int = 20_000_000  # characters and items built by builtins in all
    max_duration_s: float = 3_600.0  # animation length in seconds (evaluator)
    max_keys: int = 1_000_000  # total keyframes (evaluator)


# ---------------------------------------------------------------- the engine


class Engine(Control):
    """Runs goals against user clauses and builtins (see the module docstring for the semantics)."""

    def __init__(
        self,
        clauses: Iterable[Clause] = (),
        *,
        limits: Limits = Limits(),
        builtins: Mapping[tuple[str, int], Builtin] | None = None,
    ) -> None:
        self.limits = limits
        self.steps = 0
        self.built = 0  # characters and list items the builtins have built (Limits.max_built)
        self._builtins: dict[tuple[str, int], Callable] = dict(BUILTINS)
        self._fresh = 0
        self._nesting = 0  # solves running right now (suspended ones do not count)
        self._commit = 0  # > 0 while closing solves whose bindings must survive (cut, first())
        self._step_limit = limits.max_steps  # steps since reset_steps(): one budget per evaluation
        self._control = {
            (",", 2): self._conj, (";", 2): self._disj, ("->", 2): self._if_then,
            ("!", 0): self._cut_goal, ("\\+", 1): self._naf, ("not", 1): self._naf,
            ("true", 0): lambda g, a, d, cb, nxt, cps, b: nxt,
            ("fail", 0): lambda g, a, d, cb, nxt, cps, b: _FAIL,
            ("false", 0): lambda g, a, d, cb, nxt, cps, b: _FAIL,
            ("findall", 3): self._findall, ("forall", 2): self._forall,
            ("once", 1): self._once, ("ignore", 1): self._ignore,
        }  # fmt: skip
        for n in range(1, 9):
            self._control[("call", n)] = self._call
        for key, fn in (builtins or {}).items():
            self.register(key[0], key[1], fn)
        _ensure_recursion_limit()  # compiling a long list literal recurses along it
        self._owned: set[tuple[str, int]] = set()  # predicates this engine may change in place
        grouped: dict[tuple[str, int], list[Clause]] = {}
        for clause in clauses:
            grouped.setdefault(self._key(clause), []).append(clause)
        # the same library Clause objects give the same (already indexed and compiled) Predicates
        self._preds: dict[tuple[str, int], Predicate] = {k: shared_predicate(cs) for k, cs in grouped.items()}

    # ------------------------------------------------------------ the program

    def add_clause(self, clause: Clause) -> None:
        key = self._key(clause)
        if key not in self._owned:  # a shared Predicate is copied, never changed
            pred = self._preds.get(key)
            self._preds[key] = pred.copy() if pred is not None else Predicate()
            self._owned.add(key)
        self._preds[key].add(clause)

    def _key(self, clause: Clause) -> tuple[str, int]:
        """The clause's predicate name/arity, or a StepError for a head that cannot be defined."""
        head = clause.head
        if type(head) is Atom:
            key = (head.name, 0)
        elif type(head) is Struct:
            key = (head.functor, len(head.args))
        else:
            what = "a variable" if type(head) is Var else f"'{describe(head)}'"
            raise fail(f"a clause head must be an atom or a compound term, not {what}", clause.span)
        if key in self._control or key in PROTECTED:
            raise fail(f"'{key[0]}/{key[1]}' is built in and cannot be redefined", clause.span)
        return key

    def register(self, name: str, arity: int, fn: Builtin) -> None:
        """Add or replace a builtin. `fn(engine, args, bindings, span)` returns an iterator
        yielding once per solution, or (deterministic) simply True/False. User clauses for
        the same name/arity take precedence over it."""
        self._builtins[(name, arity)] = fn

    def has_predicate(self, name: str, arity: int) -> bool:
        key = (name, arity)
        return key in self._preds or key in self._builtins or key in self._control

    def predicates(self) -> set[tuple[str, int]]:
        """Every callable name/arity: user predicates, builtins and control constructs."""
        return set(self._preds) | set(self._builtins) | set(self._control)

    def clauses_for(self, name: str, arity: int) -> list[Clause]:
        pred = self._preds.get((name, arity))
        return list(pred.clauses) if pred else []

    def rename(self, clause: Clause) -> Clause:
        compiled = compiled_of(clause).prepare()
        env = [None] * len(compiled.names)
        suffix = self._suffix()
        head = build(compiled.head, env, compiled.names, suffix)
        body = build(compiled.whole_body, env, compiled.names, suffix)
        return Clause(head, body, clause.span)

    def fresh_var(self, name: str = "_G") -> Var:
        return Var(plain_name(name) + self._suffix())

    def _suffix(self) -> str:
        self._fresh += 1
        return f"#{self._fresh}"

    def reset_steps(self) -> None:
        """Start a new budget: steps and built sizes count from zero again."""
        self.steps = 0
        self.built = 0

    def tick(self, span: Span | None, what: str | None = None) -> None:
        """Count one step for a builtin that loops internally or an action run (the step limit applies)."""
        self.steps += 1
        if self.steps > self.limits.max_steps:
            at = f", at {what}" if what else ""
            raise fail(f"more than {self.limits.max_steps} inference steps{at}: an endless loop?", span,
                       hint=STEPS_HINT)

    def check_built(self, size: int, what: str, span: Span | None) -> None:
        """Count a term a builtin is about to build (`size` characters or list items); past a bound, a StepError."""
        if size > self.limits.max_term_size:
            raise fail(f"{what} would build {size} elements (at most {self.limits.max_term_size} in one term)",
                       span, hint="the limit is Limits.max_term_size")
        self.built += size
        if self.built > self.limits.max_built:
            raise fail(f"{what}: more than {self.limits.max_built} characters and list items built in all "
                       f"(the limit is Limits.max_built)", span)

    @property
    def committing(self) -> bool:
        """True while a builtin's iterator is being closed by a cut: it must keep its bindings."""
        return self._commit > 0

    # ------------------------------------------------------------ solving

    def solve(self, goal: Term, bindings: Bindings, depth: int = 0) -> Iterator[None]:
        """Yield once per solution; closing or exhausting the iterator restores the bindings."""
        return self._run(goal, bindings, depth)

    def first(self, goal: Term, bindings: Bindings, depth: int = 0) -> bool:
        """Solve once and keep the first solution's bindings; False (bindings as before) when none."""
        run = self._run(goal, bindings, depth)
        try:
            next(run)
        except StopIteration:
            return False
        self._close_committed([run])
        return True

    def _close_committed(self, runs: list) -> None:
        self._commit += 1
        try:
            for run in reversed(runs):
                run.close()
        finally:
            self._commit -= 1

    def _run(self, goal: Term, b: Bindings, depth: int) -> Iterator[None]:
        if self._nesting == 0:
            _ensure_recursion_limit()
        elif self._nesting >= MAX_NESTING:
            raise fail(f"solves nested deeper than {MAX_NESTING} levels in '{describe(goal)}'", goal.span)
        limit = self._step_limit
        self._nesting += 1
        base = len(b.trail)
        cps: list = []
        cont = (goal, depth, 0, None)
        try:
            while True:
                if cont is None:
                    self._nesting -= 1
                    try:
                        yield
                    finally:
                        self._nesting += 1
                    cont = _FAIL
                else:
                    cont = self._step(cont, cps, b, limit)
                if cont is _FAIL:
                    cont = self._backtrack(cps, b, limit)
                    if cont is _FAIL:
                        return
        finally:
            self._nesting -= 1
            gens = [cp[3] for cp in cps if cp[0] == _CP_GEN]
            if gens:
                self._close_committed(gens)
            if not self._commit:
                b.undo(base)

    def _step(self, frame: tuple, cps: list, b: Bindings, limit: int):
        goal, depth, cb, nxt = frame
        kind = type(goal)
        if kind is Struct:
            key = (goal.functor, len(goal.args))
            args = goal.args
        elif kind is Atom:
            key = (goal.name, 0)
            args = ()
        elif kind is _CutTo:
            self._cut(cps, goal.height)
            return nxt
        elif kind is _Collect:
            self.built += 1  # a runaway findall is stopped by the step limit; this keeps max_built whole
            goal.results.append(b.copy(goal.template, self))
            return _FAIL
        else:
            return self._meta_call(goal, depth, nxt, cps, b, goal)
        control = self._control.get(key)
        if control is not None:
            return control(goal, args, depth, cb, nxt, cps, b)
        self.steps += 1
        if self.steps > limit:
            raise self._steps_error(goal)
        pred = self._preds.get(key)
        if pred is not None:
            if depth >= self.limits.max_depth:
                raise self._depth_error(goal)
            cands = pred.candidates(b.deref(args[0]) if args else None)
            return self._try_clauses(cands, 0, len(cands), goal, args, depth, nxt, cps, b)
        fn = self._builtins.get(key)
        if fn is None:
            raise self._unknown(goal, key)
        mark = len(b.trail)
        result = fn(self, args, b, goal.span)
        if result is True:
            return nxt
        if result is False or result is None:
            b.undo(mark)
            return _FAIL
        return self._start_gen(result, mark, nxt, goal, cps, b)

    def _try_clauses(self, cands: list, i: int, n: int, goal, args, depth, nxt, cps: list, b: Bindings):
        """Resolve against candidates i..n-1 (n fixed when the call began); leave a choice point if more remain."""
        mark = len(b.trail)
        height = len(cps)
        while i < n:
            c = cands[i]
            i += 1
            self._fresh += 1
            body = c.run(args, b, f"#{self._fresh}")
            if body is not None:
                if i < n:
                    cps.append((_CP_CLAUSES, mark, goal, depth, nxt, cands, i, n))
                cont = nxt
                d = depth + 1
                for g in body:
                    cont = (g, d, height, cont)
                return cont
            b.undo(mark)
        return _FAIL

    def _start_gen(self, it, mark: int, nxt, goal, cps: list, b: Bindings):
        try:
            next(it)
        except StopIteration:
            b.undo(mark)
            return _FAIL
        cps.append([_CP_GEN, mark, len(b.trail), it, nxt, goal])
        return nxt

    def _backtrack(self, cps: list, b: Bindings, limit: int):
        while cps:
            cp = cps[-1]
            kind = cp[0]
            if kind == _CP_GOAL:
                cps.pop()
                b.undo(cp[1])
                return cp[2]
            if kind == _CP_CLAUSES:
                cps.pop()
                b.undo(cp[1])
                _, _, goal, depth, nxt, cands, i, n = cp
                self._count_retry(goal, limit)
                args = goal.args if type(goal) is Struct else ()
                cont = self._try_clauses(cands, i, n, goal, args, depth, nxt, cps, b)
                if cont is not _FAIL:
                    return cont
            elif kind == _CP_GEN:
                # the builtin undoes its own bindings on resumption; we undo only what came after it
                b.undo(cp[2])
                self._count_retry(cp[5], limit)
                try:
                    next(cp[3])
                except StopIteration:
                    cps.pop()
                    b.undo(cp[1])
                    continue
                cp[2] = len(b.trail)
                return cp[4]
            else:  # _CP_FINDALL: the goal has no more solutions; deliver the list
                cps.pop()
                b.undo(cp[1])
                mark = len(b.trail)
                if b.unify(make_list(cp[2]), cp[3]):
                    return cp[4]
                b.undo(mark)
        return _FAIL

    def _count_retry(self, goal: Term, limit: int) -> None:
        self.steps += 1
        if self.steps > limit:
            raise self._steps_error(goal)

    def _cut(self, cps: list, height: int) -> None:
        if len(cps) > height:
            dropped = cps[height:]
            del cps[height:]
            gens = [cp[3] for cp in dropped if cp[0] == _CP_GEN]
            if gens:
                self._close_committed(gens)

    # ------------------------------------------------------------ errors

    def _depth_error(self, goal: Term) -> StepError:
        return fail(
            f"recursion deeper than {self.limits.max_depth} levels calling '{_indicator(goal)}'",
            goal.span,
            hint="a recursive rule that never reaches its base case? (the limit is Limits.max_depth)",
        )

    def _steps_error(self, goal: Term) -> StepError:
        return fail(
            f"more than {self.limits.max_steps} inference steps, at '{_indicator(goal)}': an endless loop?",
            goal.span,
            hint=STEPS_HINT,
        )

    def _unknown(self, goal: Term, key: tuple[str, int]) -> StepError:
        name = f"{key[0]}/{key[1]}"
        known = sorted(f"{n}/{a}" for n, a in self.predicates() if not n.startswith("$"))
        return fail(f"unknown predicate '{name}'{did_you_mean(name, known)}", goal.span)


def _ensure_recursion_limit() -> None:
    if sys.getrecursionlimit() < _RECURSION_LIMIT:
        sys.setrecursionlimit(_RECURSION_LIMIT)


def _indicator(goal: Term) -> str:
    if type(goal) is Struct:
        return goal.indicator
    return f"{goal}/0"

