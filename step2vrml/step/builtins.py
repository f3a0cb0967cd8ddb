"""The engine's library predicates: (engine, arguments, bindings, span) in, True/False or an iterator of solutions out.

Each builtin is registered under (name, arity) in `BUILTINS`. A deterministic
one returns True or False (the engine undoes partial bindings on False); a
nondeterministic one returns an iterator that binds, yields once per
solution and undoes its own bindings *after* each yield (never in a
`finally`, so a cut that closes it keeps the current solution). Control
constructs (`,`, `;`, `->`, `\\+`, `!`, call/N, findall/3, forall/2) live in
the engine itself. Bad arguments raise StepError at the goal's span.
"""

from __future__ import annotations

import re
from typing import Callable, Iterator

from ..diagnostics import Span, StepError, fail
from .arith import COMPARISONS, compare_numbers, eval_arith
from .syntax import CONS, NIL, Atom, Number, String, Struct, Term, Var, format_term, list_items, make_list
from .terms import compare_terms, describe

Result = bool | Iterator[None]
BUILTINS: dict[tuple[str, int], Callable[..., Result]] = {}

# User clauses may replace a library predicate (member/2, last/2...), but not these:
# a script redefining `is` or `=` would silently change what every rule means.
PROTECTED = frozenset(
    [(op, 2) for op in ("=", "\\=", "==", "\\==", "@<", "@>", "@=<", "@>=", "is", "=..")]
    + [(op, 2) for op in ("=:=", "=\\=", "<", ">", "=<", ">=")]
    + [(t, 1) for t in ("var", "nonvar", "number", "integer", "float", "atom", "string", "atomic", "compound")]
    + [("callable", 1), ("is_list", 1), ("functor", 3), ("arg", 3), ("copy_term", 2), ("compare", 3)]
)


def builtin(name: str, arity: int):
    def register(fn):
        BUILTINS[(name, arity)] = fn
        return fn

    return register


# Every atom, string, list and compound a builtin builds is counted against the
# engine's Limits (max_term_size for one term, max_built in all), so a slip like
# numlist(1, 10 ** 12, L) or atom_concat doubling in a loop is a StepError
# rather than a hung compiler or gigabytes of memory.

# ---------------------------------------------------------------- term helpers


def goal_of(name: str, args: tuple[Term, ...], span: Span | None) -> Struct:
    return Struct(name, args, span)


def unbound_error(name: str, args, n: int, span) -> StepError:
    return fail(f"argument {n} of '{describe(goal_of(name, args, span))}' is not bound", span)


def type_error(name: str, args, n: int, expected: str, span, got: Term) -> StepError:
    return fail(
        f"argument {n} of '{describe(goal_of(name, args, span))}' should be {expected}, not '{describe(got)}'", span
    )


def _text(term: Term) -> str | None:
    """The text of an atomic term (atom, string or number), None for anything else."""
    kind = type(term)
    if kind is Atom:
        return term.name
    if kind is String:
        return term.value
    if kind is Number:
        return str(term.value)
    return None


def need_text(name, args, n, b, span) -> str:
    term = b.deref(args[n - 1])
    if type(term) is Var:
        raise unbound_error(name, args, n, span)
    text = _text(term)
    if text is None:
        raise type_error(name, args, n, "an atom", span, term)
    return text


def check_size(engine, size: int, name: str, args, span) -> None:
    """Count a term of `size` characters or items that `name` is about to build (Engine.check_built)."""
    if size > 256 or engine.built + size > engine.limits.max_built:  # small terms: just count them
        engine.check_built(size, f"'{describe(goal_of(name, args, span))}'", span)
    else:
        engine.built += size


def built_text(engine, text: str, name: str, args, span) -> str:
    """`text`, once counted as a term the builtin `name` builds."""
    check_size(engine, len(text), name, args, span)
    return text


def need_int(name, args, n, b, span, unbound_ok: bool = False) -> int | None:
    term = b.deref(args[n - 1])
    if type(term) is Var:
        if unbound_ok:
            return None
        raise unbound_error(name, args, n, span)
    if type(term) is not Number or type(term.value) is not int:
        raise type_error(name, args, n, "an integer", span, term)
    return term.value


def proper_list(name, args, n, b, span) -> list[Term]:
    """The items (not resolved) of argument n, which must be a proper list."""
    items, tail = partial_list(args[n - 1], b)
    if type(tail) is Var:
        raise unbound_error(name, args, n, span)
    if tail != NIL:
        raise type_error(name, args, n, "a list", span, args[n - 1])
    return items


