"""The STEP parser: term tables in canonical form, spans, golden syntax errors, mutations, speed."""

from __future__ import annotations

import difflib
import os
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from step2vrml.diagnostics import SOURCES, StepError, format_diagnostic
from step2vrml.step.parser import MAX_ERRORS, parse, parse_term
from step2vrml.step.syntax import (
    CONS, NIL, Atom, Number, String, Struct, Term, Var, format_term, list_items,
)

from conftest import ROOT

CASES = ROOT / "tests" / "cases" / "step_syntax"
CASE_FILES = sorted(CASES.glob("*.step"))
UPDATE = os.environ.get("STEP2VRML_UPDATE_GOLDEN") == "1"
SYMBOL_FUNCTORS = {"-", "+", "*", "/", "//", "**", "=", "\\=", "=:=", "=\\=", "<", ">", "=<",
                   ">=", "==", "\\==", ":-", "->", "\\+", "=..", "@<", "@>", "@=<", "@>=",
                   "/\\", "\\/", "<<", ">>", "^"}


# ---------------------------------------------------------------- canonical form

def _quote(text: str, q: str) -> str:
    out = text.replace("\\", "\\\\").replace(q, "\\" + q).replace("\n", "\\n").replace("\t", "\\t")
    out = re.sub(r"[\x00-\x1f\x7f]", lambda m: f"\\x{ord(m.group()):x}\\", out)
    return q + out + q


def _name(name: str, functor: bool) -> str:
    bare = re.fullmatch(r"\w+", name) and not name[0].isdigit() and name[0] != "_" \
        and not name[0].isupper()
    if bare or name in ("[]", "!") or functor and name in SYMBOL_FUNCTORS:
        return name
    return _quote(name, "'")


def canonical(term: Term) -> str:
    """Functional notation that shows the structure: `is(X, +(A, 1))`, lists as `[a, b|T]`."""
    if isinstance(term, Struct):
        if term.functor == CONS and len(term.args) == 2:
            items, tail = list_items(term)
            inner = ", ".join(canonical(t) for t in items)
            return f"[{inner}]" if tail == NIL else f"[{inner}|{canonical(tail)}]"
        return f"{_name(term.functor, True)}({', '.join(canonical(a) for a in term.args)})"
    if isinstance(term, Atom):
        return _name(term.name, False)
    if isinstance(term, Var):
        return term.name
    if isinstance(term, Number):
        return repr(term.value)
    if isinstance(term, String):
        return _quote(term.value, '"')
    raise TypeError(f"not a term: {term!r}")


# ---------------------------------------------------------------- term table

