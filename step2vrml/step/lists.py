"""List predicates: (engine, arguments, bindings, span) in, True/False or an iterator of solutions out.

member/2, memberchk/2, append/3, length/2, nth0/3, nth1/3, reverse/2, last/2,
msort/2, sort/2, sum_list/2, max_list/2, min_list/2, numlist/3; the
conventions are those of builtins.py. The nondeterministic ones walk lists
iteratively, so long lists cost no Python recursion.
"""

from __future__ import annotations

import functools
from typing import Callable, Iterator

from .arith import eval_arith
from .builtins import BUILTINS, Result, builtin, check_size, goal_of, list_cells, need_int, partial_list, proper_list
from .syntax import CONS, NIL, Number, Struct, Term, Var, make_list
from .terms import atomic_order_key, compare_terms


@builtin("member", 2)
def _member(engine, args, b, span) -> Iterator[None]:
    mark = b.mark()
    for cell in list_cells(args[1], b):
        if b.unify(args[0], cell.args[0]):
            yield
        b.undo(mark)


@builtin("memberchk", 2)
def _memberchk(engine, args, b, span) -> Result:
    items, _ = partial_list(args[1], b)
    mark = b.mark()
    for item in items:
        if b.unify(args[0], item):
            return True
        b.undo(mark)
    return False


@builtin("append", 3)
def _append(engine, args, b, span) -> Result:
    items, tail = partial_list(args[0], b)
    if tail == NIL:
        check_size(engine, len(items), "append", args, span)
        return b.unify(args[2], make_list(items, args[1]))
    if type(tail) is not Var:
        return False
    return _append_splits(engine, args, b, span)


def _append_splits(engine, args, b, span) -> Iterator[None]:
    """append(A, B, C) with A open: walk A and C together, one list cell per solution."""
    mark = b.mark()
    a, c = args[0], args[2]
    while True:
        engine.tick(span)  # aliased arguments (append(L, [x], L)) loop without a solution
        step = b.mark()
        if b.unify(a, NIL) and b.unify(c, args[1]):
            yield
        b.undo(step)
        head, a_rest, c_rest = engine.fresh_var("H"), engine.fresh_var("T"), engine.fresh_var("R")
        if not (b.unify(a, Struct(CONS, (head, a_rest))) and b.unify(c, Struct(CONS, (head, c_rest)))):
            break
        a, c = a_rest, c_rest
    b.undo(mark)


@builtin("length", 2)
def _length(engine, args, b, span) -> Result:
    items, tail = partial_list(args[0], b)
    n = need_int("length", args, 2, b, span, unbound_ok=True)
    if tail == NIL:
        return b.unify(args[1], Number(len(items)))
    if type(tail) is not Var:
        return False
    if n is not None:
        extra = n - len(items)
        check_size(engine, extra, "length", args, span)
        return extra >= 0 and b.unify(tail, make_list(engine.fresh_var() for _ in range(extra)))
    return _grow_list(engine, args, items, tail, b, span)


def _grow_list(engine, args, items, tail, b, span) -> Iterator[None]:
    mark = b.mark()
    extra = 0
    while True:
        engine.tick(span)
        check_size(engine, extra, "length", args, span)
        if not b.unify(tail, make_list(engine.fresh_var() for _ in range(extra))):
            break
        if b.unify(args[1], Number(len(items) + extra)):
            yield
        elif type(b.deref(args[1])) is not Var:
            break  # the length was bound by the list itself (length(L, L)): no solution, ever
        b.undo(mark)
        extra += 1
    b.undo(mark)


def _nth(base: int):
    def nth(engine, args, b, span) -> Result:
        name = f"nth{base}"
        n = need_int(name, args, 1, b, span, unbound_ok=True)
        items, _ = partial_list(args[1], b)
        if n is not None:
            i = n - base
            return 0 <= i < len(items) and b.unify(args[2], items[i])
        return _enumerate_nth(args, items, base, b)

    return nth


def _enumerate_nth(args, items, base, b) -> Iterator[None]:
    mark = b.mark()
    for i, item in enumerate(items, base):
        if b.unify(args[2], item) and b.unify(args[0], Number(i)):
            yield
        b.undo(mark)


BUILTINS[("nth0", 3)] = _nth(0)
BUILTINS[("nth1", 3)] = _nth(1)


@builtin("reverse", 2)
def _reverse(engine, args, b, span) -> Result:
    items = proper_list("reverse", args, 1, b, span)
    check_size(engine, len(items), "reverse", args, span)
    return b.unify(args[1], make_list(reversed(items)))


@builtin("last", 2)
def _last(engine, args, b, span) -> Result:
    items = proper_list("last", args, 1, b, span)
    return bool(items) and b.unify(args[1], items[-1])


def _sorted(engine, name, args, b, span, dedupe: bool) -> list[Term]:
    items = [b.deref(t) for t in proper_list(name, args, 1, b, span)]
    check_size(engine, len(items), name, args, span)
    keys = [atomic_order_key(t) for t in items]
    if None not in keys:  # the common case, sorted by plain keys
        pairs = sorted(zip(keys, items), key=lambda pair: pair[0])
        if dedupe:
            pairs = [p for i, p in enumerate(pairs) if i == 0 or pairs[i - 1][0] != p[0]]
        return [item for _, item in pairs]
    items.sort(key=functools.cmp_to_key(lambda x, y: compare_terms(x, y, b)))
    if dedupe:
        items = [t for i, t in enumerate(items) if i == 0 or compare_terms(items[i - 1], t, b) != 0]
    return items


BUILTINS[("msort", 2)] = lambda e, args, b, span: b.unify(args[1], make_list(_sorted(e, "msort", args, b, span, False)))
BUILTINS[("sort", 2)] = lambda e, args, b, span: b.unify(args[1], make_list(_sorted(e, "sort", args, b, span, True)))


def _numbers(name, args, b, span) -> list[int | float]:
    goal = goal_of(name, args, span)
    return [eval_arith(item, b, goal) for item in proper_list(name, args, 1, b, span)]


@builtin("sum_list", 2)
def _sum_list(engine, args, b, span) -> Result:
    return b.unify(args[1], Number(sum(_numbers("sum_list", args, b, span))))


BUILTINS[("sumlist", 2)] = _sum_list


def _extreme(name: str, pick: Callable):
    def extreme(engine, args, b, span) -> Result:
        values = _numbers(name, args, b, span)
        return bool(values) and b.unify(args[1], Number(pick(values)))

    BUILTINS[(name, 2)] = extreme


_extreme("max_list", max)
_extreme("min_list", min)


@builtin("numlist", 3)
def _numlist(engine, args, b, span) -> Result:
    low, high = need_int("numlist", args, 1, b, span), need_int("numlist", args, 2, b, span)
    check_size(engine, high - low + 1, "numlist", args, span)
    return low <= high and b.unify(args[2], make_list(Number(i) for i in range(low, high + 1)))
