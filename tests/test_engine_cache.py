"""Tests of the per-process caches of the rule base: evaluations stay independent, and a second one compiles nothing.

The caches (step/clauses.py: compiled clauses on their Clause, shared
Predicates with their first-argument index; step/library.py: one Clause
object per library sentence and the memos on it) must only ever make a
second evaluation cheaper: the same inputs give byte-identical output
whatever ran before them in the process. Also here: the command line
imports only what the command it runs needs.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import GALLERY, MODELS, ROOT
from step2vrml.diagnostics import StepError
from step2vrml.emit import emit
from step2vrml.evaluate import evaluate
from step2vrml.step import clauses as clauses_mod
from step2vrml.step import library as library_mod
from step2vrml.step.engine import Bindings, Clause, Engine
from step2vrml.step.library import combine, humanoid_atoms, stdlib_programs
from step2vrml.step.parser import parse, parse_term
from step2vrml.step.syntax import Atom, Struct

# ---------------------------------------------------------------- the programs

SCRIPTS = {
    "walk": (GALLERY / "body" / "walk.step").read_text(encoding="utf-8"),
    "kalimera": (GALLERY / "signs" / "kalimera.step").read_text(encoding="utf-8"),
    # the user's walk_pose hides the library's (library.py shadowing): the walk must not keep it
    "own_walk_pose": "script(walk_pose(H), Action) :- Action = par([turn(H, l_shoulder, front, 0.2), "
                     "turn(H, r_hip, back, 0.2)]).\nwalk_forward(h, 0.5, 2).\n",
    # a user predicate with a library name/arity and a choice with its own seed
    "shadow_and_choice": "member(X, [X]).\ncount_to(0) :- !.\ncount_to(N) :- M is N - 1, count_to(M).\n"
                         "do(count_to(500)), choice([turn(h, l_elbow, front, 0.3), turn(h, r_elbow, front, 0.3)]), "
                         "do(member(Y, [a, b])), test(Y == a).\n",
    # an evaluation that stops half-way with an error
    "failing": "walk_forward(h, 0.7, 1), turn(h, r_elbow, front, 0.5), test(1 > 2).\n",
}
PAIRS = [("walk", "kalimera"), ("walk", "own_walk_pose"), ("kalimera", "shadow_and_choice"),
         ("walk", "failing"), ("kalimera", "walk")]


def _json(name: str, humanoid, seed: int = 0) -> str:
    program = parse(SCRIPTS[name], f"{name}.step")
    anim = evaluate(program, humanoid, library=stdlib_programs(), seed=seed, name=name)
    return emit("json", None, humanoid, anim)


def _run(name: str, humanoid) -> str | None:
    try:
        return _json(name, humanoid, seed=7)
    except StepError as err:
        return "error: " + "; ".join(d.message for d in err.diagnostics)


@pytest.mark.parametrize("a, b", PAIRS, ids=[f"{a}-{b}-{a}" for a, b in PAIRS])
def test_evaluating_a_then_b_then_a_gives_a_twice_byte_for_byte(a: str, b: str, humanoid) -> None:
    first = _json(a, humanoid)
    other = _run(b, humanoid)
    again = _json(a, humanoid)
    assert first == again
    assert other != first  # B really is a different evaluation
    assert json.loads(first)["duration"] > 0


def test_failing_script_really_fails(humanoid) -> None:
    assert _run("failing", humanoid).startswith("error: action failed")


def test_an_evaluation_after_others_matches_a_fresh_process(humanoid) -> None:
    for name in SCRIPTS:
        _run(name, humanoid)
    here = _json("walk", humanoid)
    code = ("import sys; from step2vrml.avatar.loader import load_avatar; from step2vrml.emit import emit; "
            "from step2vrml.evaluate import evaluate; from step2vrml.step.library import stdlib_programs; "
            "from step2vrml.step.parser import parse; "
            f"h = load_avatar({str(MODELS / 'default.wrl')!r})[1][0]; "
            f"a = evaluate(parse({SCRIPTS['walk']!r}, 'walk.step'), h, library=stdlib_programs(), name='walk'); "
            "sys.stdout.write(emit('json', None, h, a))")
    fresh = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert fresh.stdout == here


# ---------------------------------------------------------------- nothing is made twice


class _Counts:
    def __init__(self, monkeypatch) -> None:
        self.compiled = self.indexes = self.generated = 0
        real_compiled, real_index, real_function = (clauses_mod.Compiled, clauses_mod.Predicate._build_index,
                                                    clauses_mod._CodeGen.function)
        counts = self

        class Counting(real_compiled):
            __slots__ = ()

            def __init__(self, clause) -> None:
                counts.compiled += 1
                super().__init__(clause)

        def build_index(pred) -> None:
            counts.indexes += 1
            real_index(pred)

        def function(gen):
            counts.generated += 1
            return real_function(gen)

        monkeypatch.setattr(clauses_mod, "Compiled", Counting)
        monkeypatch.setattr(clauses_mod.Predicate, "_build_index", build_index)
        monkeypatch.setattr(clauses_mod._CodeGen, "function", function)


@pytest.mark.parametrize("name", ["walk", "kalimera"])
def test_a_second_evaluation_compiles_and_indexes_no_library_clause(name: str, humanoid, monkeypatch) -> None:
    _json(name, humanoid)
    counts = _Counts(monkeypatch)
    _json(name, humanoid)  # these scripts define no clauses of their own
    assert (counts.compiled, counts.indexes) == (0, 0)


def test_generated_code_is_made_once_for_all_engines(monkeypatch) -> None:
    program = parse("len([], 0).\nlen([_|T], N) :- len(T, M), N is M + 1.\n", "len.step")
    rules = combine(parse("", "user.step"), [program]).clauses
    counts = _Counts(monkeypatch)
    made, answers = [], []
    for _ in range(3):
        engine = Engine(rules)
        b = Bindings()
        assert engine.first(parse_term(f"len([{', '.join('x' * 30)}], N)"), b)
        answers.append(b.lookup("N"))
        made.append(counts.generated)
    # the recursive clause is written as Python on its 20th call, in the first engine, and only then
    assert made == [1, 1, 1] and answers == [parse_term("30")] * 3


def test_library_sentences_give_the_same_clause_objects(humanoid) -> None:
    library = stdlib_programs()
    user = parse(SCRIPTS["walk"], "walk.step")
    first, second = combine(user, library).clauses, combine(parse(SCRIPTS["walk"], "walk.step"), library).clauses
    assert len(first) == len(second) > 100
    assert all(x is y for x, y in zip(first, second))


def test_user_clauses_shadow_cached_library_clauses_only_while_they_are_there() -> None:
    library = stdlib_programs()
    plain = combine(parse("pose_reset(h).", "a.step"), library).clauses
    own = combine(parse(SCRIPTS["own_walk_pose"], "b.step"), library).clauses
    heads = [c.head for c in own if c.head.functor == "script" and c.head.args[0].functor == "walk_pose"]
    assert len(heads) == 1 and heads[0].span.file == "b.step"
    again = combine(parse("pose_reset(h).", "c.step"), library).clauses
    assert len(again) == len(plain) and all(x is y for x, y in zip(plain, again))


def test_a_library_fact_named_like_a_user_script_is_an_action_only_for_that_user() -> None:
    lib = [parse("bow_pose(a).\nscript(nod(H), Action) :- Action = turn(H, skullbase, front, 0.5).\n", "lib.step")]
    fact = combine(parse("nod(h).", "u1.step"), lib).clauses
    assert [c.head for c in fact if c.head.functor == "bow_pose"] == [parse_term("bow_pose(a)")]
    clash = combine(parse("script(bow_pose(H), A) :- A = nod(H).\nnod(h).", "u2.step"), lib)
    assert [c for c in clash.clauses if c.span.file == "lib.step" and c.head.functor == "bow_pose"] == []
    assert any("top-level actions in a library file are ignored" in d.message for d in clash.problems)
    back = combine(parse("nod(h).", "u3.step"), lib).clauses
    assert [x is y for x, y in zip(fact, back)] == [True, True]


# ---------------------------------------------------------------- engines stay apart


def _shared_rules():
    return combine(parse("", "user.step"), [parse("p(1).\np(2).\nq(a, 1).\nq(b, 2).\n", "lib.step")]).clauses


def _answers(engine: Engine, goal: str, var: str) -> list:
    b = Bindings()
    out = []
    for _ in engine.solve(parse_term(goal), b):
        out.append(b.lookup(var))
    return out


def test_a_clause_added_to_one_engine_is_not_seen_by_the_others() -> None:
    rules = _shared_rules()
    one, two = Engine(rules), Engine(rules)
    assert _answers(one, "q(b, X)", "X") == [parse_term("2")]  # builds (and shares) the index
    one.add_clause(Clause(parse_term("q(b, 3)"), Atom("true"), rules[0].span))
    one.add_clause(Clause(parse_term("p(3)"), Atom("true"), rules[0].span))
    assert _answers(one, "q(b, X)", "X") == [parse_term("2"), parse_term("3")]
    assert len(_answers(one, "p(X)", "X")) == 3
    for engine in (two, Engine(rules)):
        assert _answers(engine, "q(b, X)", "X") == [parse_term("2")]
        assert len(_answers(engine, "p(X)", "X")) == 2
        assert len(engine.clauses_for("q", 2)) == 2


def test_engines_over_the_same_clauses_name_fresh_variables_alike() -> None:
    rules = combine(parse("", "u.step"), [parse("pair(X, f(X, Y)).\n", "lib.step")]).clauses
    names = []
    for _ in range(3):
        engine = Engine(rules)
        b = Bindings()
        assert engine.first(parse_term("pair(a, T)"), b)
        names.append(str(b.lookup("T")))
    assert names[0] == names[1] == names[2] and "#" in names[0]


def test_the_caches_are_bounded(monkeypatch) -> None:
    monkeypatch.setattr(clauses_mod, "_SHARED", type(clauses_mod._SHARED)())
    monkeypatch.setattr(clauses_mod, "_SHARED_MAX", 3)
    monkeypatch.setattr(library_mod, "_LIBRARY_CLAUSES", {})
    monkeypatch.setattr(library_mod, "_LIBRARY_CLAUSES_MAX", 5)
    for i in range(6):
        lib = parse(f"p{i}(1).\np{i}(2).\nr{i}(x).\n", f"lib{i}.step")
        engine = Engine(combine(parse("", "u.step"), [lib]).clauses)
        assert len(_answers(engine, f"p{i}(X)", "X")) == 2
        assert len(clauses_mod._SHARED) <= 3 and len(library_mod._LIBRARY_CLAUSES) <= 5


# ---------------------------------------------------------------- the memos of library.py


def _reference_humanoid_atoms(clauses, groups, scripts) -> set[str]:
    """humanoid_atoms as first written: a walk over every term, nothing remembered."""
    from step2vrml.step import vocabulary

    found: set[str] = set()
    stack = [c.head for c in clauses] + [c.body for c in clauses] + [g.term for g in groups]
    while stack:
        term = stack.pop()
        if isinstance(term, Struct):
            key = (term.functor, len(term.args))
            form = vocabulary.VOCABULARY.get(key)
            if (key in scripts or (form is not None and form.roles[0] == vocabulary.HUMANOID)) \
                    and isinstance(term.args[0], Atom):
                found.add(term.args[0].name)
            stack.extend(term.args)
    return found


GALLERY_SCRIPTS = sorted(GALLERY.glob("*/*.step"))[::7]


@pytest.mark.parametrize("path", GALLERY_SCRIPTS, ids=[p.stem for p in GALLERY_SCRIPTS])
def test_humanoid_atoms_match_a_plain_walk(path) -> None:
    program = parse(path.read_text(encoding="utf-8"), str(path))
    extra = parse("script(greet2(Who, X), A) :- A = turn(Who, r_elbow, X, 1).\nhelper :- greet2(bob, up).\n", "x")
    for _ in range(2):  # the second time from the memos
        combined = combine(program, [extra, *stdlib_programs()])
        got = humanoid_atoms(combined.clauses, combined.actions, combined.scripts)
        assert got == _reference_humanoid_atoms(combined.clauses, combined.actions, combined.scripts)
        assert "bob" in got and len(got) >= 2  # the extra script's caller, and the script's own


# ---------------------------------------------------------------- the command line imports little


def _modules_after(argv: list[str]) -> set[str]:
    code = ("import sys; from step2vrml.cli import main; code = main(sys.argv[1:]); "
            "print(' '.join(sorted(sys.modules))); sys.exit(code)")
    out = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


def test_commands_import_only_what_they_need(tmp_path) -> None:
    compiled = _modules_after([str(GALLERY / "body" / "walk.step"), "default", "-o", str(tmp_path / "w.wrl")])
    checked = _modules_after(["check", str(GALLERY / "body" / "walk.step")])
    for modules in (compiled, checked):
        assert not {m for m in modules if m.split(".")[0] in ("jinja2", "pygments", "tqdm")}
        assert "importlib.metadata" not in modules  # --version looks the version up only when asked
        assert "step2vrml.commands.gallery" not in modules and "step2vrml.commands.inspect" not in modules
    assert "step2vrml.commands.compile" not in checked and "step2vrml.emit" not in checked


def test_version_and_help_still_work() -> None:
    version = subprocess.run([sys.executable, "-m", "step2vrml", "--version"], capture_output=True, text=True,
                             cwd=ROOT)
    assert version.returncode == 0 and version.stdout.startswith("step2vrml ")
    top = subprocess.run([sys.executable, "-m", "step2vrml", "-h"], capture_output=True, text=True, cwd=ROOT)
    assert top.returncode == 0 and all(name in top.stdout for name in ("compile", "gallery", "sign", "check"))
    sub = subprocess.run([sys.executable, "-m", "step2vrml", "sign", "-h"], capture_output=True, text=True, cwd=ROOT)
    assert sub.returncode == 0 and "--srt" in sub.stdout


# ---------------------------------------------------------------- made when first needed

LAZY_PROGRAM = """colour(red, 1).
colour(green, 2).
colour(blue, 3).
weigh(X, W) :- colour(X, N), W is N * 2.
weigh(X, W) :- W is X + heavy.
"""


def _lazy_outcomes(prepare_first: bool) -> list[str]:
    """What a few goals give (answers, or the error with its location) over a fresh parse of LAZY_PROGRAM."""
    from step2vrml.diagnostics import format_diagnostic

    rules = combine(parse(LAZY_PROGRAM, "lazy.step"), []).clauses
    if prepare_first:  # as the engine did before: every clause templated before the first call
        for clause in rules:
            clauses_mod.compiled(clause).prepare()
    engine, out = Engine(rules), []
    for goal in ("weigh(green, W)", "colour(C, 3)", "weigh(7, W)"):
        b = Bindings()
        try:
            out.append(str(engine.first(parse_term(goal), b) and (b.resolve(parse_term("W")),
                                                                   b.resolve(parse_term("C")))))
        except StepError as err:
            out.append(format_diagnostic(err.diagnostics[0]))
    return out


def test_clauses_made_on_first_try_answer_and_fail_as_clauses_made_up_front() -> None:
    lazy, eager = _lazy_outcomes(False), _lazy_outcomes(True)
    assert lazy == eager
    assert "lazy.step:5:" in lazy[2] and "heavy" in lazy[2]  # the error keeps its file:line:col


def test_only_the_clauses_a_run_tries_are_templated() -> None:
    rules = combine(parse(LAZY_PROGRAM, "lazy.step"), []).clauses
    engine = Engine(rules)
    assert engine.first(parse_term("colour(blue, N)"), Bindings())
    made = [clauses_mod.compiled(c).names is not None for c in rules]
    assert made == [False, False, True, False, False]  # the index led straight to the third fact
    assert engine.rename(rules[4]).span == rules[4].span  # rename templates the clause it is given


def test_the_cached_stdlib_brings_the_memos_a_fresh_parse_makes(tmp_path, monkeypatch) -> None:
    """The Clause, templates, calls and names stored with the stdlib entry equal those worked out anew."""
    from step2vrml.step.clauses import templates

    monkeypatch.setenv("STEP2VRML_CACHE", str(tmp_path / "cache"))
    library_mod._stdlib.cache_clear()
    try:
        library_mod._stdlib()  # a miss: parsed, prepared and stored
        library_mod._stdlib.cache_clear()
        programs = library_mod._stdlib()  # a hit: read back
        assert list((tmp_path / "cache").glob("stdlib-*.pickle"))
        checked = 0
        for program in programs:
            fresh = {id(s): s for s in program.sentences}
            for sentence in fresh.values():
                memo = sentence.memo
                if "templates" not in memo:
                    continue
                kind = library_mod.classify(sentence, {})
                if not isinstance(kind, Clause):  # a lone action term, ignored in a library
                    continue
                assert memo["clause"][0] == kind and memo["clause"][0].memo is memo
                assert memo["templates"] == templates(kind.head, kind.body)
                assert memo["atom_calls"] == library_mod._atom_calls([kind.head, kind.body])
                assert memo["mentioned"] == frozenset(library_mod._names_in(kind.body))
                checked += 1
        assert checked > 300
    finally:
        library_mod._stdlib.cache_clear()


def test_only_the_whole_process_command_tunes_the_process(tmp_path) -> None:
    """main(argv) leaves the process alone; the process's own one-shot command asks for one BLAS
    thread and freezes the heap (gc.freeze), which changes no output byte."""
    out_a, out_b = tmp_path / "a.wrl", tmp_path / "b.wrl"
    code = ("import gc, os, sys\nfrom step2vrml.cli import main\n"
            f"assert main(['sign', 'Καλημέρα', '-a', 'default', '-o', {str(out_a)!r}]) == 0\n"
            "print(gc.get_freeze_count() == 0, 'OPENBLAS_NUM_THREADS' not in os.environ)\n"
            f"sys.argv = ['step2vrml', 'sign', 'Καλημέρα', '-a', 'default', '-o', {str(out_b)!r}]\n"
            "assert main() == 0\n"
            "print(gc.get_freeze_count() > 0, os.environ['OPENBLAS_NUM_THREADS'])\n")
    env = {k: v for k, v in __import__("os").environ.items() if not k.endswith("_NUM_THREADS")}
    done = subprocess.run([sys.executable, "-c", code], env=dict(env, PYTHONPATH=str(ROOT)), check=True,
                          capture_output=True, text=True)
    assert done.stdout.split() == ["True", "True", "True", "1"]
    assert out_a.read_bytes() == out_b.read_bytes()


def test_generate_tried_writes_the_code_of_clauses_tried_only():
    """The resident zygote's step (clauses.generate_tried): a clause tried once runs as generated code,
    with the same answers; one never tried is left alone."""
    program = parse("len([], 0).\nlen([_ | T], N) :- len(T, M), N is M + 1.\nnever(x).\n", "<gen>")
    engine = Engine(combine(program).clauses)

    def answer() -> int:
        b = Bindings()
        goal = parse_term("len([a, b, c], N)")
        assert engine.first(goal, b)
        return b.resolve(goal.args[1]).value

    assert answer() == 3
    memos = [c.memo for c in engine.clauses_for("len", 2) + engine.clauses_for("never", 1)]
    assert clauses_mod.generate_tried(memos) == 2  # both len/2 clauses; never/1 was not tried
    made = [m["compiled"] for m in memos[:2]]
    assert all(c.run.__qualname__ == "clause" for c in made)  # the _CodeGen function, no more warming up
    assert "compiled" not in memos[2] or memos[2]["compiled"].names is None
    assert answer() == 3 and clauses_mod.generate_tried(memos) == 0