TERM_CASES = [
    # literals
    ("walk", "walk"),
    ("'Quoted atom'", "'Quoted atom'"),
    ("'it''s'", "'it\\'s'"),
    (r"'a\\b\'c\nd\te'", r"'a\\b\'c\nd\te'"),
    (r"'\x41\\x42\'", "'AB'"),
    (r"'\101\'", "'A'"),
    ("'multi\\\nline'", "multiline"),
    ("''", "''"),
    ("[]", "[]"),
    ("'[]'", "[]"),
    ("!", "!"),
    ("X", "X"),
    ("_Y", "_Y"),
    ("_", "_G1"),
    ("f(_, _, _)", "f(_G1, _G2, _G3)"),
    ("f(_X, _X)", "f(_X, _X)"),
    ("42", "42"),
    ("-7", "-7"),
    ("+7", "7"),
    ("3.14", "3.14"),
    ("-0.5", "-0.5"),
    ("1.0e3", "1000.0"),
    ("2.5E-2", "0.025"),
    ("1e5", "100000.0"),
    ("0x1F", "31"),
    ("0b101", "5"),
    ("0o17", "15"),
    ('"a string"', '"a string"'),
    (r'"say \"hi\"\n"', r'"say \"hi\"\n"'),
    ('"it\'s"', '"it\'s"'),
    ('""""', '"\\""'),
    # compound terms and lists
    ("turn(humanoid, l_shoulder, front, fast)", "turn(humanoid, l_shoulder, front, fast)"),
    ("rotation(1, 0, 0, 1.57)", "rotation(1, 0, 0, 1.57)"),
    ("'hello world'(x)", "'hello world'(x)"),
    ("[a, b | T]", "[a, b|T]"),
    ("[H|T]", "[H|T]"),
    ("[a]", "[a]"),
    ("[[1, 2], [], [3]]", "[[1, 2], [], [3]]"),
    ("[a, [b | c]]", "[a, [b|c]]"),
    ("[ ]", "[]"),
    ("seq([turn(h, a, b, fast), par([x, y])])", "seq([turn(h, a, b, fast), par([x, y])])"),
    # operators: priorities and associativity
    ("a :- b, c ; d -> e", ":-(a, ';'(','(b, c), ->(d, e)))"),
    ("a :- b, c, d", ":-(a, ','(b, ','(c, d)))"),
    ("a ; b ; c", "';'(a, ';'(b, c))"),
    ("a -> b ; c", "';'(->(a, b), c)"),
    ("(a, b)", "','(a, b)"),
    ("f((a, b))", "f(','(a, b))"),
    ("f((a :- b))", "f(:-(a, b))"),
    ("1 - 2 - 3", "-(-(1, 2), 3)"),
    ("1 - (2 - 3)", "-(1, -(2, 3))"),
    ("1 + 2 * 3", "+(1, *(2, 3))"),
    ("(1 + 2) * 3", "*(+(1, 2), 3)"),
    ("8 / 4 / 2", "/(/(8, 4), 2)"),
    ("7 // 2 mod 3", "mod(//(7, 2), 3)"),
    ("2 ** 3", "**(2, 3)"),
    ("2 ** -1", "**(2, -1)"),
    ("- 2 ** 3", "-(**(2, 3))"),
    ("- 1", "-(1)"),
    ("-1", "-1"),
    ("- X", "-(X)"),
    ("-(1)", "-(1)"),
    ("- (1)", "-(1)"),
    ("-(1, 2)", "-(1, 2)"),
    ("- - X", "-(-(X))"),
    ("a - 1", "-(a, 1)"),
    ("a -1", "-(a, 1)"),
    ("a-1", "-(a, 1)"),
    ("X - -1", "-(X, -1)"),
    ("X is -Y", "is(X, -(Y))"),
    ("X is -1", "is(X, -1)"),
    ("X is A + 1", "is(X, +(A, 1))"),
    ("X is (X1-X)/Steps", "is(X, /(-(X1, X), Steps))"),
    ("X=-1", "=(X, -1)"),
    ("A*-B", "*(A, -(B))"),
    ("X is Y-(Z*2)", "is(X, -(Y, *(Z, 2)))"),
    ("X = Y", "=(X, Y)"),
    ("X \\= Y", "\\=(X, Y)"),
    ("X =:= Y", "=:=(X, Y)"),
    ("X =\\= Y", "=\\=(X, Y)"),
    ("X < Y", "<(X, Y)"),
    ("X > Y", ">(X, Y)"),
    ("X =< Y", "=<(X, Y)"),
    ("X >= Y", ">=(X, Y)"),
    ("X == Y", "==(X, Y)"),
    ("X \\== Y", "\\==(X, Y)"),
    ("sign(D1-D)>sign(0.001-D)", ">(sign(-(D1, D)), sign(-(0.001, D)))"),
    # the rest of ISO's operator table: 700 xfx =.. @< @> @=< @>=; 500 yfx /\ \/ xor;
    # 400 yfx rem << >>; 200 xfy ^
    ("X =.. [f, a]", "=..(X, [f, a])"),
    ("f(a) =.. L", "=..(f(a), L)"),
    ("X =.. L, L = [F|_]", "','(=..(X, L), =(L, [F|_G1]))"),
    ("X=..Y", "=..(X, Y)"),
    ("=..(X, Y)", "=..(X, Y)"),
    ("X @< Y", "@<(X, Y)"),
    ("X @> Y", "@>(X, Y)"),
    ("X @=< Y", "@=<(X, Y)"),
    ("X @>= Y", "@>=(X, Y)"),
    ("a @< b, b @< c", "','(@<(a, b), @<(b, c))"),
    ("X @< Y + 1", "@<(X, +(Y, 1))"),
    ("7 rem 2", "rem(7, 2)"),
    ("7 rem 2 * 3", "*(rem(7, 2), 3)"),
    ("1 + 7 rem 2", "+(1, rem(7, 2))"),
    ("A xor B xor C", "xor(xor(A, B), C)"),
    ("A xor B * C", "xor(A, *(B, C))"),
    ("a + b xor c", "xor(+(a, b), c)"),
    ("1 << 2 >> 3", ">>(<<(1, 2), 3)"),
    ("1 + 2 << 3", "+(1, <<(2, 3))"),
    ("X<<-1", "<<(X, -1)"),
    ("A /\\ B \\/ C", "\\/(/\\(A, B), C)"),
    ("A \\/ B /\\ C", "/\\(\\/(A, B), C)"),
    ("A /\\ B * C", "/\\(A, *(B, C))"),
    ("2 ^ 3", "^(2, 3)"),
    ("2 ^ 3 ^ 4", "^(2, ^(3, 4))"),
    ("(2 ^ 3) ^ 4", "^(^(2, 3), 4)"),
    ("2 ^ 3 ** 4", "^(2, **(3, 4))"),
    ("2 ^ -1", "^(2, -1)"),
    ("2 ^ - X", "^(2, -(X))"),
    ("- 2 ^ 3", "-(^(2, 3))"),
    ("2 * 3 ^ 2", "*(2, ^(3, 2))"),
    ("X is 2 ^ 10 rem 7", "is(X, rem(^(2, 10), 7))"),
    ("foo(rem, xor)", "foo(rem, xor)"),
    ("rem(7, 2)", "rem(7, 2)"),
    ("\\+ a = b", "\\+(=(a, b))"),
    ("a :- \\+ b, c", ":-(a, ','(\\+(b), c))"),
    ("a :- b, !, c", ":-(a, ','(b, ','(!, c)))"),
    ("is(X, 1)", "is(X, 1)"),
    ("X is(1)", "is(X, 1)"),
    ("=(X, Y)", "=(X, Y)"),
    ("mod(7, 2)", "mod(7, 2)"),
    ("foo(is, mod)", "foo(is, mod)"),
    ("'-'", "'-'"),
    ("'-'(1)", "-(1)"),
    ("f(- 1, -1)", "f(-(1), -1)"),
    ("[-1, - 1]", "[-1, -(1)]"),
    # Greek and other scripts
    ("κ", "κ"),
    ('γράμμα(κ, \'Κάππα\', "κοινωνία")', 'γράμμα(κ, \'Κάππα\', "κοινωνία")'),
    ("Λέξη", "Λέξη"),
    ("StεpLength", "StεpLength"),
    # layout and comments
    ("f( a , b )", "f(a, b)"),
    ("f(a, % comment\n b)", "f(a, b)"),
    ("f(a, /* block\n comment */ b)", "f(a, b)"),
    ("f(a,\u00a0b)", "f(a, b)"),
    ("walk.", "walk"),
    ("walk. % done", "walk"),
]


