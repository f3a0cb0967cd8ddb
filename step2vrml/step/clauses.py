"""Clause compilation: a Clause in, its templates and a function that resolves a call against it out.

A clause is turned into templates once: an int is a variable slot, a tuple
`(functor, args, span)` a compound with variables, anything else a ground term
shared by every use. Resolving a call (`Compiled.run(args, bindings, suffix)
-> body goals, last first | None`) unifies the head against the call's
arguments; a clause variable first met in the head simply *is* the caller's
term, only variables first met elsewhere become fresh `Name#<n>` variables.
The first calls walk the templates; from the 20th the clause runs as Python
code written for it (`_CodeGen`), about twice as fast. `Predicate` keeps a
predicate's clauses with a first-argument index. A clause is templated when
it is first tried, so a run pays only for the clauses it reaches.

All of this depends on the clause alone, never on an evaluation, so it is
made once per Clause object (`compiled(clause)`, kept on the clause) and
once per list of clauses (`shared_predicate`, a bounded per-process cache):
a second Engine over the same library clauses pays only for a dictionary
lookup per predicate. A shared Predicate is never changed in place; an
engine that adds a clause to one works on its own `copy()`. Races between
threads (the authoring server) can at worst make something twice.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Iterable
from dataclasses import dataclass, field

from ..diagnostics import Span
from .syntax import Atom, Number, Struct, Term, Var
from .terms import term_key


@dataclass
class Clause:
    head: Term  # Atom or Struct
    body: Term  # Atom('true') for facts
    span: Span
    # Facts derived from the clause alone, made on first use and reused by every
    # engine and check that sees this Clause object: "compiled" (clauses.compiled),
    # and what library.py reads off its terms. Not part of the clause's value.
    memo: dict = field(default_factory=dict, compare=False, repr=False)


def clause_of(term: Term, span: Span) -> Clause:
    """A sentence's term as a clause: `H :- B` splits, anything else is a fact."""
    if isinstance(term, Struct) and term.functor == ":-" and len(term.args) == 2:
        return Clause(term.args[0], term.args[1], span)
    return Clause(term, Atom("true"), span)


class Compiled:
    """One clause as templates: ints are variable slots, tuples non-ground compounds, terms constants.

    Only the first-argument key is made up front (the index needs it); the
    templates are made when the clause is first tried (`prepare`), so a fact
    table of which a run reads three rows templates three clauses."""

    __slots__ = ("clause", "names", "head", "args", "body", "key", "whole_body", "run", "calls")

    def __init__(self, clause: Clause):
        self.clause = clause
        first = clause.head.args[0] if isinstance(clause.head, Struct) and clause.head.args else None
        self.key = None if first is None or type(first) is Var else term_key(first)
        self.calls = 0
        self.names = None  # with head, args, body, whole_body: made by prepare()
        self.run = self._first_call

    def prepare(self) -> "Compiled":
        """Make the templates (once; two threads may both make them, the same ones)."""
        if self.names is not None:
            return self
        made = self.clause.memo.get("templates")  # the cached stdlib brings its own (library.py)
        if made is None:
            made = self.clause.memo["templates"] = templates(self.clause.head, self.clause.body)
        self.head, self.args, self.whole_body, self.body, names = made
        self.names = names  # last: the templates are all there once names is
        return self

    def _first_call(self, args, b, sfx):
        self.prepare()
        self.run = self._warm_up  # generating code costs a few ms: only for clauses in use
        return self._warm_up(args, b, sfx)

    def _warm_up(self, args, b, sfx):
        self.calls += 1
        if self.calls >= _GENERATE_AFTER:  # >=: engines in two threads may both step past the count
            self.generate()
        return interpret(self, args, b, sfx)

    def generate(self) -> None:
        """Run as Python code written for the clause from now on (or templates, for a too-deep one)."""
        self.prepare()
        deep = max((_depth(t) for t in (*self.args, *self.body)), default=0) > _MAX_GENERATED_DEPTH
        self.run = _interpreted(self) if deep else _CodeGen(self).function()
        self.calls = _GENERATE_AFTER  # so _warm_up, if still running in another thread, does nothing new


def generate_tried(memos: Iterable[dict]) -> int:
    """Generate the code of every clause already tried (its memo holds a prepared Compiled still warming
    up); the number generated. The resident zygote does this after its warm-up, so a forked child neither
    interprets a library clause nor writes its code only to exit (the child's count is lost with it)."""
    done = 0
    for memo in memos:
        c = memo.get("compiled")
        if c is not None and c.names is not None and c.calls < _GENERATE_AFTER:
            c.generate()
            done += 1
    return done


def templates(head: Term, body: Term) -> tuple:
    """(head, head arguments, whole body, body goals last first, slot names) of a clause, as templates."""
    slots: dict[str, int] = {}
    head_t = template(head, slots)
    head_args = head.args if type(head) is Struct else ()
    args = tuple(template(a, slots) for a in head_args)  # a ground head still unifies per argument
    whole_body = template(body, slots)
    goals = tuple(template(g, slots) for g in reversed(conjuncts(body)))
    return head_t, args, whole_body, goals, tuple(slots)


