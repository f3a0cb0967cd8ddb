"""Parsed STEP programs in (the script, the standard library, `-I` folders), one combined rule base and the top-level actions out.

Sentence kinds (decided here, with every program in view):
- `Head :- Body` and `script(...)` facts are rules (engine clauses);
- a top-level comma sequence `a, b, c.` is an action group (run in order);
- a single term is an action when its name is a primitive or operator of the
  vocabulary or the name of a defined script (a `script(Name(...), _)` head),
  whatever its arity, so a wrong arity is reported instead of silently
  becoming a fact; any other single term is a fact (`object(ball,
  position(1.5, 0.1, 2.0)).` declares a world object);
- a directive `:- Goal.` is the top-level action `do(Goal)`.

Shadowing: clauses come user first, then each library in the order given
(`-I` folders before the standard library). A script (by its name/arity) or
a predicate (name/arity) defined in an earlier layer hides every clause of
the same key in later layers, so a user's `walk_pose(H)` replaces the
library's instead of being tried before it. Top-level actions of a library
file are ignored (with a warning). A user fact whose name/arity is close to
an action's (`walk_forwrd(h, 0.7, 3).`) gets a warning with a did-you-mean.

A library sentence gives the same Clause object in every combine() of the
process (the engine keeps its compiled form on it), and facts read off a
clause's terms (`humanoid_atoms`, the names a body mentions) are worked out
once per Clause.
"""

from __future__ import annotations

import difflib
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

from .. import cache
from ..diagnostics import SOURCES, Diagnostic, Span, StepError, warning
from ..resources import STDLIB_DIR
from . import vocabulary
from .clauses import templates
from .engine import Clause
from .syntax import Atom, Program, Sentence, Struct, Term, deepest, format_term

TRUE = Atom("true")


@dataclass
class TopLevel:
    """One top-level action group: `a, b, c.` (a single action is a group of one)."""

    items: list[Term]  # the actions, in order
    term: Term  # the sentence's whole term (variables are shared across the group)
    span: Span


@dataclass
class Combined:
    """The rule base and the actions of a script together with its libraries."""

    clauses: list[Clause]  # user first, then libraries; shadowed clauses dropped
    actions: list[TopLevel]  # the user program's top-level groups, in file order
    scripts: dict[tuple[str, int], Span]  # every defined script name/arity -> its first head's span
    user_scripts: list[str]  # 'name/arity' of the scripts the user program defines, in order
    problems: list[Diagnostic] = field(default_factory=list)  # malformed sentences (errors), ignored items
    lone_facts: list[Clause] = field(default_factory=list)  # user facts no rule reads (mistyped actions?)
    filename: str = "<string>"  # the user program's file


def script_key(term: Term) -> tuple[str, int] | None:
    """name/arity of an action or script head term (an atom has arity 0), None for other terms."""
    if isinstance(term, Atom):
        return (term.name, 0)
    if isinstance(term, Struct):
        return (term.functor, len(term.args))
    return None


def _rule_head(term: Term) -> Term:
    if isinstance(term, Struct) and term.functor == ":-" and len(term.args) == 2:
        return term.args[0]
    return term


def _script_head(head: Term) -> Term | None:
    """The defined action of a `script(Action, _)` head, else None."""
    if isinstance(head, Struct) and head.functor == "script" and len(head.args) == 2:
        return head.args[0]
    return None


def defined_scripts(programs: Iterable[Program]) -> dict[tuple[str, int], Span]:
    """Every script name/arity the programs define, with the span of its first definition."""
    out: dict[tuple[str, int], Span] = {}
    for program in programs:
        for sentence in program.sentences:
            inner = _script_head(_rule_head(sentence.term))
            key = script_key(inner) if inner is not None else None
            if key is not None and key not in out:
                out[key] = inner.span or sentence.span
    return out


def conjuncts(term: Term) -> list[Term]:
    """[a, b, c] for `a, b, c` (right-nested ',' terms)."""
    out: list[Term] = []
    while isinstance(term, Struct) and term.functor == "," and len(term.args) == 2:
        out.append(term.args[0])
        term = term.args[1]
    out.append(term)
    return out


def is_action_term(term: Term, scripts: dict[tuple[str, int], Span]) -> bool:
    key = script_key(term)
    if key is None:
        return False
    name = key[0]
    return name in vocabulary.NAMES or any(k[0] == name for k in scripts)


# A clause is compiled by walks that recurse along its lists too: each list
# literal in a rule or fact is at most this long (top-level action lists are not bounded).
MAX_CLAUSE_LIST = 2_000


