"""Terms at run time: a substitution (Bindings, with a trail) and the utilities every stage shares on it.

`Bindings` maps variable names to terms; `deref`, `unify`, `resolve` and
`copy` work through it without Python recursion, so million-element lists
are fine. Also here: the standard order of terms (`compare_terms`), the
first-argument index key, conversion to Python values, and how a term is
shown in a message (`describe`: its source text when the span is known).
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Callable, Mapping

from ..diagnostics import SOURCES, Span, fail
from .syntax import CONS, NIL, Atom, Number, String, Struct, Term, Var, format_term, list_items

if TYPE_CHECKING:
    from .engine import Engine


def plain_name(name: str) -> str:
    """A variable's name as written: renaming appends '#<n>' (X#17 -> X)."""
    return name.split("#", 1)[0]


def source_text(span: Span | None) -> str | None:
    """The exact source text a span covers, when the file is registered and the span is one line."""
    if span is None or span.end_line != span.line or not span.end_column:
        return None
    text = SOURCES.texts.get(span.file)
    if text is None:
        return None
    lines = text.splitlines()
    if not 1 <= span.line <= len(lines):
        return None
    return lines[span.line - 1][span.column - 1 : span.end_column] or None


def describe(term: Term) -> str:
    """A term for a message: its source text if known, else its printed form with renaming suffixes removed."""
    text = source_text(term.span)
    if text is not None:
        return text
    return re.sub(r"#\d+", "", format_term(term))


# Unifying two cyclic terms (possible without an occurs check) would never end
# by plain descent. Past this many compound pairs, unify remembers the pairs it
# has met and takes a repeated one as already unified (rational-tree unification),
# which ends on cycles and is still exact on ordinary terms.
_TRACK_PAIRS_AFTER = 50_000


class Bindings:
    """Mutable substitution with a trail (bind/undo), so backtracking is cheap.

    `values` maps a variable's name to its binding (maybe another variable);
    `trail` lists bound names in binding order; `mark()` is the trail length
    and `undo(mark)` unbinds everything bound since.
    """

    __slots__ = ("values", "trail")

    def __init__(self, values: Mapping[str, Term] | None = None) -> None:
        self.values: dict[str, Term] = dict(values or {})
        self.trail: list[str] = []

    def deref(self, term: Term) -> Term:
        values = self.values
        while type(term) is Var:
            bound = values.get(term.name)
            if bound is None:
                return term
            term = bound
        return term

    def bind(self, var: Var, value: Term) -> None:
        """Bind an unbound (dereferenced) variable."""
        self.values[var.name] = value
        self.trail.append(var.name)

    def mark(self) -> int:
        return len(self.trail)

    def undo(self, mark: int) -> None:
        trail = self.trail
        if len(trail) > mark:
            values = self.values
            for name in trail[mark:]:
                del values[name]
            del trail[mark:]

    def unify(self, a: Term, b: Term) -> bool:
        values, trail = self.values, self.trail
        todo: list | None = None
        pairs = 0
        seen: set | None = None
        repeated = False
        while True:
            while type(a) is Var and a.name in values:
                a = values[a.name]
            while type(b) is Var and b.name in values:
                b = values[b.name]
            if a is not b:
                ta, tb = type(a), type(b)
                if ta is Var:
                    if tb is not Var or a.name != b.name:
                        values[a.name] = b
                        trail.append(a.name)
                elif tb is Var:
                    values[b.name] = a
                    trail.append(b.name)
                elif ta is Struct:
                    if tb is not Struct or a.functor != b.functor or len(a.args) != len(b.args):
                        return False
                    pairs += 1
                    if pairs > _TRACK_PAIRS_AFTER:
                        seen = seen if seen is not None else set()
                        pair = (id(a), id(b))
                        repeated = pair in seen
                        seen.add(pair)
                    aa, ba = a.args, b.args
                    if aa and not repeated:
                        if len(aa) > 1:
                            if todo is None:
                                todo = []
                            todo.extend(zip(aa[:-1], ba[:-1]))
                        a, b = aa[-1], ba[-1]
                        continue
                elif ta is not tb:
                    return False
                elif ta is Number:
                    if a.value != b.value or type(a.value) is not type(b.value):
                        return False
                elif ta is Atom:
                    if a.name != b.name:
                        return False
                elif a.value != b.value:  # String
                    return False
            if not todo:
                return True
            a, b = todo.pop()

    def resolve(self, term: Term) -> Term:
        return _rebuild(term, self, None)

    def copy(self, term: Term, engine: "Engine") -> Term:
        """The resolved term with its unbound variables replaced by fresh ones (copy_term)."""
        renames: dict[str, Var] = {}

        def fresh(var: Var) -> Var:
            new = renames.get(var.name)
            if new is None:
                new = renames[var.name] = engine.fresh_var(var.name)
            return new

        return _rebuild(term, self, fresh)

    def lookup(self, name: str) -> Term:
        """The resolved value of the variable called `name` (itself when unbound)."""
        return self.resolve(Var(name))