def compiled(clause: Clause) -> "Compiled":
    """The clause's templates and resolver, made once per Clause object."""
    made = clause.memo.get("compiled")
    if made is None:
        made = clause.memo["compiled"] = Compiled(clause)
    return made


def conjuncts(body: Term) -> list[Term]:
    out: list[Term] = []
    stack = [body]
    while stack:
        goal = stack.pop()
        if type(goal) is Struct and goal.functor == "," and len(goal.args) == 2:
            stack.append(goal.args[1])
            stack.append(goal.args[0])
        elif not (type(goal) is Atom and goal.name == "true"):
            out.append(goal)
    return out


def template(term: Term, slots: dict[str, int]):
    kind = type(term)
    if kind is Var:
        return slots.setdefault(term.name, len(slots))
    if kind is Struct:
        args = tuple(template(a, slots) for a in term.args)
        if all(type(a) is not int and type(a) is not tuple for a in args):
            return term  # ground: shared, never copied
        return (term.functor, args, term.span)
    return term


def build(t, env: list, names: tuple[str, ...], suffix: str):
    kind = type(t)
    if kind is int:
        v = env[t]
        if v is None:
            v = env[t] = Var(names[t] + suffix)
        return v
    if kind is tuple:
        return Struct(t[0], tuple([build(a, env, names, suffix) for a in t[1]]), t[2])
    return t


# Python's compiler refuses expressions nested ~200 deep; clauses with deeper
# terms (long list literals with variables) stay with the template interpreter.
_MAX_GENERATED_DEPTH = 40
# A clause is interpreted for its first calls and compiled to Python on this one.
_GENERATE_AFTER = 20


def _depth(t) -> int:
    deepest, stack = 0, [(t, 1)]
    while stack:
        t, d = stack.pop()
        if type(t) is tuple:
            deepest = max(deepest, d)
            stack.extend((a, d + 1) for a in t[1])
    return deepest


def interpret(c: Compiled, args, b, sfx):
    """The generated function's contract, by walking the templates."""
    env = [None] * len(c.names)
    for t, x in zip(c.args, args):
        if not _unify_template(t, x, env, b, c.names, sfx):
            return None
    return tuple(build(g, env, c.names, sfx) for g in c.body)


def _interpreted(c: Compiled):
    return lambda args, b, sfx: interpret(c, args, b, sfx)


def _unify_template(t, x: Term, env: list, b, names, suffix) -> bool:
    kind = type(t)
    if kind is int:
        if env[t] is None:
            env[t] = x
            return True
        return b.unify(env[t], x)
    if kind is not tuple:
        return b.unify(t, x)
    x = b.deref(x)
    if type(x) is Var:
        b.bind(x, build(t, env, names, suffix))
        return True
    if type(x) is not Struct or x.functor != t[0] or len(x.args) != len(t[1]):
        return False
    return all(_unify_template(ta, xa, env, b, names, suffix) for ta, xa in zip(t[1], x.args))


class _CodeGen:
    """Writes one clause as a Python function `(args, b, sfx) -> body goals (last first) | None`.

    Interpreting templates costs a dispatch per node on every call; the
    generated code does the same unification and construction in straight
    lines (the nrev benchmark runs about twice as fast). Slots are locals
    `v<k>`; constants and spans are globals `K<i>`; nothing from the source is
    pasted into the code except through repr().
    """

    def __init__(self, compiled: "Compiled"):
        self.c = compiled
        self.lines: list[str] = []
        self.consts: dict[str, object] = {"Var": Var, "Struct": Struct, "Atom": Atom, "Number": Number}
        self.seen: set[int] = set()
        self.temps = 0

    def const(self, value) -> str:
        name = f"K{len(self.consts)}"
        self.consts[name] = value
        return name

    def emit(self, indent: int, line: str) -> None:
        self.lines.append("    " * indent + line)

    def function(self):
        c = self.c
        arity = len(c.args)
        self.emit(1, "values = b.values; trail = b.trail; unify = b.unify")
        if arity:
            self.emit(1, ", ".join(f"a{i}" for i in range(arity)) + ", = args")
        for i, t in enumerate(c.args):
            self.unify(t, f"a{i}", 1)
        self.fresh(_slots(c.body) - self.seen, 1)
        goals = ", ".join(self.build(g) for g in c.body)
        self.emit(1, f"return ({goals},)" if goals else "return ()")
        source = "def clause(args, b, sfx):\n" + "\n".join(self.lines) + "\n"
        namespace = dict(self.consts)
        exec(compile(source, f"<clause {c.clause.span}>", "exec"), namespace)
        return namespace["clause"]

    def fresh(self, slots: set[int], indent: int) -> None:
        for k in sorted(slots):
            self.emit(indent, f"v{k} = Var({self.c.names[k]!r} + sfx)")
        self.seen |= slots

    def build(self, t) -> str:
        if type(t) is int:
            return f"v{t}"
        if type(t) is tuple:
            args = "".join(self.build(a) + ", " for a in t[1])
            return f"Struct({t[0]!r}, ({args}), {self.const(t[2])})"
        return self.const(t)

    def deref(self, expr: str, indent: int) -> str:
        self.temps += 1
        x = f"x{self.temps}"
        self.emit(indent, f"{x} = {expr}")
        self.emit(indent, f"while type({x}) is Var and {x}.name in values:")
        self.emit(indent + 1, f"{x} = values[{x}.name]")
        return x

    def unify(self, t, expr: str, indent: int) -> None:
        if type(t) is int:
            if t in self.seen:
                self.emit(indent, f"if not unify(v{t}, {expr}): return None")
            else:
                self.emit(indent, f"v{t} = {expr}")
                self.seen.add(t)
            return
        x = self.deref(expr, indent)
        self.emit(indent, f"if type({x}) is Var:")
        before = set(self.seen)
        self.fresh(_slots((t,)) - before, indent + 1)
        self.emit(indent + 1, f"values[{x}.name] = {self.build(t)}; trail.append({x}.name)")
        self.seen = before
        if type(t) is tuple:
            self.emit(indent, f"elif type({x}) is Struct and {x}.functor == {t[0]!r} and len({x}.args) == {len(t[1])}:")
            self.emit(indent + 1, f"{x} = {x}.args")
            for i, a in enumerate(t[1]):
                self.unify(a, f"{x}[{i}]", indent + 1)
        elif type(t) is Atom:
            self.emit(indent, f"elif type({x}) is not Atom or {x}.name != {t.name!r}: return None")
        else:
            self.emit(indent, f"elif not unify({self.const(t)}, {x}): return None")
        if type(t) is tuple:
            self.emit(indent, "else: return None")