@pytest.mark.parametrize("source, expected", TERM_CASES, ids=[c[0] for c in TERM_CASES])
def test_term_structure(source: str, expected: str) -> None:
    assert canonical(parse_term(source)) == expected


@pytest.mark.parametrize("source, expected", TERM_CASES, ids=[c[0] for c in TERM_CASES])
def test_canonical_form_reparses_to_the_same_term(source: str, expected: str) -> None:
    term = parse_term(source)
    assert parse_term(canonical(term)) == term


ROUND_TRIP = [
    "turn(humanoid, l_shoulder, front, fast)",
    "seq([a, b, c])",
    "X is A - B",
    "X is -1",
    "1 - 2 - 3",
    "a :- b, c",
    "do(Steps1 is Steps - 1)",
    "[a, b | T]",
    "f(-(1))",
    '"a \\"quoted\\" string"',
    "rotation(1, 0, 0, 1.57)",
    "if_then_else(X > 0, a, b)",
    "κ(Α, [β])",
]


@pytest.mark.parametrize("source", ROUND_TRIP)
def test_format_term_round_trips(source: str) -> None:
    term = parse_term(source)
    assert parse_term(format_term(term)) == term


# ---------------------------------------------------------------- spans

SPAN_CASES = [
    # source, path of argument indexes, (line, column, end_line, end_column)
    ("turn(h, l_shoulder, front, fast)", (), (1, 1, 1, 32)),
    ("turn(h, l_shoulder, front, fast)", (1,), (1, 9, 1, 18)),
    ("X is A + 1", (), (1, 1, 1, 10)),
    ("X is A + 1", (1,), (1, 6, 1, 10)),
    ("X is A + 1", (1, 1), (1, 10, 1, 10)),
    ("f(-12)", (0,), (1, 3, 1, 5)),
    ("f('it''s')", (0,), (1, 3, 1, 9)),
    ("f(\n  [a,\n   b])", (0,), (2, 3, 3, 5)),
    ("- X", (), (1, 1, 1, 3)),
    ("f(κόσμος, Λ)", (1,), (1, 11, 1, 11)),
]


