"""Tests of the rule engine: Prolog session transcripts (tests/cases/engine/*.cases) and targeted checks.

A `.cases` file holds cases that read like a Prolog session:

    ## title of the case
    program clauses...
    !limits max_steps=1000          (optional: engine limits for this case)
    ?- query.
    X = 1, Y = foo                  (one line per answer, in order)
    ...                             (optional: more answers may follow; not checked)
    ?- other query.
    no                              (no answers; `true` is one answer without variables)
    ?- bad query.
    error: message text @ program:3:7   (a StepError: message, optionally where)

Answers print the query's named variables in order of appearance (resolved;
unbound parts as `_`). Program text is parsed as file `program`, each query
as file `query`.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from step2vrml.diagnostics import StepError, fail
from step2vrml.step.builtins import BUILTINS
from step2vrml.step.engine import Bindings, Clause, Engine, Limits, clause_of, eval_arith, to_python
from step2vrml.step.parser import parse, parse_term
from step2vrml.step.syntax import Atom, Number, String, Struct, Term, Var, format_term, make_list

CASES = Path(__file__).parent / "cases" / "engine"

# The engine raises Python's recursion limit (once, modestly) when first used;
# doing it at import keeps hypothesis from seeing it change inside a test.
Engine([])


# ---------------------------------------------------------------- the transcript cases


@dataclass
class Query:
    text: str
    line: int
    answers: list[str] = field(default_factory=list)
    open_ended: bool = False  # the transcript ends with '...'
    error: str | None = None  # expected message text
    where: str | None = None  # expected 'file:line:col'


@dataclass
class Case:
    file: str
    title: str
    program: str
    limits: Limits
    queries: list[Query]


def _limits(line: str) -> Limits:
    pairs = dict(item.split("=") for item in line.split()[1:])
    return Limits(**{k: int(v) for k, v in pairs.items()})


def load_cases(path: Path) -> list[Case]:
    cases: list[Case] = []
    program: list[str] = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.startswith("## "):
            cases.append(Case(path.name, line[3:].strip(), "", Limits(), []))
            program = []
        elif not cases:
            continue  # a file's preamble
        elif line.startswith("!limits"):
            cases[-1].limits = _limits(line)
        elif line.startswith("?- "):
            cases[-1].program = "\n".join(program)
            cases[-1].queries.append(Query(line[3:].strip().removesuffix("."), number))
        elif not cases[-1].queries:
            program.append(line)
        elif line.strip():
            _expect(cases[-1].queries[-1], line.strip())
    return cases


def _expect(query: Query, line: str) -> None:
    if line == "...":
        query.open_ended = True
    elif line.startswith("error: "):
        message, _, where = line[len("error: ") :].partition(" @ ")
        query.error, query.where = message, where or None
    elif line != "no":
        query.answers.append(line)


def _all_cases() -> list[Case]:
    return [case for path in sorted(CASES.glob("*.cases")) for case in load_cases(path)]


ALL_CASES = _all_cases()


def _named_vars(term: Term, out: list[str]) -> list[str]:
    if type(term) is Var:
        if not term.name.startswith("_") and term.name not in out:
            out.append(term.name)
    elif type(term) is Struct:
        for arg in term.args:
            _named_vars(arg, out)
    return out


_PLAIN_ATOM = re.compile(r"[a-z][A-Za-z0-9_]*|\[\]|[-+*/\\^<>=~:.?@#&$]+")


def _printable(term: Term) -> Term:
    """Unbound variables as `_`, atoms quoted where Prolog's writeq would quote them."""
    if type(term) is Var:
        return Atom("_")
    if type(term) is Atom and not _PLAIN_ATOM.fullmatch(term.name):
        return Atom("'" + term.name.replace("'", "\\'") + "'")
    if type(term) is Struct:
        return Struct(term.functor, tuple(_printable(a) for a in term.args))
    return term