def partial_list(term: Term, b) -> tuple[list[Term], Term]:
    """Items of a list known so far and its (dereferenced) tail, following bindings cell by cell."""
    items: list[Term] = []
    tail = term
    for cell in list_cells(term, b):
        items.append(cell.args[0])
        tail = cell.args[1]
    return items, b.deref(tail)


def _is_cell(term: Term) -> bool:
    return type(term) is Struct and term.functor == CONS and len(term.args) == 2


def list_cells(term: Term, b) -> Iterator[Struct]:
    """The cons cells of a (possibly partial) list, in order; a cyclic list is a StepError.

    Brent's cycle check: each cell is compared with one remembered at the last power of two.
    """
    term = b.deref(term)
    saved, power, steps = None, 1, 0
    while _is_cell(term):
        yield term
        if steps == power:
            saved, power, steps = term, power * 2, 0
        term = b.deref(term.args[1])
        steps += 1
        if term is saved:
            raise fail("a cyclic list (there is no occurs check)", term.span)


# ---------------------------------------------------------------- unification and comparison


@builtin("=", 2)
def _eq(engine, args, b, span) -> Result:
    return b.unify(args[0], args[1])


@builtin("\\=", 2)
def _neq(engine, args, b, span) -> Result:
    mark = b.mark()
    ok = b.unify(args[0], args[1])
    b.undo(mark)
    return not ok


def _order_builtin(name: str, test: Callable[[int], bool]) -> None:
    BUILTINS[(name, 2)] = lambda engine, args, b, span: test(compare_terms(args[0], args[1], b))


for _name, _test in (
    ("==", lambda c: c == 0), ("\\==", lambda c: c != 0), ("@<", lambda c: c < 0),
    ("@>", lambda c: c > 0), ("@=<", lambda c: c <= 0), ("@>=", lambda c: c >= 0),
):  # fmt: skip
    _order_builtin(_name, _test)


@builtin("compare", 3)
def _compare(engine, args, b, span) -> Result:
    c = compare_terms(args[1], args[2], b)
    return b.unify(args[0], Atom("<" if c < 0 else ">" if c > 0 else "="))


@builtin("is", 2)
def _is(engine, args, b, span) -> Result:
    return b.unify(args[0], Number(eval_arith(args[1], b, goal_of("is", args, span))))


def _comparison(op: str) -> None:
    def compare(engine, args, b, span) -> Result:
        goal = goal_of(op, args, span)
        return compare_numbers(op, eval_arith(args[0], b, goal), eval_arith(args[1], b, goal))

    BUILTINS[(op, 2)] = compare


for _op in COMPARISONS:
    _comparison(_op)


# ---------------------------------------------------------------- type checks

_TYPE_TESTS: dict[str, Callable[[Term], bool]] = {
    "var": lambda t: type(t) is Var,
    "nonvar": lambda t: type(t) is not Var,
    "number": lambda t: type(t) is Number,
    "integer": lambda t: type(t) is Number and type(t.value) is int,
    "float": lambda t: type(t) is Number and type(t.value) is float,
    "atom": lambda t: type(t) is Atom,
    "string": lambda t: type(t) is String,
    "atomic": lambda t: type(t) in (Atom, Number, String),
    "compound": lambda t: type(t) is Struct,
    "callable": lambda t: type(t) in (Atom, Struct),
}
for _name, _test in _TYPE_TESTS.items():
    BUILTINS[(_name, 1)] = lambda engine, args, b, span, _test=_test: _test(b.deref(args[0]))


@builtin("is_list", 1)
def _is_list(engine, args, b, span) -> Result:
    return partial_list(args[0], b)[1] == NIL


# ---------------------------------------------------------------- building and taking apart terms


@builtin("functor", 3)
def _functor(engine, args, b, span) -> Result:
    term = b.deref(args[0])
    if type(term) is Struct:
        return b.unify(args[1], Atom(term.functor)) and b.unify(args[2], Number(len(term.args)))
    if type(term) is not Var:
        return b.unify(args[1], term) and b.unify(args[2], Number(0))
    name = b.deref(args[1])
    arity = need_int("functor", args, 3, b, span)
    if type(name) is Var:
        raise unbound_error("functor", args, 2, span)
    if arity < 0:
        raise type_error("functor", args, 3, "a non-negative integer", span, args[2])
    check_size(engine, arity, "functor", args, span)
    if arity == 0:
        return b.unify(term, name)
    if type(name) is not Atom:
        raise type_error("functor", args, 2, "an atom", span, name)
    return b.unify(term, Struct(name.name, tuple(engine.fresh_var() for _ in range(arity)), span))