def _at(term: Term, path: tuple[int, ...]) -> Term:
    for i in path:
        term = term.args[i]
    return term


@pytest.mark.parametrize("source, path, where", SPAN_CASES)
def test_spans(source: str, path: tuple[int, ...], where: tuple[int, int, int, int]) -> None:
    term = parse_term(source, "span.step")
    span = _at(term, path).span
    assert span.file == "span.step"
    assert (span.line, span.column, span.end_line, span.end_column) == where


def test_sentences_and_their_spans() -> None:
    program = parse("a.\n  b :- c.\nx, y,\n z.\n", "s.step")
    assert program.filename == "s.step" and program.source.startswith("a.")
    assert [canonical(s.term) for s in program.sentences] == [
        "a", ":-(b, c)", "','(x, ','(y, z))"]
    assert [(s.span.line, s.span.column, s.span.end_line, s.span.end_column)
            for s in program.sentences] == [(1, 1, 1, 2), (2, 3, 2, 9), (3, 1, 4, 3)]


def test_empty_file_is_a_program_without_sentences() -> None:
    for text in ("", "   \n", "% only a comment\n", "/* block */"):
        assert parse(text, "empty.step").sentences == []


def test_byte_order_mark_is_layout() -> None:
    program = parse("\ufeffwalk.\n", "bom.step")
    assert [canonical(s.term) for s in program.sentences] == ["walk"]


def test_anonymous_variables_are_numbered_per_file() -> None:
    program = parse("f(_, _).\ng(_).\n", "a.step")
    assert [canonical(s.term) for s in program.sentences] == ["f(_G1, _G2)", "g(_G3)"]
    again = parse("h(_).\n", "b.step")
    assert canonical(again.sentences[0].term) == "h(_G1)"


def test_source_is_registered_for_diagnostics() -> None:
    parse("walk.\n", "registered.step")
    assert SOURCES.line("registered.step", 1) == "walk."


# ---------------------------------------------------------------- golden cases

def _render(path: Path) -> tuple[str, str]:
    """('.out', sentences with spans) for a valid file, ('.err', diagnostics) otherwise."""
    text = path.read_bytes().decode("utf-8")
    try:
        program = parse(text, path.name)
    except StepError as err:
        return ".err", "\n".join(format_diagnostic(d) for d in err.diagnostics) + "\n"
    lines = [f"{s.span.line}:{s.span.column}-{s.span.end_line}:{s.span.end_column} "
             f"{canonical(s.term)}" for s in program.sentences]
    return ".out", "".join(line + "\n" for line in lines)