def show(bindings: Bindings, names: list[str]) -> str:
    """`X = 1, Y = foo`; a variable left free (and shared with no other) is omitted, as Prologs do."""
    values = {n: bindings.lookup(n) for n in names}
    free = [v.name for v in values.values() if type(v) is Var]
    parts = [
        f"{n} = {format_term(_printable(v))}"
        for n, v in values.items()
        if not (type(v) is Var and free.count(v.name) == 1)
    ]
    return ", ".join(parts) or "true"


def engine_for(program: str, limits: Limits = Limits()) -> Engine:
    return Engine([clause_of(s.term, s.span) for s in parse(program, "program").sentences], limits=limits)


def run_query(engine: Engine, text: str, most: int) -> tuple[list[str], StepError | None]:
    goal = parse_term(text, "query")
    names = _named_vars(goal, [])
    bindings = Bindings()
    answers: list[str] = []
    try:
        for _ in engine.solve(goal, bindings):
            answers.append(show(bindings, names))
            if len(answers) >= most:
                break
    except StepError as error:
        return answers, error
    finally:
        assert bindings.trail == [] and bindings.values == {}, "solve must restore the bindings"
    return answers, None


@pytest.fixture(params=["interpreted", "compiled"])
def clause_mode(request, monkeypatch):
    """Run a case with every clause interpreted, or compiled to Python from its first call."""
    from step2vrml.step import clauses

    monkeypatch.setattr(clauses, "_GENERATE_AFTER", 1 if request.param == "compiled" else 10**9)


@pytest.mark.parametrize("case", ALL_CASES, ids=[f"{c.file}:{c.title}" for c in ALL_CASES])
def test_transcript(case: Case, clause_mode) -> None:
    try:
        engine = engine_for(case.program, case.limits)
    except StepError as error:  # a case about a program the engine refuses
        query = case.queries[0]
        assert query.error is not None, f"unexpected error loading the program: {error}"
        _check_error(query, error)
        return
    for query in case.queries:
        most = len(query.answers) if query.open_ended else len(query.answers) + 1
        answers, error = run_query(engine, query.text, most)
        assert answers == query.answers, f"line {query.line}: ?- {query.text}"
        if query.error is None:
            assert error is None, f"line {query.line}: unexpected {error.diagnostics[0].message}"
        else:
            assert error is not None, f"line {query.line}: expected an error"
            _check_error(query, error)


def _check_error(query: Query, error: StepError) -> None:
    diagnostic = error.diagnostics[0]
    assert diagnostic.message == query.error, f"line {query.line}"
    if query.where is not None:
        assert str(diagnostic.span) == query.where, f"line {query.line}"


def test_every_case_file_has_cases() -> None:
    files = sorted(CASES.glob("*.cases"))
    assert len(files) >= 6
    for path in files:
        cases = load_cases(path)
        assert cases and all(c.queries for c in cases), path.name


def test_every_builtin_appears_in_a_transcript() -> None:
    text = "\n".join(p.read_text(encoding="utf-8") for p in CASES.glob("*.cases"))
    control = ["true", "fail", "false", "call", "findall", "forall", "once", "ignore", "\\+", "->", ";", "!"]

    def used(name: str) -> bool:
        if name[0].isalpha():  # a call `name(`, an operator ` name ` or a goal `name.`
            return re.search(rf"\b{re.escape(name)}(\(| |\.)", text) is not None
        return name in text

    missing = sorted({name for name, _ in BUILTINS if not used(name)} | {n for n in control if not used(n)})
    assert missing == []


# ---------------------------------------------------------------- helpers for the targeted tests


def solve_all(engine: Engine, text: str, names: list[str]) -> list[tuple]:
    bindings = Bindings()
    out = []
    for _ in engine.solve(parse_term(text, "query"), bindings):
        out.append(tuple(to_python(Var(n), bindings) for n in names))
    return out


def step_error(fn) -> StepError:
    with pytest.raises(StepError) as info:
        fn()
    return info.value


