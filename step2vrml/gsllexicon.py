"""The built-in GSL lexicon (stdlib/gsl/lexicon.toml) in; its signs by gloss, their word keys and the grammar's function, question, future and negation words out, for the sign planner (sign.py).

Every key is normalised as the text is (`normalize_words`: greektext.py's
fold, split into words), so a lookup compares folded word tuples; a
notation lexicon (signlex.py) can be put in front of it (`with_notation`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

from .diagnostics import SOURCES, fail
from .greektext import normalize
from .resources import STDLIB_DIR
from .signlex import NotationSigns

GSL_DIR = STDLIB_DIR / "gsl"


def normalize_words(text: str) -> list[str]:
    return normalize(text).split()


@dataclass(frozen=True)
class Entry:
    """One sign of lexicon.toml / lexicon.step."""

    gloss: str  # the id: sign(H, gloss) in lexicon.step
    greek: str
    english: str
    keys: tuple[tuple[str, ...], ...]  # normalised word sequences that mean this sign
    sources: tuple[str, ...]  # gsl-reference.md ids, e.g. ("S10",)
    certainty: str  # verified | partial | unverified
    priority: int  # 1 (dropped first) .. 5
    function_word: bool
    description: str


@dataclass
class Lexicon:
    entries: dict[str, Entry]  # by gloss
    index: dict[tuple[str, ...], str]  # normalised key -> gloss
    function_words: frozenset[str]  # normalised
    longest: int  # the most words in a key
    question_words: frozenset[str] = frozenset()  # normalised; [grammar] of lexicon.toml
    future_particles: frozenset[str] = frozenset()
    negators: frozenset[str] = frozenset()
    notation: "NotationSigns | None" = None  # a notation lexicon whose signs win (signlex.py)

    def with_notation(self, path: str | Path) -> "Lexicon":
        """This lexicon with the signs of a notation lexicon in front of its own."""
        from dataclasses import replace

        return replace(self, notation=NotationSigns.load(path, normalize_words))

    @classmethod
    def load(cls, path: Path | None = None) -> "Lexicon":
        path = path or GSL_DIR / "lexicon.toml"
        text = path.read_text(encoding="utf-8")
        SOURCES.add(str(path), text)
        return _parsed_lexicon(str(path), text)


@functools.lru_cache(maxsize=4)
def _parsed_lexicon(path: str, text: str) -> Lexicon:
    """The Lexicon of lexicon.toml's text, parsed once per process per text (no caller changes it),
    and read from the user's cache (cache.py, keyed by the file's name and text) when it holds it."""
    from . import cache  # noqa: PLC0415

    return cache.cached("lexicon", [path, text], lambda: _parse_lexicon(path, text))


def _parse_lexicon(path: str, text: str) -> Lexicon:
    import tomllib  # noqa: PLC0415 - only a cache miss parses the TOML

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail(f"cannot read the lexicon {path}: {exc}") from None
    entries: dict[str, Entry] = {}
    index: dict[tuple[str, ...], str] = {}
    for gloss, d in data.get("signs", {}).items():
        keys = tuple(tuple(normalize_words(k)) for k in d.get("keys", []))
        entries[gloss] = Entry(gloss, d["greek"], d["english"], keys, tuple(d.get("sources", [])),
                               d["certainty"], int(d.get("priority", 3)),
                               bool(d.get("function_word", False)), d.get("description", ""))
        for key in keys:
            index.setdefault(key, gloss)
    words = frozenset(normalize(w) for w in data.get("function_words", {}).get("words", []))
    grammar = {k: frozenset(normalize(w) for w in v) for k, v in data.get("grammar", {}).items()}
    return Lexicon(entries, index, words, max((len(k) for k in index), default=1),
                   grammar.get("question_words", frozenset()), grammar.get("future_particles", frozenset()),
                   grammar.get("negators", frozenset()))
