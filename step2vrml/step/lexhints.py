"""Tokens around a STEP syntax error in, a friendly `Diagnostic` and where to resume parsing out.

The parser (`parser.py`) hands over the token list of the clause being parsed
and the index of the token the LALR parser refused; this module works out which
common slip it is (missing '.', missing ',', an unbalanced bracket, a space
before '(', an operator with nothing after it, a priority clash) and says what
to do. It also holds the lexical tables and messages: escapes, look-alike
characters pasted from a word processor, and unknown operators. No lark here: tokens are only read by
their `type`, `value` and position attributes.
"""

from __future__ import annotations

from ..diagnostics import Diagnostic, Span, did_you_mean

# token types, as declared in grammar.lark
TERM_END = frozenset({"ATOM", "VAR", "NUMBER", "STRING", "CUT", "RPAR", "RBRACK"})
TERM_START = frozenset({"ATOM", "VAR", "NUMBER", "STRING", "CUT", "FUNCTOR", "LPAR", "LBRACK",
                        "NOT"})
INFIX = frozenset({"NECK", "SEMI", "ARROW", "COMMA", "CMP", "ADD", "MINUS", "MUL", "POW", "CARET",
                   "BAR"})
OPERATORS = INFIX | {"NOT"}
OPEN = {"LPAR": "(", "LBRACK": "["}
CLOSE = {"RPAR": ")", "RBRACK": "]"}
CLOSER = {"(": ")", "[": "]"}

# symbol-character operators -> token type (grammar.lark gives each type its ISO priority and kind)
SYMBOL_OPS = {
    ":-": "NECK", "->": "ARROW", "\\+": "NOT",
    "=": "CMP", "\\=": "CMP", "=:=": "CMP", "=\\=": "CMP", "<": "CMP", ">": "CMP",
    "=<": "CMP", ">=": "CMP", "==": "CMP", "\\==": "CMP", "=..": "CMP",
    "@<": "CMP", "@>": "CMP", "@=<": "CMP", "@>=": "CMP",
    "+": "ADD", "-": "MINUS", "/\\": "ADD", "\\/": "ADD",
    "*": "MUL", "/": "MUL", "//": "MUL", "<<": "MUL", ">>": "MUL", "**": "POW", "^": "CARET",
}
# word operators -> token type; they are operators only after a term (`foo(is)` is an atom)
WORD_OPS = {"is": "CMP", "mod": "MUL", "rem": "MUL", "xor": "ADD"}
PRIORITY = {"NECK": 1200, "SEMI": 1100, "ARROW": 1050, "COMMA": 1000, "NOT": 900,
            "CMP": 700, "ADD": 500, "MINUS": 500, "MUL": 400, "POW": 200, "CARET": 200}

# operators people write from other languages -> the Prolog spelling
OPERATOR_SLIPS = {"<=": "=<", "=>": ">=", "!=": "\\=", "<>": "\\=", "&&": ",", "||": ";",
                  ":=": "=", "=!=": "=\\=", "@<=": "@=<", "@=>": "@>="}

# characters a word processor substitutes for ASCII punctuation, and invisible ones pasted
# from web pages -> (what it is, what to do)
LOOKALIKES = {
    "\u2018": ("curly quote \u2018", "use a straight quote '"),
    "\u2019": ("curly quote \u2019", "use a straight quote '"),
    "\u201a": ("low curly quote \u201a", "use a straight quote '"),
    "\u201b": ("curly quote \u201b", "use a straight quote '"),
    "\u201c": ("curly quote \u201c", 'use a straight quote "'),
    "\u201d": ("curly quote \u201d", 'use a straight quote "'),
    "\u201e": ("low curly quote \u201e", 'use a straight quote "'),
    "\u201f": ("curly quote \u201f", 'use a straight quote "'),
    "\u2032": ("prime \u2032", "use a straight quote '"),
    "\u00b4": ("acute accent \u00b4", "use a straight quote '"),
    "\u2013": ("en dash \u2013 (U+2013)", "use a plain minus -"),
    "\u2014": ("em dash \u2014 (U+2014)", "use a plain minus -"),
    "\u2212": ("minus sign \u2212 (U+2212)", "use a plain minus -"),
    "\u037e": ("Greek question mark \u037e (U+037E)", "use a plain semicolon ;"),
    "\u0387": ("Greek ano teleia \u0387 (U+0387)", "use a plain '.' or ','"),
    "\u00b7": ("middle dot \u00b7 (U+00B7)", "use a plain '.' or ','"),
    "\u2026": ("ellipsis \u2026 (U+2026)", "remove it or type three dots"),
    "\u200b": ("invisible zero-width space (U+200B)", "delete it"),
    "\u200c": ("invisible zero-width non-joiner (U+200C)", "delete it"),
    "\u200d": ("invisible zero-width joiner (U+200D)", "delete it"),
    "\u2060": ("invisible word joiner (U+2060)", "delete it"),
}


ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v",
           "e": "\x1b", "s": " ", "\\": "\\", "'": "'", '"': '"', "`": "`"}