COUNTDOWN = "down(0) :- !.\ndown(N) :- N1 is N - 1, down(N1).\n"
LENGTH = "len([], 0).\nlen([_|T], N) :- len(T, M), N is M + 1.\n"


# ---------------------------------------------------------------- depth, steps and Python's stack


def test_a_recursion_1000_deep_works() -> None:
    assert engine_for(COUNTDOWN).first(parse_term("down(1000)"), Bindings())


def test_a_recursion_a_million_deep_stops_at_max_depth() -> None:
    error = step_error(lambda: engine_for(COUNTDOWN).first(parse_term("down(1000000)"), Bindings()))
    assert error.diagnostics[0].message == "recursion deeper than 2000 levels calling 'down/1'"
    assert str(error.diagnostics[0].span) == "program:2:25"


@pytest.fixture
def small_python_stack(monkeypatch):
    """Python's recursion limit at 400 frames (pytest itself needs some): deep STEP recursions must not use them."""
    import sys

    from step2vrml.step import engine as engine_module

    old = sys.getrecursionlimit()
    monkeypatch.setattr(engine_module, "_RECURSION_LIMIT", 400)
    sys.setrecursionlimit(400)
    yield
    sys.setrecursionlimit(old)


def test_deep_recursions_use_no_python_stack(small_python_stack) -> None:
    engine = engine_for(COUNTDOWN + LENGTH, Limits(max_depth=100_000))
    assert engine.first(parse_term("down(5000)"), Bindings())
    bindings = Bindings()
    assert engine.first(parse_term("numlist(1, 5000, L), len(L, N)"), bindings)
    assert to_python(Var("N"), bindings) == 5000


def test_recursion_through_findall_and_negation_uses_no_python_stack(small_python_stack) -> None:
    program = "f(0) :- !.\nf(N) :- N1 is N - 1, findall(x, f(N1), [x]).\n"
    program += "g(0) :- !.\ng(N) :- N1 is N - 1, \\+ \\+ g(N1).\n"
    program += "h(0) :- !.\nh(N) :- N1 is N - 1, ( h(N1) -> true ; fail ), call(true).\n"
    engine = engine_for(program, Limits(max_depth=50_000))
    for goal in ("f(2000)", "g(2000)", "h(2000)"):
        assert engine.first(parse_term(goal), Bindings())


def test_an_endless_loop_names_the_goal() -> None:
    error = step_error(lambda: engine_for("p :- p.\n").first(parse_term("p"), Bindings()))
    text = error.diagnostics[0].format()
    assert text.startswith("program:1:6: error: recursion deeper than 2000 levels calling 'p/0'")
    assert "    p :- p." in text and "         ^" in text


def test_steps_count_inferences_and_reset() -> None:
    engine = engine_for("app([], L, L).\napp([H|T], L, [H|R]) :- app(T, L, R).\n")
    assert engine.first(parse_term("app([1, 2, 3], [4], L)"), Bindings())
    assert engine.steps == 4
    engine.reset_steps()
    assert engine.steps == 0


def test_the_step_limit_is_one_budget_until_reset() -> None:
    engine = engine_for("p(N) :- between(1, N, _), fail.\np(_).\n", Limits(max_steps=1000))
    assert engine.first(parse_term("p(400)"), Bindings())
    assert engine.first(parse_term("p(400)"), Bindings())  # 2 x ~400 steps: within the one budget
    error = step_error(lambda: engine.first(parse_term("p(400)"), Bindings()))
    assert error.diagnostics[0].message == "more than 1000 inference steps, at 'between/3': an endless loop?"
    assert "--max-steps" in error.diagnostics[0].hint
    engine.reset_steps()  # a new evaluation: a new budget
    assert engine.first(parse_term("p(400)"), Bindings())


# ---------------------------------------------------------------- the solve / first contract


def test_solve_extends_bindings_per_solution_and_restores_them() -> None:
    engine = engine_for("p(1).\np(2).\n")
    bindings = Bindings({"Keep": Atom("k")})
    seen = []
    for _ in engine.solve(parse_term("p(X)"), bindings):
        seen.append(bindings.lookup("X"))
    assert seen == [Number(1), Number(2)]
    assert bindings.values == {"Keep": Atom("k")} and bindings.trail == []