@builtin("arg", 3)
def _arg(engine, args, b, span) -> Result:
    term = b.deref(args[1])
    if type(term) is not Struct:
        raise type_error("arg", args, 2, "a compound term", span, term)
    n = need_int("arg", args, 1, b, span, unbound_ok=True)
    if n is not None:
        return 1 <= n <= len(term.args) and b.unify(args[2], term.args[n - 1])
    return _enumerate_args(args, term, b)


def _enumerate_args(args, term: Struct, b) -> Iterator[None]:
    mark = b.mark()
    for i, value in enumerate(term.args, 1):
        if b.unify(args[0], Number(i)) and b.unify(args[2], value):
            yield
        b.undo(mark)


@builtin("=..", 2)
def _univ(engine, args, b, span) -> Result:
    term = b.deref(args[0])
    if type(term) is Struct:
        check_size(engine, len(term.args) + 1, "=..", args, span)
        return b.unify(args[1], make_list([Atom(term.functor), *term.args]))
    if type(term) is not Var:
        return b.unify(args[1], make_list([term]))
    items = proper_list("=..", args, 2, b, span)
    if not items:
        raise type_error("=..", args, 2, "a non-empty list", span, args[1])
    head = b.deref(items[0])
    if len(items) == 1:
        return b.unify(term, head)
    if type(head) is not Atom:
        raise type_error("=..", args, 2, "a list starting with an atom", span, head)
    return b.unify(term, Struct(head.name, tuple(items[1:]), span))


@builtin("copy_term", 2)
def _copy_term(engine, args, b, span) -> Result:
    return b.unify(args[1], b.copy(args[0], engine))


# ---------------------------------------------------------------- integers


@builtin("between", 3)
def _between(engine, args, b, span) -> Result:
    low = need_int("between", args, 1, b, span)
    top = b.deref(args[1])
    high = None if type(top) is Atom and top.name in ("inf", "infinite") else need_int("between", args, 2, b, span)
    x = need_int("between", args, 3, b, span, unbound_ok=True)
    if x is not None:
        return low <= x and (high is None or x <= high)
    return _count_up(args[2], low, high, b)


def _count_up(var: Term, low: int, high: int | None, b) -> Iterator[None]:
    mark = b.mark()
    i = low
    while high is None or i <= high:
        b.unify(var, Number(i))
        yield
        b.undo(mark)
        i += 1


@builtin("succ", 2)
def _succ(engine, args, b, span) -> Result:
    x = need_int("succ", args, 1, b, span, unbound_ok=True)
    if x is not None:
        if x < 0:
            raise type_error("succ", args, 1, "a non-negative integer", span, args[0])
        return b.unify(args[1], Number(x + 1))
    y = need_int("succ", args, 2, b, span)
    if y < 0:
        raise type_error("succ", args, 2, "a non-negative integer", span, args[1])
    return y > 0 and b.unify(args[0], Number(y - 1))


@builtin("plus", 3)
def _plus(engine, args, b, span) -> Result:
    x, y, z = (need_int("plus", args, i, b, span, unbound_ok=True) for i in (1, 2, 3))
    if x is not None and y is not None:
        return b.unify(args[2], Number(x + y))
    if x is not None and z is not None:
        return b.unify(args[1], Number(z - x))
    if y is not None and z is not None:
        return b.unify(args[0], Number(z - y))
    raise unbound_error("plus", args, 1 if x is None else 2, span)


# ---------------------------------------------------------------- atoms and strings

_NUMBER = re.compile(r"[+-]?(\d+\.\d+([eE][+-]?\d+)?|\d+[eE][+-]?\d+|\d+)\Z")


def parse_number(text: str) -> int | float | None:
    """Prolog number syntax (no radix or character forms); None when the text is not a number."""
    text = text.strip()
    if not _NUMBER.match(text):
        return None
    return float(text) if any(c in text for c in ".eE") else int(text)