def _slots(templates) -> set[int]:
    out: set[int] = set()
    stack = list(templates)
    while stack:
        t = stack.pop()
        if type(t) is int:
            out.add(t)
        elif type(t) is tuple:
            stack.extend(t[1])
    return out


class Predicate:
    """The clauses of one user predicate, compiled on the predicate's first call, with a lazily
    built first-argument index.

    A run calls a few dozen of the standard library's ~400 predicates: compiling
    only those keeps a cold command from templating ~470 clauses it never uses.
    """

    __slots__ = ("clauses", "_compiled", "index", "unindexed")

    def __init__(self, clauses: list[Clause] | None = None) -> None:
        self.clauses: list[Clause] = list(clauses or ())
        self._compiled: list[Compiled] | None = None  # made by the first call (`compiled`)
        self.index: dict | None = None
        self.unindexed: list[Compiled] = []

    @property
    def compiled(self) -> list[Compiled]:
        made = self._compiled
        if made is None:  # two threads may both make it; the Compiled objects are shared (clause memo)
            made = self._compiled = [compiled(c) for c in self.clauses]
        return made

    def add(self, clause: Clause) -> None:
        """Append a clause; a call already running sees only the clauses there were when it began."""
        self.clauses.append(clause)
        if self._compiled is not None:
            self._compiled.append(compiled(clause))
        self.index = None

    def copy(self) -> "Predicate":
        """The same clauses in a Predicate of one's own (the index is rebuilt when first needed)."""
        return Predicate(self.clauses)

    def candidates(self, first: Term | None) -> list[Compiled]:
        if first is None or type(first) is Var:
            return self.compiled
        if self.index is None:
            self._build_index()
        return self.index.get(term_key(first), self.unindexed)

    def _build_index(self) -> None:
        """key -> the clauses that key or a variable first argument can match, in clause order; one pass."""
        index: dict = {}
        unindexed: list[Compiled] = []
        for c in self.compiled:
            if c.key is None:
                unindexed.append(c)
                for matching in index.values():
                    matching.append(c)
            else:
                index.setdefault(c.key, list(unindexed)).append(c)
        self.index, self.unindexed = index, unindexed


# Predicates shared between engines, by the identities of their Clause objects.
# An entry holds its clauses, so their ids cannot be reused while it lives. The
# standard library has ~400 predicates; the bound keeps a long process (the
# gallery, a test session) from keeping every user program's clauses forever.
_SHARED: OrderedDict[tuple[int, ...], Predicate] = OrderedDict()
_SHARED_MAX = 4_096


_SHARED_LOCK = threading.Lock()  # the authoring server evaluates in threads


def shared_predicate(clauses: list[Clause]) -> Predicate:
    """A Predicate of these clauses (in order), the same object for the same Clause objects."""
    key = tuple(map(id, clauses))
    with _SHARED_LOCK:
        pred = _SHARED.get(key)
        if pred is None:
            pred = _SHARED[key] = Predicate(clauses)
            if len(_SHARED) > _SHARED_MAX:
                _SHARED.popitem(last=False)
        else:
            _SHARED.move_to_end(key)
    return pred
