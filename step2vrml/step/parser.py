"""STEP source text in, a `Program` of spanned Prolog terms out, or a `StepError` of syntax errors.

`parse(text, filename)` reads a whole `.step` file: rule clauses
(`script(Head, Action) :- Body.`), facts and helper predicates, and groups of
top-level actions (`a, b, c.`), each period-terminated item one `Sentence`.
`parse_term(text)` reads one term (the final period is optional).

Decisions:
- Operators and priorities are standard (ISO) Prolog: 1200 xfx `:-`; 1100 xfy
  `;`; 1050 xfy `->`; 1000 xfy `,`; 900 fy `\\+`; 700 xfx `= \\= is =:= =\\= < >
  =< >= == \\== =.. @< @> @=< @>=`; 500 yfx `+ - /\\ \\/ xor`; 400 yfx `* / //
  mod rem << >>`; 200 xfx `**`; 200 xfy `^`; 200 fy `-`. Operators become
  ordinary `Struct`s (`a - 1` is `-(a, 1)`).
- A sign written directly before a number where a term starts is part of the
  number: `-1` and `X is -1` give Number(-1) (and `+1` gives Number(1)); after
  a term it is an operator (`a -1` is `a - 1`); `- 1` and `- X` are `-(1)`, `-(X)`.
- A name directly followed by `(` is a functor (`f(a)`); with a space it is not
  (`f (a)` is an error that says so). An operator directly followed by `(`
  where a term starts is a functor too: `-(1)`, `=(X, Y)`. The word operators
  `is`, `mod`, `rem` and `xor` are operators only after a term, so `foo(is)`
  is the atom `is`. A symbol run that is an operator is one token even when a
  layout character follows: `X =.. L` (only `.` after another symbol
  character ends a clause, `X = a+.` being `a+` then the end). Quoted atoms are
  never operators: `'-'` is an atom. Bare operators are not atoms (quote them).
- Arguments and list items are read at priority 999, so `,` separates them;
  `(a, b)` in parentheses is a conjunction term.
- Names starting with a lower-case (or uncased) letter of any script are atoms
  (`κ`, `walk`); names starting with an upper-case letter of any script or `_`
  are variables. Each anonymous `_` is a fresh `Var` named `_G1`, `_G2`, ...
  numbered from 1 in each `parse` call.
- Quoted atoms `'it''s'` and strings `"..."` take the escapes `\\\\ \\' \\" \\n \\t
  \\r \\a \\b \\f \\v \\e \\s \\0 \\xHH\\ \\NNN\\` and a backslash-newline continuation; a raw
  line break ends them (so an unclosed quote is reported on its own line).
- Look-alike characters pasted from a word processor (curly quotes, dashes,
  the Greek question mark and ano teleia) are reported, not normalised.
  Unicode spaces (e.g. no-break space) are layout.
- `steps is N - 1` (an atom left of `is`) is an error naming the variable meant.
- Errors: one per clause; after an error, parsing resumes at the next clause
  (at the period, or where a missing period was detected); at most
  `MAX_ERRORS` are reported in one `StepError`.

The tokenizer is ours (Prolog's lexical rules look at the previous token).
lark builds the LALR(1) table from grammar.lark once (kept in the user's
cache, step2vrml/cache.py, keyed by the grammar's bytes); a small
driver loop here runs it and calls `_Builder` at each reduction, building the
AST while parsing. (lark's own driver costs about 2 microseconds per parser
action, mostly dict lookups keyed by its Token objects; ours runs 10,000
top-level actions about three times faster.) Parsing is re-entrant: each call
has its own builder.
"""

from __future__ import annotations

import math
import re
from bisect import bisect_left, bisect_right
from functools import lru_cache
from pathlib import Path

from .. import cache
from ..diagnostics import SOURCES, Diagnostic, Span, StepError
from . import lexhints
from .lexhints import LOOKALIKES, SYMBOL_OPS, TERM_END, WORD_OPS
from .syntax import NIL, NOT_XML, Atom, Number, Program, Sentence, String, Struct, Term, Var, deepest, make_list