def _text_builtin(
    name: str,
    to_items: Callable[[str], list[Term]],
    from_items: Callable[[list[Term]], str | None],
    make: Callable[[str], Term | None],
) -> None:
    """name(Atomic, List): atomic -> list when the first is bound, else list -> atomic."""

    def convert(engine, args, b, span) -> Result:
        first = b.deref(args[0])
        if type(first) is not Var:
            text = _text(first)
            if text is None:
                raise type_error(name, args, 1, "an atom", span, first)
            check_size(engine, len(text), name, args, span)
            return b.unify(args[1], make_list(to_items(text)))
        items = [b.deref(i) for i in proper_list(name, args, 2, b, span)]
        text = from_items(items)
        if text is None:
            raise type_error(name, args, 2, "a list of characters or codes", span, args[1])
        check_size(engine, len(text), name, args, span)
        value = make(text)
        if value is None:
            raise fail(f"'{text}' is not a number in '{describe(goal_of(name, args, span))}'", span)
        return b.unify(first, value)

    BUILTINS[(name, 2)] = convert


def _from_codes(items: list[Term]) -> str | None:
    if all(type(i) is Number and type(i.value) is int and 0 <= i.value < 0x110000 for i in items):
        return "".join(chr(i.value) for i in items)
    return None


def _from_chars(items: list[Term]) -> str | None:
    texts = [_text(i) if type(i) in (Atom, String) else None for i in items]
    return "".join(texts) if all(t is not None and len(t) == 1 for t in texts) else None


def _as_number(text: str) -> Term | None:
    value = parse_number(text)
    return None if value is None else Number(value)


_codes = lambda text: [Number(ord(c)) for c in text]  # noqa: E731
_chars = lambda text: [Atom(c) for c in text]  # noqa: E731
_text_builtin("atom_codes", _codes, _from_codes, Atom)
_text_builtin("atom_chars", _chars, _from_chars, Atom)
_text_builtin("string_chars", _chars, _from_chars, String)
_text_builtin("string_codes", _codes, _from_codes, String)
_text_builtin("number_codes", _codes, _from_codes, _as_number)
_text_builtin("number_chars", _chars, _from_chars, _as_number)


@builtin("char_code", 2)
def _char_code(engine, args, b, span) -> Result:
    char = b.deref(args[0])
    if type(char) is Atom:
        return len(char.name) == 1 and b.unify(args[1], Number(ord(char.name)))
    code = need_int("char_code", args, 2, b, span)
    return 0 <= code < 0x110000 and b.unify(char, Atom(chr(code)))


@builtin("atom_length", 2)
def _atom_length(engine, args, b, span) -> Result:
    return b.unify(args[1], Number(len(need_text("atom_length", args, 1, b, span))))


BUILTINS[("string_length", 2)] = _atom_length


@builtin("atom_concat", 3)
def _atom_concat(engine, args, b, span) -> Result:
    x, y = b.deref(args[0]), b.deref(args[1])
    if type(x) is not Var and type(y) is not Var:
        left, right = need_text("atom_concat", args, 1, b, span), need_text("atom_concat", args, 2, b, span)
        check_size(engine, len(left) + len(right), "atom_concat", args, span)
        return b.unify(args[2], Atom(left + right))
    whole = need_text("atom_concat", args, 3, b, span)
    return _splits(engine, args, whole, b, span)


def _splits(engine, args, whole: str, b, span) -> Iterator[None]:
    mark = b.mark()
    for i in range(len(whole) + 1):
        check_size(engine, len(whole), "atom_concat", args, span)
        if b.unify(args[0], Atom(whole[:i])) and b.unify(args[1], Atom(whole[i:])):
            yield
        b.undo(mark)


@builtin("sub_atom", 5)
def _sub_atom(engine, args, b, span) -> Iterator[None]:
    text = need_text("sub_atom", args, 1, b, span)
    sub = b.deref(args[4])
    n = len(text)
    if type(sub) is not Var:
        wanted = need_text("sub_atom", args, 5, b, span)
        places = ((i, len(wanted)) for i in range(n - len(wanted) + 1) if text.startswith(wanted, i))
    else:
        places = ((i, k) for i in range(n + 1) for k in range(n - i + 1))
    mark = b.mark()
    for i, k in places:
        engine.tick(span, "'sub_atom/5'")  # the places that fail to unify cost steps too
        check_size(engine, k, "sub_atom", args, span)
        if (
            b.unify(args[1], Number(i)) and b.unify(args[2], Number(k))
            and b.unify(args[3], Number(n - i - k)) and b.unify(args[4], Atom(text[i : i + k]))
        ):  # fmt: skip
            yield
        b.undo(mark)