def test_closing_a_solve_restores_the_bindings() -> None:
    engine = engine_for("p(1).\np(2).\n")
    bindings = Bindings()
    run = engine.solve(parse_term("p(X), Y = X"), bindings)
    next(run)
    assert bindings.lookup("Y") == Number(1)
    run.close()
    assert bindings.values == {} and bindings.trail == []


def test_first_keeps_the_first_solution_and_false_restores() -> None:
    engine = engine_for("p(1).\np(2).\n")
    bindings = Bindings()
    assert engine.first(parse_term("p(X)"), bindings)
    assert bindings.lookup("X") == Number(1)
    mark = bindings.mark()
    assert not engine.first(parse_term("p(Y), Y > 5"), bindings)
    assert bindings.mark() == mark and bindings.lookup("Y") == Var("Y")
    assert engine.first(parse_term("Z is X + 1"), bindings)  # later goals see the kept binding
    assert bindings.lookup("Z") == Number(2)


def test_an_error_restores_the_bindings() -> None:
    engine = engine_for("p(1).\n")
    bindings = Bindings()
    step_error(lambda: engine.first(parse_term("p(X), Y = 2, Z is foo"), bindings))
    assert bindings.values == {} and bindings.trail == []


def test_a_solve_suspended_while_others_run() -> None:
    """The evaluator's pattern: iterate one solve and run `first` goals between its answers."""
    engine = engine_for("p(1).\np(2).\n")
    bindings = Bindings()
    answers = []
    for _ in engine.solve(parse_term("p(X)"), bindings):
        mark = bindings.mark()
        assert engine.first(parse_term("Y is X * 10"), bindings)
        answers.append(to_python(Var("Y"), bindings))
        bindings.undo(mark)
    assert answers == [10, 20] and bindings.trail == []


def test_the_depth_argument_counts_towards_max_depth() -> None:
    engine = engine_for(COUNTDOWN)
    assert engine.first(parse_term("down(5)"), Bindings(), depth=1990)
    error = step_error(lambda: list(engine.solve(parse_term("down(50)"), Bindings(), 1990)))
    assert error.diagnostics[0].message == "recursion deeper than 2000 levels calling 'down/1'"


def test_goals_after_a_yield_are_undone_on_resumption() -> None:
    engine = engine_for("p(1).\np(2).\n")
    bindings = Bindings()
    run = engine.solve(parse_term("p(X)"), bindings)
    next(run)
    assert bindings.unify(Var("Extra"), Atom("set_by_the_caller"))
    next(run)
    assert bindings.lookup("X") == Number(2) and bindings.lookup("Extra") == Var("Extra")
    run.close()


# ---------------------------------------------------------------- registered builtins


def _two_solutions(engine, args, bindings, span):
    for value in (Atom("left"), Atom("right")):
        mark = bindings.mark()
        if bindings.unify(args[0], value):
            yield
        bindings.undo(mark)


def _each(engine, args, bindings, span):
    """A builtin that runs a nested solve: each(X, List) :- member(X, List)."""
    yield from engine.solve(Struct("member", args), bindings)


def test_registered_builtins_are_called_with_their_arguments_and_span() -> None:
    calls = []

    def record(engine, args, bindings, span):
        calls.append((args, span))
        return bindings.unify(args[1], Number(len(str(bindings.resolve(args[0])))))

    engine = Engine([], builtins={("side", 1): _two_solutions})
    engine.register("size", 2, record)
    assert engine.has_predicate("side", 1) and engine.has_predicate("size", 2)
    assert solve_all(engine, "side(S)", ["S"]) == [("left",), ("right",)]
    assert solve_all(engine, "size(hello, N)", ["N"]) == [(5,)]
    assert str(calls[0][1]) == "query:1:1"