MAX_ERRORS = 10
# Terms nest at most this deep (a list's items count, its length does not): every
# walk over a term may then recurse in Python; real scripts nest under 40.
MAX_TERM_DEPTH = 200

GRAMMAR = Path(__file__).with_name("grammar.lark")
PUNCT = {"(": "LPAR", ")": "RPAR", "[": "LBRACK", "]": "RBRACK", ",": "COMMA", "|": "BAR",
         "!": "CUT", ";": "SEMI"}

# the line breaks str.splitlines() knows, so our line numbers match the quoted source line
_LINE_BREAK = re.compile(r"\r\n|[\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029]")
_RULES = [
    ("ws", r"[\s\ufeff]+"),  # a byte-order mark is an encoding artefact: layout
    ("comment", r"%[^\r\n]*"),
    ("block", r"/\*[\s\S]*?\*/"),
    ("open_block", r"/\*"),
    ("end", r"\.(?=\s|%|\Z)"),
    ("number", r"(?>0x[0-9a-fA-F]+|0o[0-7]+|0b[01]+|\d+(?:\.\d+)?(?:[eE][+-]?\d+)?)(?!\w)"),
    ("bad_number", r"\d\w*(?:\.\d\w*)?"),
    ("name", r"[^\W\d](?:\w|[\u0300-\u036f])*"),
    ("quoted", r"'(?:[^'\\\r\n]|''|\\(?:x[0-9a-fA-F]+\\?|[0-7]+\\?|\r\n|[\s\S]))*'"),
    ("open_quoted", r"'[^\r\n]*"),
    ("string", r'"(?:[^"\\\r\n]|""|\\(?:x[0-9a-fA-F]+\\?|[0-7]+\\?|\r\n|[\s\S]))*"'),
    ("open_string", r'"[^\r\n]*'),
    ("punct", r"[()\[\],|!;]"),
    ("symbol", r"[-+*/\\^<>=~:.?@#&$]+"),
    ("lookalike", "[" + "".join(LOOKALIKES) + "]"),
    ("other", r"[\s\S]"),
]
_MASTER = re.compile("|".join(f"(?P<{name}>{rx})" for name, rx in _RULES))
_LAYOUT = frozenset({"ws", "comment", "block"})
_ESCAPE_RX = {q: re.compile(r"\\(x[0-9a-fA-F]+\\?|[0-7]+\\?|\r\n|[\s\S])|" + q + q) for q in "'\""}


def _number_value(text: str) -> int | float:
    body = text.lstrip("+-")
    if body[:2] in ("0x", "0o", "0b"):
        return int(text, 0)
    if "." in body or "e" in body or "E" in body:
        return float(text)
    return int(text)


def _ends_clause(text: str, pos: int) -> bool:
    return pos >= len(text) or text[pos].isspace() or text[pos] == "%"


class Tok:
    """One token: `type` is a terminal of grammar.lark (or ERROR); `value` is its text
    (unescaped for quoted atoms and strings); `start_pos`/`end_pos` are offsets
    [start, end) into the source; line/column (1-based) are its first character,
    end_line/end_column its last character (inclusive, as in `Span`)."""

    __slots__ = ("type", "value", "start_pos", "end_pos",
                 "line", "column", "end_line", "end_column")

    def __init__(self, type_, value, start_pos, end_pos, line, column, end_line, end_column):
        self.type, self.value = type_, value
        self.start_pos, self.end_pos = start_pos, end_pos
        self.line, self.column, self.end_line, self.end_column = line, column, end_line, end_column

    def __repr__(self) -> str:
        return f"Tok({self.type}, {self.value!r}, {self.line}:{self.column})"