def escape_value(esc: str) -> str | None:
    """The text of the escape `\\<esc>` in a quoted atom or string; None when it is no escape."""
    if esc in ("\n", "\r\n", "\r"):  # a backslash at the end of a line continues it
        return ""
    if len(esc) > 1 and esc[0] == "x":
        code = int(esc[1:].rstrip("\\"), 16)
    elif esc[0] in "01234567":
        code = int(esc.rstrip("\\"), 8)
    else:
        return ESCAPES.get(esc)
    if code > 0x10FFFF or 0xD800 <= code <= 0xDFFF:  # no such character, or a lone surrogate
        return None
    return chr(code)


def lookalike_message(ch: str) -> str:
    what, fix = LOOKALIKES[ch]
    return f"{what} in the source: {fix}"


def char_name(ch: str) -> str:
    return f"'{ch}'" if ch.isprintable() else f"U+{ord(ch):04X}"


def split_symbols(run: str) -> list[str] | None:
    """A run of symbol characters as operators: itself, or an operator glued to a
    prefix '-', '+' or '\\+' (`X=-1`, `A*-B`); None when it is no operator."""
    if run in SYMBOL_OPS:
        return [run]
    for cut in range(len(run) - 1, 0, -1):
        head, tail = run[:cut], run[cut:]
        if head in SYMBOL_OPS and tail in ("-", "+", "\\+"):
            return [head, tail]
    return None


def unknown_operator_message(run: str) -> tuple[str, str | None]:
    if run == ".":
        return "'.' ends a clause and must be followed by a space or a new line", None
    if run in OPERATOR_SLIPS:
        return f"unknown operator '{run}'; did you mean '{OPERATOR_SLIPS[run]}'?", None
    hint = "STEP's operators are " + " ".join(sorted(SYMBOL_OPS)) + " " + " ".join(WORD_OPS)
    return f"unknown operator '{run}'" + did_you_mean(run, SYMBOL_OPS), hint


def token_span(tok, filename: str) -> Span:
    return Span(filename, tok.line, tok.column, tok.end_line, tok.end_column)


def describe(tok) -> str:
    if tok is None:
        return "the end of the file"
    if tok.type == "STRING":
        return "a string"
    if tok.type == "VAR":
        return f"the variable '{tok.value}'"
    if tok.type == "NUMBER":
        return f"the number {tok.value}"
    return f"'{tok.value}'"