def test_a_cut_keeps_the_bindings_of_a_builtin_that_runs_a_nested_solve() -> None:
    engine = engine_for("pick(X) :- each(X, [1, 2, 3]), X > 1, !.\n")
    engine.register("each", 2, _each)
    assert solve_all(engine, "pick(X)", ["X"]) == [(2,)]
    assert solve_all(engine, "each(X, [a, b])", ["X"]) == [("a",), ("b",)]
    bindings = Bindings()
    assert engine.first(parse_term("each(X, [q, r]), each(Y, [X])"), bindings)
    assert bindings.lookup("Y") == Atom("q")


def test_a_builtin_error_surfaces_as_step_error() -> None:
    def broken(engine, args, bindings, span):
        raise fail("no world here", span)

    engine = Engine([])
    engine.register("world", 0, broken)
    error = step_error(lambda: engine.first(parse_term("true, world", "query"), Bindings()))
    assert error.diagnostics[0].message == "no world here" and str(error.diagnostics[0].span) == "query:1:7"


def test_nested_solves_deeper_than_the_cap_give_step_error() -> None:
    engine = engine_for("r(0) :- !.\nr(N) :- N1 is N - 1, each(r(N1), [_]).\n", Limits(max_depth=100_000))

    def each(engine, args, bindings, span):  # each(G, _) runs G in a nested solve
        yield from engine.solve(args[0], bindings)

    engine.register("each", 2, each)
    assert engine.first(parse_term("r(100)"), Bindings())
    error = step_error(lambda: engine.first(parse_term("r(5000)"), Bindings()))
    assert error.diagnostics[0].message.startswith("solves nested deeper than 1000 levels")


def test_user_clauses_shadow_library_builtins() -> None:
    engine = engine_for("reverse(X, X).\n")
    assert solve_all(engine, "reverse([1, 2], R)", ["R"]) == [([1, 2],)]


# ---------------------------------------------------------------- the program API


def test_program_api() -> None:
    engine = engine_for("p(1).\np(2) :- true.\nq :- p(_).\n")
    assert engine.has_predicate("p", 1) and engine.has_predicate("member", 2) and engine.has_predicate(",", 2)
    assert not engine.has_predicate("p", 2)
    assert {("p", 1), ("q", 0), ("append", 3), ("call", 3)} <= engine.predicates()
    clauses = engine.clauses_for("p", 1)
    assert [c.head for c in clauses] == [parse_term("p(1)"), parse_term("p(2)")]
    assert clauses[0].body == Atom("true") and str(clauses[1].span) == "program:2:1"
    assert engine.clauses_for("nothing", 3) == []
    engine.add_clause(Clause(parse_term("p(3)"), Atom("true"), clauses[0].span))
    assert solve_all(engine, "p(X)", ["X"]) == [(1,), (2,), (3,)]


def test_rename_gives_fresh_variables_deterministically() -> None:
    clause = clause_of(parse_term("f(X, Y) :- g(Y, Z), h(X)"), parse("f.", "r").sentences[0].span)
    first, second = Engine([]).rename(clause), Engine([]).rename(clause)
    assert first == second  # deterministic across engines
    names = {v.name for v in (first.head.args[0], first.head.args[1], first.body.args[0].args[1])}
    assert len(names) == 3 and all("#" in n for n in names)
    assert first.head.args[1] == first.body.args[0].args[0]  # Y is one variable
    engine = Engine([])
    assert engine.rename(clause).head != engine.rename(clause).head


def test_no_occurs_check_but_cyclic_terms_do_not_hang() -> None:
    engine = Engine([])
    bindings = Bindings()
    assert engine.first(parse_term("X = f(X)"), bindings)
    error = step_error(lambda: bindings.resolve(Var("X")))
    assert "cyclic term" in error.diagnostics[0].message
    bindings = Bindings()
    assert engine.first(parse_term("X = f(X, a), Y = f(Y, a), X = Y"), bindings)
    assert not engine.first(parse_term("A = f(A, a), B = f(B, b), A = B"), Bindings())
    assert engine.first(parse_term("A = f(A), B = f(B), A == B"), Bindings())
    assert not engine.first(parse_term("A = f(A, a), B = f(B, b), A == B"), Bindings())