class _Tokenizer:
    """Source text -> `Tok`s, and the lexical errors by token index."""

    def __init__(self, text: str, filename: str):
        self.text, self.filename = text, filename
        self.line_starts = [0] + [m.end() for m in _LINE_BREAK.finditer(text)]
        self.line, self.line_start, self.next_line = 0, 0, 0  # the line of the last token
        self.tokens: list[Tok] = []
        self.errors: dict[int, Diagnostic] = {}
        self.sign: int | None = None  # offset of a '-'/'+' glued to the number that follows
        self.handlers = {name: getattr(self, "_" + name)
                         for name, _ in _RULES if name not in _LAYOUT}

    def run(self) -> "_Tokenizer":
        handlers = self.handlers
        for m in _MASTER.finditer(self.text):
            kind = m.lastgroup
            if kind not in _LAYOUT:
                handlers[kind](m.group(), m.start(), m.end())
                if kind == "open_block":
                    break
        return self

    def _pos(self, offset: int) -> tuple[int, int]:
        line = bisect_right(self.line_starts, offset)
        return line, offset - self.line_starts[line - 1] + 1

    def _emit(self, type_: str, value: str, start: int, end: int) -> None:
        if start >= self.next_line:  # tokens come in order: look the line up only when it changes
            self.line = line = bisect_right(self.line_starts, start)
            self.line_start = self.line_starts[line - 1]
            starts = self.line_starts
            self.next_line = starts[line] if line < len(starts) else len(self.text) + 1
        line, col = self.line, start - self.line_start + 1
        if end - 1 < self.next_line:
            end_line, end_col = line, end - self.line_start
        else:
            end_line, end_col = self._pos(end - 1)
        self.tokens.append(Tok(type_, value, start, end, line, col, end_line, end_col))

    def _error(self, message: str, start: int, end: int, hint: str | None = None) -> None:
        self._emit("ERROR", self.text[start:end], start, end)
        tok = self.tokens[-1]
        span = Span(self.filename, tok.line, tok.column, tok.end_line, tok.end_column)
        self.errors[len(self.tokens) - 1] = Diagnostic("error", message, span, hint)

    def _prefix_position(self) -> bool:
        """Whether a term starts here (not after a complete term): decides `-1`, `-(`, `is`."""
        return not self.tokens or self.tokens[-1].type not in TERM_END

    def _take_sign(self, start: int) -> int:
        sign, self.sign = self.sign, None
        return sign if sign is not None and sign == start - 1 else start

    def _end(self, text: str, start: int, end: int) -> None:
        self._emit("END", text, start, end)

    def _number(self, text: str, start: int, end: int) -> None:
        start = self._take_sign(start)
        text = self.text[start:end]
        try:  # integers are exact (arith.MAX_INT_BITS bounds what they become); floats must be finite
            value = _number_value(text) if len(text) <= 400 else None
            ok = value is not None and not (type(value) is float and math.isinf(value))
        except (ValueError, OverflowError):
            ok = False
        if ok:
            self._emit("NUMBER", text, start, end)
        else:
            self._error(f"number out of range: {text[:40]}", start, end)

    def _bad_number(self, text: str, start: int, end: int) -> None:
        start = self._take_sign(start)
        self._error(f"malformed number '{self.text[start:end]}'", start, end,
                    "a number cannot run into letters; put an operator between them (2*X)")

    def _name(self, name: str, start: int, end: int) -> None:
        first = name[0]
        if first == "_" or first.isupper():
            self._emit("VAR", name, start, end)
        elif name in WORD_OPS and not self._prefix_position():
            self._emit(WORD_OPS[name], name, start, end)
        else:
            self._emit("FUNCTOR" if self.text[end:end + 1] == "(" else "ATOM", name, start, end)

    def _unquote(self, text: str, start: int, what: str) -> str | None:
        quote = text[0]
        problem: list[re.Match] = []

        def one(m: re.Match) -> str:
            if m.group(1) is None:  # a doubled quote
                return quote
            value = lexhints.escape_value(m.group(1))
            if value is None and not problem:
                problem.append(m)
            return value or ""

        value = _ESCAPE_RX[quote].sub(one, text[1:-1])
        if problem:
            m = problem[0]
            self._error(f"unknown escape '{m.group()[:8]}' in {what}: "
                        "write '\\\\' for a backslash", start + 1 + m.start(), start + 1 + m.end())
            return None
        return value

    def _control(self, value: str, text: str, start: int, end: int, what: str) -> bool:
        """Report a character XML cannot hold (C0 controls but tab and line breaks): such text
        could never be written to an .x3d or .html file, so it is refused where it is written."""
        bad = NOT_XML.search(value)
        if bad is None:
            return False
        self._error(f"{what} holds the control character U+{ord(bad.group()):04X}, which X3D (XML) cannot hold",
                    start, end, "remove it, or write a visible character")
        return True

    def _quoted(self, text: str, start: int, end: int) -> None:
        value = self._unquote(text, start, "a quoted atom")
        if value is not None and not self._control(value, text, start, end, "a quoted atom"):
            self._emit("FUNCTOR" if self.text[end:end + 1] == "(" else "ATOM", value, start, end)

    def _string(self, text: str, start: int, end: int) -> None:
        value = self._unquote(text, start, "a string")
        if value is not None and not self._control(value, text, start, end, "a string"):
            self._emit("STRING", value, start, end)

    def _open_quoted(self, text: str, start: int, end: int) -> None:
        self._error("unterminated quoted atom: this ' is never closed on its line",
                    start, start + 1,
                    "close it with ' on the same line (write '' for a quote inside it)")

    def _open_string(self, text: str, start: int, end: int) -> None:
        self._error('unterminated string: this " is never closed on its line', start, start + 1,
                    'close it with " on the same line')

    def _open_block(self, text: str, start: int, end: int) -> None:
        self._error("unterminated block comment: this '/*' has no closing '*/'", start, end)

    def _punct(self, text: str, start: int, end: int) -> None:
        self._emit(PUNCT[text], text, start, end)

    def _symbol(self, run: str, start: int, end: int) -> None:
        if len(run) > 1 and run[-1] == "." and run not in SYMBOL_OPS and _ends_clause(self.text, end):
            self._symbol(run[:-1], start, end - 1)
            self._emit("END", ".", end - 1, end)
            return
        pieces = lexhints.split_symbols(run)
        if pieces is None:
            message, hint = lexhints.unknown_operator_message(run)
            self._error(message, start, end, hint)
            return
        for piece in pieces:
            self._operator(piece, start, start + len(piece))
            start += len(piece)

    def _operator(self, op: str, start: int, end: int) -> None:
        if self._prefix_position():
            following = self.text[end:end + 1]
            if following == "(":
                self._emit("FUNCTOR", op, start, end)
                return
            if op in ("-", "+") and following.isdecimal():
                self.sign = start
                return
        self._emit(SYMBOL_OPS[op], op, start, end)

    def _lookalike(self, ch: str, start: int, end: int) -> None:
        self._error(lexhints.lookalike_message(ch), start, end)

    def _other(self, ch: str, start: int, end: int) -> None:
        self._error(f"unexpected character {lexhints.char_name(ch)}", start, end)


