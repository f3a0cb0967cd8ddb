"""The operators (seq, par, choice, disjunct, repeat, until, test, do, if_then_else): an operator's arguments and the start time in, its children run on the evaluator and the end time (or None: failed) out.

- `seq` chains; `par`/`parallel` start every child at t and end at the
  latest; `choice` picks one child with `random.Random(seed)`; `disjunct`
  tries children in order until one succeeds, taking back the motion and
  bindings of each failed one; `test(G)` fails unless G holds (its bindings
  are kept); `do(G)` runs G (a failing G fails the action, and world changes
  it made are taken back); `if_then_else(G, A, B)`; `until(A, G)` runs A
  while G holds (G is tested before each iteration, as the thesis says: "the
  action runs as long as the condition holds"). A failure propagates to the
  enclosing sequence; a failed top-level action is an error (evaluate.py).
- `repeat` and `until` run a fresh copy of their action's unbound variables
  each iteration, so one iteration's bindings do not constrain the next (and
  are not visible after the loop); every iteration of every loop counts
  toward Limits.max_iterations.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .arguments import count, label
from .diagnostics import fail
from .step.syntax import Struct

if TYPE_CHECKING:  # the evaluator runs the operators; they only call back into it
    from .evaluate import Evaluator


def _seq(ev: Evaluator, args, span, t, b, depth):
    return ev.run_seq(ev.action_list(args[0], b, span), t, b, depth, span)


def _par(ev: Evaluator, args, span, t, b, depth):
    end = t
    for item in ev.action_list(args[0], b, span):
        out = ev.eval(item, t, b, depth + 1, span)
        if out is None:
            return None
        end = max(end, out)
    return end


def _choice(ev: Evaluator, args, span, t, b, depth):
    items = ev.action_list(args[0], b, span)
    if not items:
        return ev.failed("choice([]) has nothing to choose from", span)
    return ev.eval(items[ev.rng.randrange(len(items))], t, b, depth + 1, span)


def _disjunct(ev: Evaluator, args, span, t, b, depth):
    for item in ev.action_list(args[0], b, span):
        mark, bmark = ev.timeline.mark(), b.mark()
        out = ev.eval(item, t, b, depth + 1, span)
        if out is not None:
            return out
        ev.timeline.rollback(mark)
        b.undo(bmark)
    return ev.failed(f"no alternative of {label(Struct('disjunct', args))} succeeded", span)


def _repeat(ev: Evaluator, args, span, t, b, depth):
    n = count(ev, args[1], b, span, "the repeat count")
    if n > ev.limits.max_iterations:
        raise fail(f"repeat count {n} is more than the limit of {ev.limits.max_iterations} iterations", span)
    for _ in range(n):
        _count_iteration(ev, span)
        out = ev.eval(ev.fresh_copy(args[0], b, span), t, b, depth + 1, span)
        if out is None:
            return None
        t = out
    return t


def _count_iteration(ev: Evaluator, span) -> None:
    ev.iterations += 1
    if ev.iterations > ev.limits.max_iterations:
        raise fail(f"more than {ev.limits.max_iterations} repeat/until iterations in all (loops inside loops "
                   f"multiply)", span, hint="the limit is Limits.max_iterations")


def _until(ev: Evaluator, args, span, t, b, depth):
    for _ in range(ev.limits.max_iterations):
        _count_iteration(ev, span)
        action, goal = ev.fresh_copy(Struct("$until", args), b, span).args
        ev.world.now = t
        if not ev.engine.first(goal, b):
            return t
        out = ev.eval(action, t, b, depth + 1, span)
        if out is None:
            return None
        t = out
    raise fail(f"{label(Struct('until', args))} did not stop after {ev.limits.max_iterations} iterations",
               span, hint="the limit is Limits.max_iterations")


def _test(ev: Evaluator, args, span, t, b, depth):
    return ev.run_goal(args[0], t, b, span, lambda: f"{label(b.resolve(Struct('test', args)))} did not hold")


def _do(ev: Evaluator, args, span, t, b, depth):
    return ev.run_goal(args[0], t, b, span, lambda: f"{label(b.resolve(Struct('do', args)))} failed")


def _if_then_else(ev: Evaluator, args, span, t, b, depth):
    ev.world.now = t
    branch = args[1] if ev.engine.first(args[0], b) else args[2]
    return ev.eval(branch, t, b, depth + 1, span)


OPERATORS = {
    ("seq", 1): _seq,
    ("par", 1): _par,
    ("parallel", 1): _par,
    ("choice", 1): _choice,
    ("disjunct", 1): _disjunct,
    ("repeat", 2): _repeat,
    ("until", 2): _until,
    ("test", 1): _test,
    ("do", 1): _do,
    ("if_then_else", 3): _if_then_else,
}