def test_long_lists_and_long_list_literals() -> None:
    items = ", ".join(f"X{i}" for i in range(300))
    engine = engine_for(f"big([{items}]).\n")  # too deep to generate code for: interpreted
    bindings = Bindings()
    assert engine.first(parse_term("numlist(1, 300, L), big(L), length(L, N)"), bindings)
    assert to_python(Var("N"), bindings) == 300
    bindings = Bindings({"L": make_list(Number(i) for i in range(20_000, 0, -1))})
    assert engine.first(parse_term("length(L, N), last(L, Z), msort(L, S), reverse(L, R), S == R"), bindings)
    assert to_python(Var("Z"), bindings) == 1


# ---------------------------------------------------------------- arithmetic from Python


@pytest.mark.parametrize(
    "text, value",
    [("7 // 2", 3), ("-7 // 2", -4), ("7 / 2", 3.5), ("6 / 2", 3), ("7 mod -2", -1), ("2 ** 3", 8),
     ("2 ** -1", 0.5), ("sign(-2.5)", -1.0), ("min(1, 2)", 1), ("max(1, 2)", 2), ("atan2(1, 0)", math.pi / 2),
     ("pi", math.pi), ("e", math.e), ("truncate(2.7)", 2), ("abs(-3)", 3), ("sqrt(9)", 3.0)],
)  # fmt: skip
def test_eval_arith(text: str, value) -> None:
    result = eval_arith(parse_term(text), Bindings())
    assert result == value and type(result) is type(value)


def test_eval_arith_follows_bindings_and_reports_unbound() -> None:
    bindings = Bindings({"A": Number(4)})
    assert eval_arith(parse_term("A * 2 + B", "x"), Bindings({"A": Number(4), "B": Number(1)})) == 9
    error = step_error(lambda: eval_arith(parse_term("A + B", "x"), bindings))
    assert error.diagnostics[0].message == "'B' is not bound"


def test_to_python() -> None:
    bindings = Bindings({"X": Number(2.5)})
    term = parse_term('[1, X, abc, "s", [], [a, [b]]]')
    assert to_python(term, bindings) == [1, 2.5, "abc", "s", [], ["a", ["b"]]]
    assert to_python(parse_term("f(X)"), bindings) == Struct("f", (Number(2.5),))
    assert to_python(Var("Free"), bindings) == Var("Free")


_OPS = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b, "/": None,
        "//": lambda a, b: a // b, "mod": lambda a, b: a % b, "min": min, "max": max}  # fmt: skip


def _python_div(a, b):
    if type(a) is int and type(b) is int:
        return a // b if a % b == 0 else a / b
    return a / b


_leaves = st.one_of(
    st.integers(-50, 50),
    st.floats(-50, 50, allow_nan=False, allow_infinity=False).map(lambda f: round(f, 3)),
)
_trees = st.recursive(
    _leaves,
    lambda inner: st.one_of(
        st.tuples(st.sampled_from(sorted(_OPS)), inner, inner),
        st.tuples(st.just("**"), inner, st.integers(-3, 3)),  # small exponents: Python would not refuse big ones
    ),
    max_leaves=12,
)


def _as_term(tree) -> Term:
    if isinstance(tree, tuple):
        op, left, right = tree
        return Struct(op, (_as_term(left), _as_term(right)))
    return Number(tree)


def _as_python(tree):
    if not isinstance(tree, tuple):
        return tree
    op, left, right = tree
    a, b = _as_python(left), _as_python(right)
    if op in ("//", "mod") and (type(a) is not int or type(b) is not int):
        raise TypeError
    if op == "**":
        value = a**b if type(a) is int and b >= 0 else float(a) ** b
        if isinstance(value, complex) or (type(value) is float and not math.isfinite(value)):
            raise TypeError  # the engine refuses complex and infinite results
        return value
    return _python_div(a, b) if op == "/" else _OPS[op](a, b)