def _rebuild(term: Term, b: Bindings, fresh: Callable[[Var], Var] | None) -> Term:
    """Substitute bindings all the way down without Python recursion; a cycle is a StepError."""
    out: list[Term] = []
    active: set[str] = set()  # bound variables being expanded on the current path
    stack: list = [(0, term)]
    values = b.values
    while stack:
        op, item = stack.pop()
        if op == 1:  # build a compound from its rebuilt arguments
            n = len(item.args)
            args = tuple(out[-n:])
            del out[-n:]
            same = all(x is y for x, y in zip(args, item.args))
            out.append(item if same else Struct(item.functor, args, item.span))
            continue
        if op == 2:  # leave a bound variable's expansion
            active.discard(item)
            continue
        while type(item) is Var and item.name in values:
            if item.name in active:
                raise fail(f"cyclic term through '{plain_name(item.name)}' (there is no occurs check)", item.span)
            active.add(item.name)
            stack.append((2, item.name))
            item = values[item.name]
        if type(item) is Struct and item.args:
            stack.append((1, item))
            stack.extend((0, a) for a in reversed(item.args))
        elif type(item) is Var and fresh is not None:
            out.append(fresh(item))
        else:
            out.append(item)
    return out[0]


def term_key(term: Term):
    """First-argument index key: equal keys iff the principal functors could unify."""
    kind = type(term)
    if kind is Atom:
        return term.name
    if kind is Struct:
        return (term.functor, len(term.args))
    if kind is Number:
        return (term.value, type(term.value))
    if kind is String:
        return ('"', term.value, 0)
    return None


def to_python(term: Term, bindings: "Bindings") -> object:
    """Numbers -> int/float, atoms and strings -> str, proper lists -> list;
    other terms resolved (unbound variables stay Var)."""
    term = bindings.deref(term)
    kind = type(term)
    if kind is Number:
        return term.value
    if kind is Atom:
        return [] if term.name == "[]" else term.name
    if kind is String:
        return term.value
    if kind is Struct and term.functor == CONS:
        items, tail = list_items(bindings.resolve(term))
        if tail == NIL:
            return [to_python(item, bindings) for item in items]
    return bindings.resolve(term)


_ORDER = {Var: 0, Number: 1, Atom: 3, String: 4, Struct: 5}


def atomic_order_key(term: Term) -> tuple | None:
    """A sort key agreeing with compare_terms for a dereferenced non-compound term; None for a compound."""
    kind = type(term)
    if kind is Number:
        return (1, term.value, type(term.value) is int)
    if kind is Atom or kind is Var:
        return (_ORDER[kind], term.name, False)
    if kind is String:
        return (4, term.value, False)
    return None


def compare_terms(a: Term, b: Term, bindings: "Bindings") -> int:
    """Standard order: Var < Number < Atom < String < compound; numbers by value (1.0 before 1),
    compounds by arity, then name, then arguments left to right. -1, 0 or 1."""
    stack = [(a, b)]
    pairs = 0
    seen: set = set()
    while stack:
        x, y = stack.pop()
        x, y = bindings.deref(x), bindings.deref(y)
        if x is y:
            continue
        tx, ty = type(x), type(y)
        if tx is not ty:
            return -1 if _ORDER[tx] < _ORDER[ty] else 1
        if tx is Struct:
            kx, ky = (len(x.args), x.functor), (len(y.args), y.functor)
            if kx != ky:
                return -1 if kx < ky else 1
            pairs += 1
            if pairs > _TRACK_PAIRS_AFTER:  # as in unify: a repeated pair of cyclic terms counts as equal
                if (id(x), id(y)) in seen:
                    continue
                seen.add((id(x), id(y)))
            stack.extend(zip(reversed(x.args), reversed(y.args)))
            continue
        if tx is Number:
            kx, ky = (x.value, type(x.value) is int), (y.value, type(y.value) is int)
        elif tx is Var or tx is Atom:
            kx, ky = x.name, y.name
        else:
            kx, ky = x.value, y.value
        if kx != ky:
            return -1 if kx < ky else 1
    return 0