def _pass(builder, c):
    return c[0]


class _Builder:
    """Grammar rules -> syntax terms with spans; the driver calls one method per reduction."""

    def __init__(self, filename: str, diagnostics: list[Diagnostic]):
        self.filename = filename
        self.diagnostics = diagnostics  # shared with the caller: `is` slips go here
        self.anonymous = 0

    def _span(self, first, last) -> Span:
        return Span(self.filename, first.line, first.column, last.end_line, last.end_column)

    def atom(self, c):
        return Atom(c[0].value, self._span(c[0], c[0]))

    def var(self, c):
        tok = c[0]
        name = tok.value
        if name == "_":
            self.anonymous += 1
            name = f"_G{self.anonymous}"
        return Var(name, self._span(tok, tok))

    def number(self, c):
        return Number(_number_value(c[0].value), self._span(c[0], c[0]))

    def string(self, c):
        return String(c[0].value, self._span(c[0], c[0]))

    def compound(self, c):
        return Struct(c[0].value, tuple(c[2]), self._span(c[0], c[3]))

    def first_arg(self, c):
        return [c[0]]

    def next_arg(self, c):
        c[0].append(c[2])
        return c[0]

    def nil(self, c):
        return Atom("[]", self._span(c[0], c[1]))

    def proper_list(self, c):
        return make_list(c[1], NIL, self._span(c[0], c[2]))

    def partial_list(self, c):
        return make_list(c[1], c[3], self._span(c[0], c[4]))

    def paren(self, c):
        return c[1]

    def infix(self, c):
        left, op, right = c
        if op.value == "is" and type(left) is Atom and left.name[:1].isalpha():
            self._misused_atom(left)
        return Struct(op.value, (left, right), self._span(left.span, right.span))

    def prefix(self, c):
        op, arg = c
        return Struct(op.value, (arg,), self._span(op, arg.span))

    def sentence(self, c):
        term, end = c
        return Sentence(term, self._span(term.span, end))

    term = _pass

    def _misused_atom(self, atom: Atom) -> None:
        name = atom.name
        wanted = name[0].upper() + name[1:]
        self.diagnostics.append(Diagnostic(
            "error", f"'{name}' is an atom, not a variable: variables start with an "
            f"upper-case letter ({wanted})", atom.span))