@settings(max_examples=200, deadline=None)
@given(_trees)
def test_random_arithmetic_evaluates_like_python(tree) -> None:
    try:
        expected = _as_python(tree)
    except (ZeroDivisionError, TypeError, OverflowError):
        expected = None
    if expected is None:
        with pytest.raises(StepError):
            eval_arith(_as_term(tree), Bindings())
        return
    result = eval_arith(_as_term(tree), Bindings())
    assert type(result) is type(expected)
    assert result == expected or (math.isnan(expected) and math.isnan(result))


# ---------------------------------------------------------------- the vector built-ins against numpy

np = pytest.importorskip("numpy")
_vectors = st.tuples(*[st.floats(-5, 5, allow_nan=False)] * 3).filter(lambda v: np.linalg.norm(v) > 1e-3)


def _vec(v) -> Struct:
    return Struct("vector", tuple(Number(float(c)) for c in v))


def _call(name: str, *args: Term) -> tuple:
    """Run name(args..., Out1, Out2...) for the number of unbound outputs the builtin has."""
    outputs = {"vector_cross_product": 2, "position_rotation": 1, "cosine_law": 1}.get(name, 1)
    out_vars = [Var(f"Out{i}") for i in range(outputs)]
    bindings = Bindings()
    assert Engine([]).first(Struct(name, (*args, *out_vars)), bindings)
    return tuple(_number_or_vector(bindings.resolve(v)) for v in out_vars)


def _number_or_vector(term: Term):
    if type(term) is Struct:
        return np.array([a.value for a in term.args])
    return term.value


@settings(max_examples=100, deadline=None)
@given(_vectors, _vectors)
def test_cross_product_gives_the_unit_normal_and_the_angle(a, b) -> None:
    normal, angle = _call("vector_cross_product", _vec(a), _vec(b))
    a, b = np.array(a), np.array(b)
    assert np.linalg.norm(normal) == pytest.approx(1.0)
    assert abs(normal @ a) < 1e-6 * np.linalg.norm(a) and abs(normal @ b) < 1e-6 * np.linalg.norm(b)
    cos = np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1, 1)
    assert angle == pytest.approx(np.arccos(cos), abs=1e-6)
    cross = np.cross(a, b)
    if np.linalg.norm(cross) > 1e-6 * np.linalg.norm(a) * np.linalg.norm(b):
        assert normal == pytest.approx(cross / np.linalg.norm(cross), abs=1e-9)


@settings(max_examples=50, deadline=None)
@given(_vectors, st.floats(0.1, 3), st.booleans())
def test_parallel_vectors_get_a_unit_perpendicular(a, scale, flip) -> None:
    b = np.array(a) * (-scale if flip else scale)
    normal, angle = _call("vector_cross_product", _vec(a), _vec(b))
    assert np.linalg.norm(normal) == pytest.approx(1.0)
    assert abs(normal @ np.array(a)) < 1e-9 * np.linalg.norm(a) + 1e-12
    assert angle == pytest.approx(math.pi if flip else 0.0, abs=1e-6)


def _rotation_matrix(axis, angle):
    """Rodrigues' matrix, written independently of the engine: I + sin K + (1 - cos) K^2."""
    k = np.array(axis) / np.linalg.norm(axis)
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew


@settings(max_examples=100, deadline=None)
@given(_vectors, _vectors, st.floats(-7, 7))
def test_position_rotation_is_a_right_handed_rotation(point, axis, angle) -> None:
    position = Struct("position", tuple(Number(float(c)) for c in point))
    rotation = Struct("rotation", (*(Number(float(c)) for c in axis), Number(angle)))
    (rotated,) = _call("position_rotation", position, rotation)
    assert rotated == pytest.approx(_rotation_matrix(axis, angle) @ np.array(point), abs=1e-9)