@pytest.mark.parametrize("path", CASE_FILES, ids=[p.stem for p in CASE_FILES])
def test_golden(path: Path) -> None:
    suffix, actual = _render(path)
    golden = path.with_suffix(suffix)
    other = path.with_suffix(".out" if suffix == ".err" else ".err")
    if UPDATE:
        golden.write_text(actual, encoding="utf-8")
        other.unlink(missing_ok=True)
        return
    if other.exists():
        pytest.fail(f"{path.name} was expected to give {other.suffix}, got {suffix}:\n{actual}")
    if not golden.exists():
        pytest.fail(f"no golden {golden.name}; run with STEP2VRML_UPDATE_GOLDEN=1\n{actual}")
    expected = golden.read_text(encoding="utf-8")
    if actual != expected:
        diff = difflib.unified_diff(expected.splitlines(True), actual.splitlines(True),
                                    str(golden.name), "actual")
        pytest.fail("".join(diff))


def test_golden_cases_cover_the_slips() -> None:
    stems = {p.stem for p in CASE_FILES}
    for needed in ("missing_period_eof", "missing_comma_actions", "unclosed_paren",
                   "unclosed_bracket", "stray_paren", "curly_single_quote",
                   "unterminated_quoted_atom", "unterminated_block_comment",
                   "lowercase_variable", "operator_at_end", "empty", "thesis_typo"):
        assert needed in stems


# ---------------------------------------------------------------- error details

ERROR_CASES = [
    # source, message, (line, column)
    ("turn(h, a, b, fast)", "missing '.' at the end of this clause", (1, 20)),
    ("a(1)\nb(2).", "expected ',' between actions", (1, 5)),
    ("f(a, b.", "'(' opened here is never closed", (1, 2)),
    ("[a, b.", "'[' opened here is never closed", (1, 1)),
    ("f(a)).", "stray ')': no '(' is open here", (1, 5)),
    ("[a).", "unbalanced ')': the innermost open bracket is the '[' at line 1, column 1", (1, 3)),
    ("turn(h, \u2018x\u2019).", "curly quote \u2018 in the source: use a straight quote '", (1, 9)),
    ("say(\u201chi\u201d).", 'curly quote \u201c in the source: use a straight quote "', (1, 5)),
    ("test(a \u037e b).", "Greek question mark \u037e (U+037E) in the source: use a plain "
                         "semicolon ;", (1, 8)),
    ("a \u0387", "Greek ano teleia \u0387 (U+0387) in the source: use a plain '.' or ','", (1, 3)),
    ("l_sho\u200bulder.", "invisible zero-width space (U+200B) in the source: delete it", (1, 6)),
    ("X is 1 \u2013 2.", "en dash \u2013 (U+2013) in the source: use a plain minus -", (1, 8)),
    ("f('abc).", "unterminated quoted atom: this ' is never closed on its line", (1, 3)),
    ('f("abc).', 'unterminated string: this " is never closed on its line', (1, 3)),
    ("a. /* b", "unterminated block comment: this '/*' has no closing '*/'", (1, 4)),
    ("steps is N - 1.", "'steps' is an atom, not a variable: variables start with an "
                        "upper-case letter (Steps)", (1, 1)),
    ("X is 1 + .", "missing term after '+'", (1, 8)),
    ("X is 1 +", "missing term after '+'", (1, 8)),
    ("turn (h).", "no space allowed between 'turn' and '(': write 'turn(...)'", (1, 6)),
    ("Turn(h).", "'Turn' starts with an upper-case letter, so it is a variable and cannot "
                 "take arguments: write 'turn(...)'", (1, 1)),
    ("X <= 1.", "unknown operator '<='; did you mean '=<'?", (1, 3)),
    ("X = Y = Z.", "operator priority clash at '=': add parentheses to say which operator "
                   "applies first", (1, 7)),
    ("wave().", "empty argument list: write 'wave' without '()'", (1, 5)),
    ("X is 2x.", "malformed number '2x'", (1, 6)),
    ("a | b.", "'|' is only allowed in a list, as in [Head | Tail]", (1, 3)),
    ("[a | b | c].", "only one term may follow '|' in a list: [Head | Tail]", (1, 8)),
    ("f(a).g.", "'.' ends a clause and must be followed by a space or a new line", (1, 5)),
    ("f(a :- b).", "':-' (priority 1200) cannot stand in an argument or list item (priority 999): "
                   "put parentheses around its term, as in f((A :- B))", (1, 5)),
    ("f(a b).", "expected ',' between the arguments of 'f'", (1, 5)),
    ("[a b].", "expected ',' between list items", (1, 4)),
    ("f(, a).", "expected a term before ','", (1, 3)),
    ("a :- b :- c.", "a clause can have only one ':-'", (1, 8)),
    ("'a\\qb'.", "unknown escape '\\q' in a quoted atom: write '\\\\' for a backslash", (1, 3)),
    ("f(a) {b}.", "unexpected character '{'", (1, 6)),
    ("a.\n. b.", "unexpected '.': there is no clause before it", (2, 1)),
    ("X is - \\+ a.", "'\\+' (priority 900) cannot follow '-' here: put parentheses around "
                     "the '\\+' term", (1, 8)),
    ("X = 2 ** 3 ^ 4.", "operator priority clash at '^': add parentheses to say which operator "
                        "applies first", (1, 12)),  # xfx 200 then xfy 200: ISO rejects it too
    ("X =.. Y =.. Z.", "operator priority clash at '=..': add parentheses to say which operator "
                       "applies first", (1, 9)),
    ("X @<= Y.", "unknown operator '@<='; did you mean '@=<'?", (1, 3)),
    ("X =.. .", "missing term after '=..'", (1, 3)),
]