def _text_pair(name: str, make_second: Callable[[str], Term], make_first: Callable[[str], Term | None] | None):
    """name(A, B): B from A's text when A is bound, else (if make_first is given) A from B's text."""

    def convert(engine, args, b, span) -> Result:
        if type(b.deref(args[0])) is not Var or make_first is None:
            return b.unify(args[1], make_second(built_text(engine, need_text(name, args, 1, b, span), name, args, span)))
        value = make_first(built_text(engine, need_text(name, args, 2, b, span), name, args, span))
        return value is not None and b.unify(args[0], value)

    BUILTINS[(name, 2)] = convert


_text_pair("atom_string", String, Atom)
_text_pair("number_string", String, _as_number)
_text_pair("upcase_atom", lambda t: Atom(t.upper()), None)
_text_pair("downcase_atom", lambda t: Atom(t.lower()), None)


@builtin("atom_number", 2)
def _atom_number(engine, args, b, span) -> Result:
    if type(b.deref(args[0])) is not Var:
        value = _as_number(need_text("atom_number", args, 1, b, span))
        return value is not None and b.unify(args[1], value)
    number = b.deref(args[1])
    if type(number) is Var:
        raise unbound_error("atom_number", args, 1, span)
    if type(number) is not Number:
        raise type_error("atom_number", args, 2, "a number", span, number)
    return b.unify(args[0], Atom(built_text(engine, str(number.value), "atom_number", args, span)))


@builtin("atomic_list_concat", 2)
def _atomic_list_concat(engine, args, b, span) -> Result:
    return b.unify(args[1], Atom(_join(engine, "atomic_list_concat", args, "", b, span)))


@builtin("atomic_list_concat", 3)
def _atomic_list_concat3(engine, args, b, span) -> Result:
    sep = need_text("atomic_list_concat", args, 2, b, span)
    if type(b.deref(args[2])) is Var or partial_list(args[0], b)[1] == NIL:
        return b.unify(args[2], Atom(_join(engine, "atomic_list_concat", args, sep, b, span)))
    if not sep:
        raise type_error("atomic_list_concat", args, 2, "a non-empty separator", span, args[1])
    parts = need_text("atomic_list_concat", args, 3, b, span).split(sep)
    check_size(engine, len(parts), "atomic_list_concat", args, span)
    return b.unify(args[0], make_list(Atom(part) for part in parts))


def _join(engine, name, args, sep: str, b, span) -> str:
    parts = []
    size = 0
    for item in proper_list(name, args, 1, b, span):
        text = _text(b.deref(item))
        if text is None:
            raise type_error(name, args, 1, "a list of atomic terms", span, item)
        parts.append(text)
        size += len(text) + len(sep)
    check_size(engine, size, name, args, span)
    return sep.join(parts)


# ---------------------------------------------------------------- format_atom/3

_DIRECTIVE = re.compile(r"~(\d*)([waqpdfesn~])")


@builtin("format_atom", 3)
def _format_atom(engine, args, b, span) -> Result:
    fmt = need_text("format_atom", args, 1, b, span)
    values = b.deref(args[1])
    items, tail = partial_list(values, b)
    if tail != NIL:
        items = [values]  # a single argument need not be wrapped in a list
    queue = list(items)
    goal = goal_of("format_atom", args, span)

    def expand(match: re.Match) -> str:
        digits, code = match.groups()
        if code == "~":
            return "~"
        if code == "n":
            return "\n" * min(int(digits or 1), 100)
        if not queue:
            raise fail(f"not enough arguments for '{fmt}' in '{describe(goal)}'", span)
        return _directive(code, digits, b.resolve(queue.pop(0)), goal, b)

    text = _DIRECTIVE.sub(expand, fmt)
    if queue:
        raise fail(f"too many arguments for '{fmt}' in '{describe(goal)}'", span)
    return b.unify(args[2], Atom(built_text(engine, text, "format_atom", args, span)))


def _directive(code: str, digits: str, value: Term, goal: Struct, b) -> str:
    if code in "waqp":
        text = _text(value) if type(value) in (Atom, String) else None
        return text if text is not None else re.sub(r"#\d+", "", format_term(value))
    if code == "s":
        items, _ = list_items(value)
        return _from_codes(items) or _from_chars(items) or ""
    number = eval_arith(value, b, goal)
    if code == "d":
        if type(number) is not int:
            raise fail(f"~d needs an integer, got {number!r} in '{describe(goal)}'", goal.span)
        return str(number)
    places = min(int(digits), 100) if digits else 6
    return f"{number:.{places}{code}}"