def test_rotation_is_right_handed_about_y() -> None:
    position = Struct("position", (Number(0), Number(0), Number(1)))  # front
    rotation = Struct("rotation", (Number(0), Number(1), Number(0), Number(math.pi / 2)))
    (rotated,) = _call("position_rotation", position, rotation)
    assert rotated == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)  # +90 deg about +Y takes +Z to +X


@settings(max_examples=100, deadline=None)
@given(_vectors, _vectors, _vectors)
def test_cosine_law_matches_the_triangle(p, q, r) -> None:
    p, q, r = np.array(p), np.array(q), np.array(r)
    a, b, c = np.linalg.norm(q - p), np.linalg.norm(r - p), np.linalg.norm(r - q)
    (angle,) = _call("cosine_law", Number(float(a)), Number(float(b)), Number(float(c)))
    if a > 1e-6 and b > 1e-6:
        cos = np.clip((q - p) @ (r - p) / (a * b), -1, 1)
        assert angle == pytest.approx(np.arccos(cos), abs=1e-6)


def test_the_other_vector_builtins() -> None:
    assert _call("vector_length", _vec((1, 2, 2)))[0] == 3.0
    assert _call("normalize_vector", _vec((0, 3, 4)))[0] == pytest.approx([0, 0.6, 0.8])
    assert _call("dot_product", _vec((1, 0, 2)), _vec((3, 4, 5)))[0] == 13.0
    assert _call("vector_sub", _vec((1, 1, 1)), _vec((0, 1, 2)))[0] == pytest.approx([1, 0, -1])
    (direction,) = _call("direction_vector", Struct("position", (Number(1), Number(2), Number(3))), _vec((2, 2, 2)))
    assert direction == pytest.approx([1, 0, -1])


# ---------------------------------------------------------------- robustness and speed

_atoms = st.sampled_from([Atom("a"), Atom("[]"), Atom("inf"), Atom("~w"), Atom("x-y")])
_simple = st.one_of(
    _atoms, st.integers(-3, 5).map(Number), st.floats(-2, 2, allow_nan=False).map(Number),
    st.sampled_from([String("s"), Var("V"), Var("W"), Number(10**400), Number(1e300), Number(-0.0)]),
)  # fmt: skip
_terms = st.recursive(
    _simple,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3).map(make_list),
        st.tuples(
            st.sampled_from(["f", "vector", "position", "rotation", "+", "*", "**", "/", "-"]),
            st.lists(inner, min_size=1, max_size=4),
        )
        .map(lambda t: Struct(t[0], tuple(t[1]))),
    ),
    max_leaves=6,
)


_CONTROL = [(",", 2), (";", 2), ("->", 2), ("\\+", 1), ("call", 1), ("call", 3), ("findall", 3), ("forall", 2)]


@settings(max_examples=int(os.environ.get("STEP2VRML_FUZZ", 200)), deadline=None)
@given(st.sampled_from(sorted(BUILTINS) + _CONTROL), st.data())
def test_builtins_raise_only_step_error(key, data) -> None:
    """Any builtin on any arguments: solutions, failure or StepError, never a Python exception."""
    name, arity = key
    args = tuple(data.draw(_terms) for _ in range(arity))
    engine = Engine([], limits=Limits(max_steps=2_000))
    bindings = Bindings()
    try:
        for count, _ in enumerate(engine.solve(Struct(name, args), bindings)):
            if count > 20:
                break
    except StepError:
        pass
    assert bindings.trail == []


def test_naive_reverse_counts_its_inferences() -> None:
    """nrev of 30 elements 100 times: 49,600 logical inferences (bench/engine_speed.py prints the LIPS)."""
    import importlib.util

    path = Path(__file__).parents[1] / "bench" / "engine_speed.py"
    spec = importlib.util.spec_from_file_location("engine_speed", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    seconds, lips, steps = bench.measure(100)
    assert steps == 49_600 and seconds > 0 and lips > 0
