"""Typed AST of a STEP file: Prolog terms with source spans, and the sentences that hold them.

The parser (`parser.py`) produces a `Program`; the engine works on the terms.
Terms are immutable and compare by value (spans are ignored), so they can be
used directly by unification. Lists are Prolog lists: `'[|]'(Head, Tail)`
cells ending in the atom `[]`; `make_list`/`list_items` convert.
Operators become ordinary compound terms: `X is A + 1` is
`Struct('is', (Var('X'), Struct('+', (Var('A'), Number(1)))))`; a conjunction
`a, b` is `','(a, b)`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Union

from ..diagnostics import Span


@dataclass(frozen=True)
class Atom:
    name: str
    span: Span | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Var:
    """A logic variable; `_` (anonymous) is renamed apart by the parser (`_G1`, `_G2`...)."""

    name: str
    span: Span | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Number:
    value: int | float
    span: Span | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        return repr(self.value)


@dataclass(frozen=True)
class String:
    """A double-quoted string (kept as text, not a code list)."""

    value: str
    span: Span | None = field(default=None, compare=False, repr=False)

    def __str__(self) -> str:
        return '"' + self.value.replace("\\", "\\\\").replace('"', '\\"') + '"'


@dataclass(frozen=True)
class Struct:
    functor: str
    args: tuple["Term", ...]
    span: Span | None = field(default=None, compare=False, repr=False)

    @property
    def indicator(self) -> str:
        return f"{self.functor}/{len(self.args)}"

    def __str__(self) -> str:
        return format_term(self)


Term = Union[Atom, Var, Number, String, Struct]

NIL = Atom("[]")
CONS = "[|]"


def make_list(items: Iterable[Term], tail: Term = NIL, span: Span | None = None) -> Term:
    items = list(items)
    out = tail
    for item in reversed(items):
        out = Struct(CONS, (item, out), span)
    return out


def list_items(term: Term) -> tuple[list[Term], Term]:
    """([items], tail) of a list term; tail is NIL for a proper list."""
    items: list[Term] = []
    while isinstance(term, Struct) and term.functor == CONS and len(term.args) == 2:
        items.append(term.args[0])
        term = term.args[1]
    return items, term


# Characters XML 1.0 cannot hold (C0 controls but tab and line breaks, U+FFFE/FFFF, lone
# surrogates): text with one could never be written to .x3d or .html.
NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff\ud800-\udfff]")

_CHAINS = frozenset((CONS, ",", ";"))  # right-nested like a list: `a, b, c` is a chain, not a tower


def deepest(term: Term, limit: int, list_tails: bool = False) -> Term | None:
    """The first subterm nested more than `limit` levels deep, or None (iteratively: any depth is fine).

    A list's tail is at its list's own level unless `list_tails`, so a long
    list is shallow (so is a conjunction `a, b, c`); with `list_tails` every cell is one level deeper."""
    stack = [(term, 1)]
    while stack:
        t, d = stack.pop()
        if d > limit:
            return t
        if type(t) is Struct:
            if t.functor in _CHAINS and len(t.args) == 2 and not list_tails:
                stack.append((t.args[1], d))
                stack.append((t.args[0], d + 1))
            else:
                stack.extend((a, d + 1) for a in t.args)
    return None


def span_of(term: Term) -> Span | None:
    return term.span


def format_term(term: Term) -> str:
    """Prolog-ish text of a term, for messages (not a round-trip printer)."""
    if isinstance(term, Struct):
        if term.functor == CONS:
            items, tail = list_items(term)
            inner = ", ".join(format_term(t) for t in items)
            if tail != NIL:
                inner += " | " + format_term(tail)
            return f"[{inner}]"
        if len(term.args) == 2 and not term.functor[0].isalnum():
            sep = ", " if term.functor == "," else f" {term.functor} "
            parts = []
            while isinstance(term, Struct) and term.functor in (",", ";") and len(term.args) == 2 \
                    and sep.strip() == term.functor:  # a long chain, iteratively
                parts.append(format_term(term.args[0]))
                term = term.args[1]
            if parts:
                return sep.join([*parts, format_term(term)])
            return f"{format_term(term.args[0])}{sep}{format_term(term.args[1])}"
        return f"{term.functor}({', '.join(format_term(a) for a in term.args)})"
    return str(term)


@dataclass(frozen=True)
class Sentence:
    """One period-terminated top-level item, as written.

    Which kind it is (a rule, a fact, or a group of top-level actions) is
    decided by the engine with the whole program in view: `Head :- Body` and
    `script(...)` are rules, a comma-separated sequence is an action group,
    and a single term is an action when it names an action, else a fact.
    """

    term: Term
    span: Span
    # Facts read off the term alone (library.py: its depth check, the names its clause
    # calls), made once; the standard library's come with it from the cache (cache.py).
    memo: dict = field(default_factory=dict, compare=False, repr=False)


@dataclass
class Program:
    sentences: list[Sentence]
    filename: str
    source: str