def classify(sentence: Sentence, scripts: dict[tuple[str, int], Span]) -> Clause | TopLevel | Diagnostic:
    """What one sentence is: a clause, a top-level action group, or an error about it."""
    kind = _classify(sentence, scripts)
    if isinstance(kind, Clause):
        inner = _too_deep(sentence)
        if inner is not None:
            return Diagnostic("error", f"a list in a rule or fact longer than {MAX_CLAUSE_LIST} items (or a term "
                              f"nested that deep)", inner.span or sentence.span,
                              hint="build a long list at run time (numlist/3, findall/3), or split it")
    return kind


def _too_deep(sentence: Sentence) -> Term | None:
    """classify()'s depth check, kept on the sentence (its term never changes)."""
    found = sentence.memo.get("deepest")
    if found is None:
        found = sentence.memo["deepest"] = (deepest(sentence.term, MAX_CLAUSE_LIST, list_tails=True),)
    return found[0]


def _classify(sentence: Sentence, scripts: dict[tuple[str, int], Span]) -> Clause | TopLevel | Diagnostic:
    term = sentence.term
    if isinstance(term, Struct) and term.functor == ":-" and len(term.args) == 2:
        head, body = term.args
        if script_key(head) is None:
            return Diagnostic("error", f"a clause head must be an atom or a compound term, not '{format_term(head)}'",
                              head.span or sentence.span)
        return Clause(head, body, sentence.span)
    if isinstance(term, Struct) and term.functor == ":-" and len(term.args) == 1:
        goal = term.args[0]
        return TopLevel([Struct("do", (goal,), term.span)], term, sentence.span)
    if isinstance(term, Struct) and term.functor == "," and len(term.args) == 2:
        return TopLevel(conjuncts(term), term, sentence.span)
    if isinstance(term, Struct) and term.functor == "[|]":
        return TopLevel([term], term, sentence.span)
    if _script_head(term) is not None:
        return Clause(term, TRUE, sentence.span)
    if is_action_term(term, scripts):
        return TopLevel([term], term, sentence.span)
    if script_key(term) is None:
        return Diagnostic("error", f"'{format_term(term)}' is neither an action nor a fact", term.span or sentence.span)
    return Clause(term, TRUE, sentence.span)


def near_miss(term: Term, scripts: dict[tuple[str, int], Span]) -> str | None:
    """The action a fact looks like a misspelling of ('walk_forward/3' for `walk_forwrd(h, 0.7, 3).`), or None."""
    key = script_key(term)
    if key is None or key[0] == "object":
        return None
    known = vocabulary.indicators() + [f"{n}/{a}" for n, a in scripts]
    close = difflib.get_close_matches(f"{key[0]}/{key[1]}", known, n=1, cutoff=0.75)
    return close[0] if close else None