def test_unknown_operator_hint_lists_every_operator() -> None:
    with pytest.raises(StepError) as info:
        parse("X <=> Y.", "slip.step")
    hint = info.value.diagnostics[0].hint
    for op in ("=..", "@=<", "/\\", "\\/", "<<", ">>", "^", "**", " is ", " mod ", " rem ", " xor"):
        assert op in hint, op


# ---------------------------------------------------------------- the engine runs the new operators

ENGINE_CASES = [
    # goal text, variable, its value (as format_term writes it)
    ("X =.. [f, a]", "X", "f(a)"),
    ("point(1, 2) =.. L", "L", "[point, 1, 2]"),
    ("(a @< b -> X = yes ; X = no)", "X", "yes"),
    ("(f(z) @> g(a) -> X = yes ; X = no)", "X", "no"),
    ("(1 @=< 1, b @>= a -> X = yes ; X = no)", "X", "yes"),
    ("X is 7 rem -2", "X", "1"),
    ("X is 12 xor 10", "X", "6"),
    ("X is 1 << 4 >> 2", "X", "4"),
    ("X is 12 /\\ 10 \\/ 1", "X", "9"),
    ("X is 2 ^ 3 ^ 2", "X", "512"),
    ("X is 2 ^ 10 rem 7", "X", "2"),
]


@pytest.mark.parametrize("goal, name, value", ENGINE_CASES, ids=[c[0] for c in ENGINE_CASES])
def test_the_engine_runs_the_iso_operators_from_parsed_text(goal: str, name: str, value: str) -> None:
    from step2vrml.step.engine import Bindings, Engine  # noqa: PLC0415 - a later stage than parsing

    bindings = Bindings()
    answers = []
    for _ in Engine([]).solve(parse_term(goal, "query"), bindings):
        answers.append(format_term(bindings.lookup(name)))
    assert answers == [value]


@pytest.mark.parametrize("source, message, where", ERROR_CASES, ids=[c[0] for c in ERROR_CASES])
def test_error_message(source: str, message: str, where: tuple[int, int]) -> None:
    with pytest.raises(StepError) as info:
        parse(source, "slip.step")
    first = info.value.diagnostics[0]
    assert first.severity == "error"
    assert first.message == message
    assert (first.span.file, first.span.line, first.span.column) == ("slip.step", *where)


def test_recovery_reports_each_bad_clause() -> None:
    with pytest.raises(StepError) as info:
        parse("f(a b).\nok.\ng(a)).\nfine.\nh(.\n", "r.step")
    assert [d.span.line for d in info.value.diagnostics] == [1, 3, 5]


