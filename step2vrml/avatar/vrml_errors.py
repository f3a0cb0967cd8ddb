"""A lark syntax error on VRML97 / ClassicVRML text in, a `StepError` saying what was found, what was expected and which bracket is open out.

vrml_reader.py calls `syntax_error` when its LALR parse fails. lark names
terminals (`RBRACE`, `NUMRUN`, ...) and lists every one it could take; the
message here says them in words, groups them ("a field value"), and names the
node, list or PROTO whose bracket is still open, with where it was opened.
"""

from __future__ import annotations

import re

from lark import Lark, Token
from lark.exceptions import UnexpectedCharacters, UnexpectedInput

from ..diagnostics import Span, StepError, fail

_TERMINAL_WORDS = {
    "ID": "a name", "NUMRUN": "a number", "STRING": "a string", "$END": "the end of the file",
}
_ACCESS = {"EVENTIN", "EVENTOUT", "INPUTONLY", "OUTPUTONLY",
           "FIELD", "EXPOSEDFIELD", "INITIALIZEONLY", "INPUTOUTPUT"}
# groups of terminals lark lists one by one, said in a word: (terminals, words)
_GROUPS = [
    ({"NUMRUN", "STRING", "LSQB", "ID"}, "a field value"),
    ({"ID", "DEF", "USE", "PROTO", "EXTERNPROTO", "ROUTE"}, "a node or statement"),
    ({"ID", "PROTO", "EXTERNPROTO", "ROUTE"} | _ACCESS, "a field name"),
    (_ACCESS, "an interface declaration"),
    ({"NUMRUN", "STRING"}, "a value"),
]
_QUIET = {"TRUE", "FALSE", "NULL", "IS", "DEF", "USE"}  # implied by the group words
_X3D_ONLY = {"PROFILE", "COMPONENT", "UNIT", "META", "IMPORT", "EXPORT"}
_CLOSER = {"{": ("RBRACE", "}"), "[": ("RSQB", "]")}
# strings, comments, brackets and words, enough to know which brackets are open at an error
_SCAN = re.compile(r'"(?:[^"\\]|\\.)*"|#[^\n]*|[{}\[\]]|[^\s"#,\[\]{}]+', re.S)


def syntax_error(exc: UnexpectedInput, text: str, filename: str, encoding: str, parser: Lark) -> StepError:
    """A compiler-style message for lark's error: what was found, what was expected, what is open.

    `encoding` ("vrml97" or "x3dv") hides the X3D-only statements from VRML97's list; `parser` is
    the reader's Lark instance, asked for the literal text of the terminals it names.
    """
    hidden = _X3D_ONLY if encoding == "vrml97" else set()
    if isinstance(exc, UnexpectedCharacters):
        span = Span(filename, exc.line, exc.column)
        char = text[exc.pos_in_stream]
        if char == '"':
            return fail("unterminated string: no closing '\"' before the end of the file", span)
        found, expected, upto = f"character {char!r}", set(exc.allowed), exc.pos_in_stream
    elif exc.token.type == "$END":
        end = len(text.rstrip())
        line = text.count("\n", 0, end) + 1
        span = Span(filename, line, end - (text.rfind("\n", 0, end) + 1) + 1)
        found, expected, upto = "end of file (is it truncated?)", _accepts(exc), len(text)
    else:
        token = exc.token
        span = Span(filename, token.line, token.column, token.end_line, token.end_column - 1)
        found, expected, upto = _describe_token(token), _accepts(exc), token.start_pos
    opener = _innermost_open(text, upto)
    return fail(f"unexpected {found}" + _expecting(expected - hidden, opener, parser), span)


def _accepts(exc) -> set[str]:
    """What the parser would really take next (LALR's own lookahead sets over-approximate)."""
    try:
        return set(exc.interactive_parser.accepts()) - {"$END"} or set(exc.expected)
    except Exception:  # any trouble replaying the parse: lark's coarser set still helps
        return set(exc.expected)


def _describe_token(token: Token) -> str:
    if token.type == "ID":
        return f"name '{token}'"
    if token.type == "NUMRUN":
        return f"number '{token.split()[0].rstrip(',')}'"
    if token.type == "STRING":
        return "string " + (token if len(token) < 30 else token[:25] + '..."')
    return f"'{token}'"


def _expecting(expected, opener: tuple[str, str, int, int] | None, parser: Lark) -> str:
    """'; expected X, Y or '}' to close the Transform opened at 3:1' from lark's terminal names."""
    expected = set(expected)
    closer, close_char = _CLOSER[opener[0]] if opener else (None, "")
    closing = closer in expected
    if closing:  # LALR lookaheads may also list the other closer; the open bracket decides
        expected -= {"RBRACE", "RSQB"}
    words: list[str] = []
    for group, word in _GROUPS:
        if group <= expected:
            words.append(word)
            expected -= group | _QUIET
    words += sorted(_TERMINAL_WORDS.get(name) or _literal(name, parser) for name in expected)
    if closing:
        words.append(f"'{close_char}' to close the {opener[1]} opened at {opener[2]}:{opener[3]}")
    if not words:
        return ""
    listed = words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]
    return "; expected " + listed


def _literal(terminal: str, parser: Lark) -> str:
    try:
        pattern = parser.get_terminal(terminal).pattern
    except KeyError:
        return terminal
    return f"'{pattern.value}'" if pattern.type == "str" else terminal


def _innermost_open(text: str, upto: int) -> tuple[str, str, int, int] | None:
    """The innermost '{' or '[' still open at offset `upto`: (bracket, what it opens, line, column).

    For a node's '{' the place is its type name's (the word before the brace); else the bracket's.
    """
    stack: list[tuple[str, str, int, str | None]] = []  # (bracket, what, offset, PROTO name)
    words: list[tuple[str, int]] = [("", 0), ("block", 0)]  # the last two words and offsets
    proto_body: str | None = None  # set between a PROTO's interface ']' and its body '{'
    for m in _SCAN.finditer(text, 0, upto):
        tok = m.group()
        (before, _), (word, word_at) = words[-2:]
        if tok == "{":
            if proto_body is not None:
                stack.append((tok, f"body of PROTO '{proto_body}'", m.start(), None))
            else:
                stack.append((tok, word, word_at, None))
        elif tok == "[":
            if before in ("PROTO", "EXTERNPROTO"):
                stack.append((tok, f"interface of {before} '{word}'", m.start(), word))
            else:
                stack.append((tok, f"list of '{word}'", m.start(), None))
        elif tok in ("}", "]"):
            if stack and stack[-1][0] == ("{" if tok == "}" else "["):
                proto_body = stack.pop()[3]
                continue
        elif tok[0] not in '"#':
            words = [words[-1], (tok, m.start())]
        proto_body = None
    if not stack:
        return None
    bracket, what, pos, _ = stack[-1]
    line = text.count("\n", 0, pos) + 1
    return bracket, what, line, pos - (text.rfind("\n", 0, pos) + 1) + 1