def closest_action(key: tuple[str, int], scripts: dict[tuple[str, int], Span]) -> str:
    """'; did you mean 'walk_forward/3'?' for an action name/arity nothing defines, or ''."""
    known = vocabulary.indicators() + [f"{n}/{a}" for n, a in scripts]
    name = key[0]
    # walk/2 -> walk_forward/3: the shortest longer name taking at least the arguments written
    longer = sorted((k for k in known if k.startswith(name + "_")),
                    key=lambda k: (int(k.rsplit("/", 1)[1]) < key[1], len(k), k))
    close = difflib.get_close_matches(f"{name}/{key[1]}", known, n=1, cutoff=0.75) or longer[:1] or \
        difflib.get_close_matches(f"{name}/{key[1]}", known, n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def _clause_key(clause: Clause) -> tuple:
    key = clause.memo.get("combine_key")  # from the head alone: made once (combine asks every sign)
    if key is None:
        inner = _script_head(clause.head)
        if inner is not None:
            key = ("script", *(script_key(inner) or ("?", 0)))
        else:
            key = ("pred", *(script_key(clause.head) or ("?", 0)))
        clause.memo["combine_key"] = key
    return key


def combine(program: Program, library: Sequence[Program] = ()) -> Combined:
    """The user program's clauses and actions plus the libraries' clauses, with shadowing (module docstring)."""
    layers = [program, *library]
    scripts = defined_scripts(layers)
    clauses: list[Clause] = []
    actions: list[TopLevel] = []
    problems: list[Diagnostic] = []
    hidden: set[tuple] = set()
    facts: list[Clause] = []
    script_names = {name for name, _ in scripts}
    for index, layer in enumerate(layers):
        own: list[Clause] = []
        for sentence in layer.sentences:
            kind = _library_kind(sentence, scripts, script_names) if index else classify(sentence, scripts)
            if isinstance(kind, Diagnostic):
                problems.append(kind)
            elif isinstance(kind, TopLevel):
                if index == 0:
                    actions.append(kind)
                else:
                    problems.append(warning("top-level actions in a library file are ignored", kind.span))
            else:
                own.append(kind)
                if index == 0 and kind.body == TRUE and _script_head(kind.head) is None:
                    facts.append(kind)
        clauses.extend(c for c in own if _clause_key(c) not in hidden)
        hidden |= {_clause_key(c) for c in own}
    counts: dict[tuple, int] = {}
    for fact in facts:
        counts[_clause_key(fact)] = counts.get(_clause_key(fact), 0) + 1
    used = _mentioned(clauses) if facts else set()
    lone: list[Clause] = []
    for fact in facts:
        if script_key(fact.head) in used:  # a helper fact that some rule reads, not a mistyped action
            continue
        lone.append(fact)
        close = near_miss(fact.head, scripts) if counts[_clause_key(fact)] == 1 else None
        if close is not None:
            name = "/".join(map(str, script_key(fact.head)))
            problems.append(warning(f"'{format_term(fact.head)}' is read as a fact: no action is called "
                                    f"'{name}'; did you mean '{close}'?", fact.head.span or fact.span))
    user = defined_scripts([program])
    return Combined(clauses, actions, scripts, [f"{n}/{a}" for n, a in user], problems, lone, program.filename)


# Library sentences -> the Clause made for them, so that every combine() hands the
# engine the same Clause objects, which carry what is derived from them once
# (compiled code, the first-argument index, the memos below). Keyed by the
# sentence's identity; an entry holds its sentence, so the id stays that sentence's.
# The flag says the sentence is a rule or a script whatever the scripts are;
# a plain fact becomes an action when some script has its name.
_LIBRARY_CLAUSES: dict[int, tuple[Sentence, Clause, bool]] = {}
_LIBRARY_CLAUSES_MAX = 50_000  # the standard library has ~400 sentences


def _library_kind(sentence: Sentence, scripts: dict[tuple[str, int], Span], script_names: set[str]):
    """classify() for a library sentence, giving the same Clause object every time."""
    entry = _LIBRARY_CLAUSES.get(id(sentence))
    if entry is None and "clause" in sentence.memo:  # made by _prepare, read with the cached stdlib
        entry = _remember(sentence, *sentence.memo["clause"])
    if entry is not None:
        _, clause, fixed = entry
        if fixed or not _names_action(sentence.term, script_names):
            return clause
    kind = classify(sentence, scripts)
    if isinstance(kind, Clause):
        _remember(sentence, _library_clause(sentence, kind), _fixed(sentence))
    return kind


def _library_clause(sentence: Sentence, clause: Clause) -> Clause:
    clause.memo = sentence.memo  # the clause's facts live with the sentence: see _prepare
    return clause


def _fixed(sentence: Sentence) -> bool:
    """Whether the sentence is a rule or a script whatever the scripts are (a plain fact is not)."""
    term = sentence.term
    return isinstance(term, Struct) and (term.functor == ":-" or _script_head(term) is not None)


def _remember(sentence: Sentence, clause: Clause, fixed: bool) -> tuple[Sentence, Clause, bool]:
    if len(_LIBRARY_CLAUSES) >= _LIBRARY_CLAUSES_MAX:
        _LIBRARY_CLAUSES.clear()
    entry = _LIBRARY_CLAUSES[id(sentence)] = (sentence, clause, fixed)
    return entry


def _names_action(term: Term, script_names: set[str]) -> bool:
    """is_action_term, with the scripts' names in a set."""
    key = script_key(term)
    return key is not None and (key[0] in vocabulary.NAMES or key[0] in script_names)


def _mentioned(clauses: Iterable[Clause]) -> set[tuple]:
    """The (name, arity) of every compound or atom written anywhere in the clauses' bodies."""
    seen: set[tuple] = set()
    for clause in clauses:
        names = clause.memo.get("mentioned")
        if names is None:
            names = clause.memo["mentioned"] = frozenset(_names_in(clause.body))
        seen |= names
    return seen


def _names_in(term: Term) -> set[tuple]:
    seen: set[tuple] = set()
    stack = [term]
    while stack:  # iterative: bodies of long action groups nest deeply
        term = stack.pop()
        if isinstance(term, Struct):
            seen.add((term.functor, len(term.args)))
            stack.extend(term.args)
        elif isinstance(term, Atom):
            seen.add((term.name, 0))
    return seen


def humanoid_atoms(clauses: Iterable[Clause], groups: Iterable[TopLevel],
                   scripts: dict[tuple[str, int], Span]) -> set[str]:
    """Atoms a program passes as the humanoid: the first argument of a primitive or of a script call."""
    found: set[str] = set()
    for clause in clauses:
        calls = clause.memo.get("atom_calls")
        if calls is None:
            calls = clause.memo["atom_calls"] = _atom_calls([clause.head, clause.body])
        found.update(atom for key, atom in calls if key in scripts or key in _HUMANOID_FORMS)
    for key, atom in _atom_calls([g.term for g in groups]):
        if key in scripts or key in _HUMANOID_FORMS:
            found.add(atom)
    return found


_HUMANOID_FORMS = frozenset(k for k, form in vocabulary.VOCABULARY.items()
                            if form.roles and form.roles[0] == vocabulary.HUMANOID)


def _atom_calls(terms: list[Term]) -> tuple[tuple[tuple[str, int], str], ...]:
    """(name/arity, first argument) of every compound in the terms whose first argument is an atom."""
    found: list = []
    stack = list(terms)
    while stack:
        term = stack.pop()
        if isinstance(term, Struct):
            if term.args and isinstance(term.args[0], Atom):
                found.append(((term.functor, len(term.args)), term.args[0].name))
            stack.extend(term.args)
    return tuple(dict.fromkeys(found))


def _prepare(program: Program) -> Program:
    """Work out what combine() and humanoid_atoms() read off each library sentence, so that
    it is stored with the parsed stdlib and a cold run reads it instead of walking every term.

    The memos are those a sentence's Clause would make (_library_kind shares the
    dict): the depth check, and for a rule or fact its Clause, its calls, the names
    its body mentions and the engine's templates."""
    for sentence in program.sentences:
        _too_deep(sentence)
        term = sentence.term
        if isinstance(term, Struct) and term.functor == ":-" and len(term.args) == 2:
            head, body = term.args
        elif isinstance(term, Struct) and term.functor in (":-", ","):
            continue  # a directive or an action group: never a clause
        else:
            head, body = term, TRUE
        sentence.memo["atom_calls"] = _atom_calls([head, body])
        sentence.memo["mentioned"] = frozenset(_names_in(body))
        if sentence.memo["deepest"][0] is None:  # else never a clause
            try:
                sentence.memo["templates"] = templates(head, body)  # the engine's (clauses.py)
            except RecursionError:  # a long list: the engine makes them under its own stack limit
                pass
        kind = classify(sentence, {})  # a fact named like a script is an action: _library_kind sees to it
        if isinstance(kind, Clause):
            sentence.memo["clause"] = (_library_clause(sentence, kind), _fixed(sentence))
    return program


def _parse_file(path: Path) -> Program:
    from .parser import parse

    from ..inputs import read_text

    return parse(read_text(path, "STEP library file"), str(path))


@functools.lru_cache(maxsize=1)
def _stdlib() -> tuple[Program, ...]:
    paths = sorted(STDLIB_DIR.rglob("*.step"))
    try:
        parts = [item for p in paths for item in (str(p), p.read_bytes())]
    except OSError:  # unreadable: _parse_file says which file, in compiler style
        return tuple(_parse_file(p) for p in paths)
    stored = cache.folder() is not None  # _prepare's work pays only when it is stored for the next run
    programs = cache.cached("stdlib", parts,
                            lambda: tuple(_prepare(_parse_file(p)) if stored else _parse_file(p) for p in paths))
    for program in programs:  # what parse() registers, so diagnostics can quote library lines
        SOURCES.add(program.filename, program.source)
    return programs


def stdlib_programs() -> list[Program]:
    """The shipped standard library, parsed once per process (or read from the user's cache, cache.py).

    Every step2vrml/stdlib/**/*.step file in path order: the body library and the
    Greek Sign Language scripts (stdlib/gsl/), so sign authors need no -I flag.
    """
    return list(_stdlib())


def load_programs(paths_or_dirs: Iterable[str | Path]) -> list[Program]:
    """The programs of `-I` arguments: a folder gives its *.step files (sorted), a file itself; in argument order."""
    programs: list[Program] = []
    errors: list[Diagnostic] = []
    for item in paths_or_dirs:
        path = Path(item)
        if path.is_dir():
            programs.extend(_parse_file(p) for p in sorted(path.glob("*.step")))
        elif path.is_file():
            programs.append(_parse_file(path))
        else:
            errors.append(Diagnostic("error", f"no such STEP library file or folder: {path}"))
    if errors:
        raise StepError(errors)
    return programs