class _Context:
    """The clause's tokens up to the refused one: open brackets and what came before."""

    def __init__(self, tokens, start: int, stop: int, index: int, filename: str):
        self.tokens, self.start, self.stop, self.index = tokens, start, stop, index
        self.filename = filename
        self.tok = tokens[index] if index < stop else None
        self.prev = tokens[index - 1] if index > start else None
        # each open bracket: [token, functor name or None, seen '|' in this list]
        self.stack: list[list] = []
        self.rule = None  # the ':-' at depth 0 before the refused token, if any
        self.comma_at_eol = None  # the last ',' at depth 0 that ends a line
        for k in range(start, index):
            self._track(tokens[k], tokens[k - 1] if k > start else None)

    def _track(self, t, before) -> None:
        if before is not None and before.type == "COMMA" and not self.stack \
                and t.line > before.line:
            self.comma_at_eol = before
        if t.type in OPEN:
            functor = before.value if before is not None and before.type == "FUNCTOR" else None
            self.stack.append([t, functor, False])
        elif t.type in CLOSE and self.stack:
            self.stack.pop()
        elif t.type == "BAR" and self.stack:
            self.stack[-1][2] = True
        elif t.type == "NECK" and not self.stack and self.rule is None:
            self.rule = t

    def neck_after(self) -> bool:
        """A ':-' at the same depth later in this clause: the refused token starts a rule."""
        depth = 0
        for k in range(self.index, self.stop):
            t = self.tokens[k]
            depth += (t.type in OPEN) - (t.type in CLOSE)
            if depth < 0:
                return False
            if depth == 0 and t.type == "NECK":
                return True
        return False

    def diag(self, message: str, tok, hint: str | None = None) -> Diagnostic:
        return Diagnostic("error", message, token_span(tok, self.filename), hint)

    def after(self, message: str, tok, hint: str | None = None) -> Diagnostic:
        """A diagnostic with the caret just after `tok` (where something is missing)."""
        col = tok.end_column + 1
        span = Span(self.filename, tok.end_line, col, tok.end_line, col)
        return Diagnostic("error", message, span, hint)


def explain(tokens, start: int, stop: int, index: int, filename: str) -> tuple[Diagnostic, int]:
    """Why tokens[index] (or the end, when index == stop) cannot continue the clause
    tokens[start:stop]; returns the diagnostic and the index to resume parsing at."""
    ctx = _Context(tokens, start, stop, index, filename)
    tok = ctx.tok
    if tok is None or tok.type == "END":
        return _at_end(ctx), stop
    if tok.type in CLOSE:
        return _at_close(ctx), stop
    if tok.type in TERM_START and ctx.prev is not None and ctx.prev.type in TERM_END:
        return _two_terms(ctx)
    if tok.type in INFIX:
        return _at_operator(ctx), stop
    if tok.type == "NOT" and ctx.prev is not None and ctx.prev.type in OPERATORS:
        return ctx.diag(f"'\\+' (priority 900) cannot follow '{ctx.prev.value}' here: put "
                        f"parentheses around the '\\+' term", tok), stop
    return ctx.diag(f"unexpected {describe(tok)}", tok), stop


def _at_end(ctx: _Context) -> Diagnostic:
    prev = ctx.prev
    if prev is not None and prev.type in OPERATORS:
        return ctx.diag(f"missing term after '{prev.value}'", prev)
    if ctx.stack:
        opener = ctx.stack[-1][0]
        return ctx.diag(f"'{OPEN[opener.type]}' opened here is never closed", opener,
                        f"close it with '{CLOSER[OPEN[opener.type]]}' before the end of the clause")
    if prev is None:
        if ctx.tok is None:
            return Diagnostic("error", "expected a term, found nothing", Span(ctx.filename, 1, 1))
        return ctx.diag("unexpected '.': there is no clause before it", ctx.tok)
    if ctx.tok is None:
        return ctx.after("missing '.' at the end of this clause", prev)
    return ctx.diag("unexpected '.' after the end of the term", ctx.tok)


def _at_close(ctx: _Context) -> Diagnostic:
    tok, prev = ctx.tok, ctx.prev
    closing = CLOSE[tok.type]
    opening = "(" if closing == ")" else "["
    if not ctx.stack:
        return ctx.diag(f"stray '{closing}': no '{opening}' is open here", tok,
                        f"remove this '{closing}' or add the missing '{opening}' before it")
    opener, functor, _ = ctx.stack[-1]
    have = OPEN[opener.type]
    if have != opening:
        return ctx.diag(
            f"unbalanced '{closing}': the innermost open bracket is the '{have}' at "
            f"line {opener.line}, column {opener.column}", tok,
            f"remove this '{closing}' if it is one too many, or close the '{have}' with "
            f"'{CLOSER[have]}' first")
    if prev is opener:
        if functor is not None:
            return ctx.diag(f"empty argument list: write '{functor}' without '()'", opener)
        return ctx.diag("empty parentheses '()': put a term inside or remove them", opener)
    if prev is not None and prev.type in OPERATORS:
        return ctx.diag(f"missing term after '{prev.value}'", prev)
    return ctx.diag(f"unexpected {describe(tok)}", tok)