def test_missing_period_resumes_at_the_next_clause() -> None:
    with pytest.raises(StepError) as info:
        parse("a :- b\nc :- d.\ne :- f g.\n", "r.step")
    assert [(d.message, d.span.line) for d in info.value.diagnostics] == [
        ("missing '.' at the end of this clause", 1), ("expected ',' between actions", 3)]


def test_at_most_max_errors_then_a_note() -> None:
    with pytest.raises(StepError) as info:
        parse("f(a b).\n" * (MAX_ERRORS + 5), "many.step")
    diags = info.value.diagnostics
    assert len(diags) == MAX_ERRORS + 1
    assert diags[-1].severity == "note"
    assert diags[-1].message == f"stopped after {MAX_ERRORS} errors"
    with pytest.raises(StepError) as info:
        parse("f(a b).\n" * MAX_ERRORS, "exactly.step")
    assert [d.severity for d in info.value.diagnostics] == ["error"] * MAX_ERRORS


def test_parse_term_rejects_trailing_terms() -> None:
    with pytest.raises(StepError, match="expected a single term"):
        parse_term("a. b.")
    with pytest.raises(StepError, match="expected a term, found nothing"):
        parse_term("")


# ---------------------------------------------------------------- robustness

VALID_SOURCES = [p.read_text(encoding="utf-8") for p in CASE_FILES
                 if p.with_suffix(".out").exists() and p.stat().st_size < 4000]
ALPHABET = list("()[]{}|,.;:-+*/\\=<>'\"%!_ \n\tXaκΛ019eE") + ["/*", "*/", "\u2018", "\u201d",
                                                               "\u037e", "\u0387", "\u2013", "\x00"]


@st.composite
def mutated(draw) -> str:
    text = draw(st.sampled_from(VALID_SOURCES or ["walk."]))
    for _ in range(draw(st.integers(1, 4))):
        pos = draw(st.integers(0, len(text)))
        kind = draw(st.sampled_from(["insert", "delete", "replace"]))
        piece = draw(st.sampled_from(ALPHABET) | st.text(max_size=3))
        if kind == "insert":
            text = text[:pos] + piece + text[pos:]
        elif kind == "delete":
            text = text[:pos] + text[pos + 1:]
        else:
            text = text[:pos] + piece + text[pos + 1:]
    return text


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutations_raise_only_step_errors(text: str) -> None:
    try:
        program = parse(text, "mutant.step")
    except StepError as err:
        assert err.diagnostics
        lines = max(1, len(text.splitlines()) + 1)
        for diag in err.diagnostics:
            assert diag.severity in ("error", "note")
            format_diagnostic(diag)
            if diag.span is not None:
                assert 1 <= diag.span.line <= lines
                assert diag.span.column >= 1
    else:
        for sentence in program.sentences:
            assert sentence.span.line >= 1


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=40))
def test_arbitrary_text_raises_only_step_errors(text: str) -> None:
    try:
        parse(text, "noise.step")
    except StepError as err:
        for diag in err.diagnostics:
            format_diagnostic(diag)


# ---------------------------------------------------------------- size and speed

def test_ten_thousand_top_level_actions_parse() -> None:
    """The speed is bench/compile_speed.py's figure; here only that 10,000 actions parse, iteratively."""
    joints = ("l_shoulder", "r_shoulder", "l_elbow", "r_elbow")
    group = ",\n".join(f"turn(humanoid, {joints[i % 4]}, front, fast)" for i in range(10_000))
    group += ".\n"
    program = parse(group, "big.step")
    term, count = program.sentences[0].term, 1
    while isinstance(term, Struct) and term.functor == ",":  # iterate: the chain is 10,000 deep
        term, count = term.args[1], count + 1
    assert count == 10_000


def test_many_sentences_keep_their_lines() -> None:
    text = "".join(f"walk_forward(humanoid, 0.{i % 9 + 1}, {i % 5 + 1}).\n" for i in range(3000))
    program = parse(text, "many.step")
    assert len(program.sentences) == 3000
    assert [s.span.line for s in program.sentences] == list(range(1, 3001))