class _Refused(Exception):
    """The LALR table has no action for tokens[index] (index == stop: the end of input)."""

    def __init__(self, index: int):
        self.index = index


class _Driver:
    """lark's LALR(1) table for grammar.lark, run over a slice of our tokens."""

    def __init__(self, start_states: dict, end_states: dict, states: dict) -> None:
        self.start_states, self.end_states, self.states = start_states, end_states, states

    @classmethod
    def tables(cls, grammar: str) -> tuple[dict, dict, dict]:
        """(start states, end states, states) of the grammar; lark computes them, we run them."""
        from lark import Lark  # noqa: PLC0415 - only when the table is not in the cache
        from lark.parsers.lalr_analysis import Shift  # noqa: PLC0415

        lark = Lark(grammar, parser="lalr", lexer="basic", start=["sentence", "term"])
        table = lark.parser.parser._parse_table
        # an action is an int (shift to that state) or (size, nonterminal, builder method or
        # None to pass the one child through) to reduce
        states = {state: {str(sym): arg if act is Shift else cls._reduction(arg)
                          for sym, (act, arg) in row.items()}
                  for state, row in table.states.items()}
        return dict(table.start_states), dict(table.end_states), states

    @staticmethod
    def _reduction(rule) -> tuple[int, str, object]:
        name = rule.alias or rule.origin.name
        method = getattr(_Builder, str(name), None)
        if method is None and rule.options.expand1 and len(rule.expansion) == 1:
            return 1, str(rule.origin.name), None
        if method is None or not rule.expansion:
            raise TypeError(f"grammar.lark rule {rule} has no _Builder method")
        return len(rule.expansion), str(rule.origin.name), method

    def run(self, tokens: list[Tok], i: int, stop: int, start: str, builder: _Builder):
        states, stack, values = self.states, [self.start_states[start]], []
        end_state = self.end_states[start]
        for k in range(i, stop + 1):
            ttype = tokens[k].type if k < stop else "$END"
            while True:
                act = states[stack[-1]].get(ttype)
                if act is None:
                    raise _Refused(k)
                if act.__class__ is int:
                    stack.append(act)
                    values.append(tokens[k])
                    break
                size, origin, method = act
                if method is None:  # a `?` layer passing its one child through: most reductions
                    stack[-1] = states[stack[-2]][origin]
                else:
                    args = values[-size:]
                    del values[-size:]
                    del stack[-size:]
                    values.append(method(builder, args))
                    stack.append(states[stack[-1]][origin])
                if k == stop and stack[-1] == end_state:
                    return values[-1]
        raise _Refused(stop)