def _two_terms(ctx: _Context) -> tuple[Diagnostic, int]:
    """Two terms in a row: a missing ',' or '.', or a misspelt call `f (X)` / `F(X)`."""
    tok, prev = ctx.tok, ctx.prev
    glued = prev.end_pos == tok.start_pos
    if tok.type == "LPAR" and prev.type == "ATOM" and not glued:
        return ctx.diag(f"no space allowed between '{prev.value}' and '(': write "
                        f"'{prev.value}(...)'", tok), ctx.stop
    if tok.type == "LPAR" and prev.type == "VAR" and glued:
        lower = prev.value[0].lower() + prev.value[1:]
        return ctx.diag(f"'{prev.value}' starts with an upper-case letter, so it is a variable "
                        f"and cannot take arguments: write '{lower}(...)'", prev), ctx.stop
    if not ctx.stack:
        if _clause_ended(ctx):
            return ctx.after("missing '.' at the end of this clause", prev), ctx.index
        if tok.line > prev.end_line:  # the ',' belongs at the end of the line before
            return ctx.after("expected ',' between actions", prev), ctx.stop
        return ctx.diag("expected ',' between actions", tok), ctx.stop
    opener, functor, _ = ctx.stack[-1]
    if opener.type == "LBRACK":
        return ctx.diag("expected ',' between list items", tok), ctx.stop
    if functor is not None:
        return ctx.diag(f"expected ',' between the arguments of '{functor}'", tok), ctx.stop
    return ctx.diag("expected ',' or an operator between these terms", tok), ctx.stop


def _clause_ended(ctx: _Context) -> bool:
    """Whether the term on a new line starts the next clause (so a '.' is missing),
    rather than continuing a comma-separated group (so a ',' is missing)."""
    tok, prev = ctx.tok, ctx.prev
    if tok.line <= prev.end_line:
        return False
    if tok.line - prev.end_line >= 2 or ctx.neck_after():
        return True
    return ctx.rule is not None and tok.column <= ctx.tokens[ctx.start].column


def _at_operator(ctx: _Context) -> Diagnostic:
    tok, prev = ctx.tok, ctx.prev
    top = ctx.stack[-1] if ctx.stack else None
    if tok.type == "BAR":
        if top is not None and top[0].type == "LBRACK" and top[2]:
            return ctx.diag("only one term may follow '|' in a list: [Head | Tail]", tok)
        return ctx.diag("'|' is only allowed in a list, as in [Head | Tail]", tok)
    if prev is None or prev.type in OPEN or prev.type in OPERATORS:
        if prev is not None and prev.type in OPERATORS:
            return ctx.diag(f"missing term between '{prev.value}' and '{tok.value}'", tok)
        return ctx.diag(f"expected a term before '{tok.value}'", tok)
    if tok.type == "COMMA" and top is not None and top[2]:
        return ctx.diag("only one term may follow '|' in a list: [Head | Tail]", tok)
    if top is not None and (top[0].type == "LBRACK" or top[1] is not None):
        if PRIORITY[tok.type] >= 1000:
            example = f"{top[1]}((A {tok.value} B))" if top[1] else f"[(A {tok.value} B)]"
            return ctx.diag(
                f"'{tok.value}' (priority {PRIORITY[tok.type]}) cannot stand in an argument or "
                f"list item (priority 999): put parentheses around its term, as in {example}", tok)
    if tok.type == "NECK" and ctx.rule is not None:
        hint = None
        if ctx.comma_at_eol is not None:
            comma = ctx.comma_at_eol
            hint = f"should the ',' at line {comma.line}, column {comma.column} be a '.'?"
        elif tok.line > ctx.rule.line:
            hint = "is a '.' missing at the end of the clause before?"
        return ctx.diag("a clause can have only one ':-'", tok, hint)
    return ctx.diag(f"operator priority clash at '{tok.value}': add parentheses to say "
                    f"which operator applies first", tok)
