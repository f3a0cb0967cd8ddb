"""A HamNoSys 4 string in (private-use characters, or comma/space-separated symbol names), a model `Sign` out, or a located `StepError`.

`read_hamnosys(text, gloss=..., source=...)` tokenises the string
(`tokenize`: both forms give the same `Tok`s, one per symbol, each with its
0-based symbol index and its character column), parses the structure with
hamnosys.lark (LALR; brackets, symmetry heads, compounds joined by a
top-level `hamplus`) and hands the tree to build.py, which gives the runs
of symbols between the brackets their meaning.

Errors (`StepError`, `source:1:col: error: gloss G, symbol N (hamname): ...`):
an unknown character or name (names get a did-you-mean), unbalanced or
misplaced brackets, an empty string, more than `MAX_SYMBOLS` symbols or
brackets nested deeper than `MAX_DEPTH` (the builder recurses per bracket).
Symbols that are read but not understood in their place become warnings
on the `Sign` (`Sign.warnings`), never errors.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedInput
from lark.lexer import Lexer

from ..diagnostics import Span, did_you_mean, fail
from .build import build_sign
from .model import Sign
from .symbols import BY_CHAR, BY_NAME, Tok

MAX_SYMBOLS = 2000  # a sign of the GSL lexicon has at most a few hundred
MAX_DEPTH = 32  # bracket nesting; the GSL lexicon nests at most 3 deep
_NAME_RUN = re.compile(r"[^\s,]+")


def _where(gloss: str) -> str:
    return f"gloss {gloss}, " if gloss else ""


def tokenize(text: str, gloss: str = "", source: str = "<hamnosys>") -> list[Tok]:
    """The symbols of `text`: private-use characters when it has any, else names separated by commas or spaces."""
    if any("\ue000" <= c <= "\uf8ff" for c in text):
        toks = []
        for col, ch in enumerate(text, 1):
            if ch.isspace() and ch != " ":
                continue
            sym = BY_CHAR.get(ch)
            if sym is None:
                raise fail(f"{_where(gloss)}symbol {len(toks)}: U+{ord(ch):04X} is not a HamNoSys 4 symbol",
                           Span(source, 1, col))
            toks.append(Tok(sym, len(toks), col))
    else:
        toks = []
        for m in _NAME_RUN.finditer(text):
            name = m.group()
            sym = BY_NAME.get(name) or BY_NAME.get("ham" + name)
            if sym is None:
                raise fail(f"{_where(gloss)}symbol {len(toks)}: unknown HamNoSys symbol '{name}'"
                           f"{did_you_mean(name, BY_NAME)}", Span(source, 1, m.start() + 1, 1, m.end()))
            toks.append(Tok(sym, len(toks), m.start() + 1))
    if not toks:
        raise fail(f"{_where(gloss)}empty HamNoSys string", Span(source, 1, 1))
    if len(toks) > MAX_SYMBOLS:
        raise fail(f"{_where(gloss)}{len(toks)} symbols, more than the limit of {MAX_SYMBOLS}",
                   Span(source, 1, toks[MAX_SYMBOLS].column))
    depth = 0
    for tok in toks:
        depth += tok.sym.cls.endswith("begin") - tok.sym.cls.endswith("end")
        if depth > MAX_DEPTH:
            raise fail(f"{_where(gloss)}{tok.label}: brackets nested more than {MAX_DEPTH} deep",
                       Span(source, 1, tok.column))
    return toks


class _TokLexer(Lexer):
    """Feeds lark our already-classified symbols (value the name, `start_pos` the symbol index)."""

    def __init__(self, conf):  # lark's Lexer protocol
        pass

    def lex(self, data):
        for tok in data:
            yield Token(tok.sym.cls.upper(), tok.sym.name, start_pos=tok.index)


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = (Path(__file__).parent / "hamnosys.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", lexer=_TokLexer)


def parse_tree(toks: list[Tok], gloss: str = "", source: str = "<hamnosys>") -> Tree:
    """The lark tree of the symbols, or a located error at the first symbol that breaks the structure."""
    try:
        return _parser().parse(toks)
    except UnexpectedInput as err:
        tok = getattr(err, "token", None)
        if isinstance(tok, Token) and tok.type != "$END":
            at = toks[tok.start_pos]
            what = {"PAREND": "a closing bracket with no opening one",
                    "SEQEND": "a closing bracket with no opening one",
                    "FUSIONEND": "a closing bracket with no opening one",
                    "PLUS": "hamplus where it cannot separate two parts",
                    "SYMMETRY": "a symmetry operator inside the sign"}.get(tok.type, "not expected here")
            raise fail(f"{_where(gloss)}{at.label}: {what}", Span(source, 1, at.column)) from None
        opened = _unclosed(toks) or toks[-1]
        raise fail(f"{_where(gloss)}{opened.label}: this bracket is never closed (the string ends inside it)",
                   Span(source, 1, opened.column)) from None


def _unclosed(toks: list[Tok]) -> "Tok | None":
    """The innermost bracket still open at the end of the string."""
    stack: list[Tok] = []
    for tok in toks:
        if tok.sym.cls.endswith("begin"):
            stack.append(tok)
        elif tok.sym.cls.endswith("end") and stack:
            stack.pop()
    return stack[-1] if stack else None


def read_hamnosys(text: str, gloss: str = "", source: str = "<hamnosys>") -> Sign:
    """One HamNoSys string as a model `Sign` (warnings on it), or `StepError`."""
    toks = tokenize(text, gloss, source)
    tree = parse_tree(toks, gloss, source)
    return build_sign(tree, toks, gloss, source)


def names(text: str) -> str:
    """The names form (`hamflathand,hamextfingeru,...`) of a HamNoSys string in either form."""
    return ",".join(t.sym.name for t in tokenize(text))