@lru_cache(maxsize=None)
def _driver() -> _Driver:
    """The driver, its table read from the user's cache (cache.py) when it is there."""
    grammar = GRAMMAR.read_bytes()
    return _Driver(*cache.cached("step-grammar", [grammar], lambda: _Driver.tables(grammar.decode("utf-8"))))


def _tokenize(text: str, filename: str) -> _Tokenizer:
    SOURCES.add(filename, text)
    return _Tokenizer(text, filename).run()


def _sentences(lexed: _Tokenizer, builder: _Builder) -> tuple[list[Sentence], bool]:
    """Parse clause by clause; after an error, resume where `lexhints.explain` says.
    Returns the sentences and whether it stopped early (MAX_ERRORS reached)."""
    tokens, driver, diagnostics = lexed.tokens, _driver(), builder.diagnostics
    ends = [k for k, t in enumerate(tokens) if t.type == "END"]
    errors = sorted(lexed.errors)
    sentences: list[Sentence] = []
    i = 0
    while i < len(tokens) and len(diagnostics) < MAX_ERRORS:
        e = bisect_left(ends, i)
        stop = ends[e] + 1 if e < len(ends) else len(tokens)
        bad = bisect_left(errors, i)
        if bad < len(errors) and errors[bad] < stop:
            diagnostics.append(lexed.errors[errors[bad]])
            i = stop
            continue
        try:
            sentence = driver.run(tokens, i, stop, "sentence", builder)
            i = stop
            too_deep = _too_deep(sentence.term, lexed.filename)
            if too_deep is not None:
                diagnostics.append(too_deep)
            else:
                sentences.append(sentence)
        except _Refused as refused:
            diag, i = lexhints.explain(tokens, i, stop, refused.index, lexed.filename)
            diagnostics.append(diag)
    return sentences, i < len(tokens)


def parse(text: str, filename: str = "<string>") -> Program:
    """A `.step` file's text -> Program; raises StepError listing up to MAX_ERRORS syntax errors."""
    lexed = _tokenize(text, filename)
    builder = _Builder(filename, [])
    sentences, stopped = _sentences(lexed, builder)
    diagnostics = builder.diagnostics[:MAX_ERRORS]
    if diagnostics:
        if stopped or len(builder.diagnostics) > MAX_ERRORS:
            diagnostics.append(Diagnostic("note", f"stopped after {MAX_ERRORS} errors"))
        raise StepError(diagnostics)
    return Program(sentences, filename, text)


def parse_term(text: str, filename: str = "<string>") -> Term:
    """One term (a trailing '.' is optional) -> Term; raises StepError on the first error."""
    lexed = _tokenize(text, filename)
    tokens = lexed.tokens
    if lexed.errors:
        raise StepError(lexed.errors[min(lexed.errors)])
    for k, tok in enumerate(tokens[:-1]):
        if tok.type == "END":
            span = lexhints.token_span(tokens[k + 1], filename)
            raise StepError(Diagnostic(
                "error", "expected a single term: remove what follows the '.'", span))
    builder = _Builder(filename, [])
    try:
        term = _driver().run(tokens, 0, len(tokens), "term", builder)
    except _Refused as refused:
        raise StepError(lexhints.explain(tokens, 0, len(tokens), refused.index, filename)[0])
    if builder.diagnostics:
        raise StepError(builder.diagnostics[0])
    too_deep = _too_deep(term, filename)
    if too_deep is not None:
        raise StepError(too_deep)
    return term


def _too_deep(term: Term, filename: str) -> Diagnostic | None:
    inner = deepest(term, MAX_TERM_DEPTH)
    if inner is None:
        return None
    return Diagnostic("error", f"term nested more than {MAX_TERM_DEPTH} levels deep",
                      inner.span or term.span or Span(filename, 1, 1),
                      hint="write it with fewer nested parentheses (a list may be as long as you like)")
