"""A language code in, the gallery's message catalogue for it out; plus the text rules a Greek reader expects (capitals without accents) and the search key both the index script and the tests use.

Catalogues are one TOML per language in templates/messages/ (en.toml,
el.toml), every key in both; a template reads them as `t.play`,
`t.categories.signs`, and formats fields with `t.entries_count.format(n=...)`,
so a missing translation is an error when the page is rendered
(StrictUndefined), never an English string on a Greek page.

Which language a page speaks: `--lang el|en` for every page; without it,
Greek on the index and on the sign-language pages (SIGN_CATEGORIES), English
on the body-movement and thesis pages, whose words are the thesis's and
the Web3D author's.
"""

from __future__ import annotations

import tomllib
import unicodedata
from functools import lru_cache

from ..resources import data_dir

LANGUAGES = ("el", "en")
SIGN_CATEGORIES = frozenset({"signs", "phrases", "handshapes", "fingerspelling", "dicta"})
_TONOS = {"\u0301", "\u0341"}  # combining acute / tonos; the dialytika (U+0308) stays on capitals


class Messages(dict):
    """A catalogue: keys read as attributes (`t.play`), nested tables as Messages."""

    def __getattr__(self, name: str):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"no message '{name}' in the '{self.get('lang', '?')}' catalogue") from None


def _wrap(table: dict) -> Messages:
    return Messages({k: _wrap(v) if isinstance(v, dict) else v for k, v in table.items()})


@lru_cache(maxsize=None)
def catalogue(lang: str) -> Messages:
    if lang not in LANGUAGES:
        raise ValueError(f"no catalogue for language '{lang}' (have {', '.join(LANGUAGES)})")
    path = data_dir("templates") / "messages" / f"{lang}.toml"
    return _wrap(tomllib.loads(path.read_text(encoding="utf-8")))


def page_language(category: str | None, forced: str | None) -> str:
    """The language of a page of `category` (None: the index)."""
    if forced:
        return forced
    return "el" if category is None or category in SIGN_CATEGORIES else "en"


def _is_greek_capital_word(word: str) -> bool:
    letters = [c for c in unicodedata.normalize("NFD", word) if c.isalpha()]
    return len(letters) > 1 and all(c.isupper() and "GREEK" in unicodedata.name(c, "") for c in letters)


def greek_caps(text: str) -> str:
    """`text` with the accents (tonos) taken off words written in Greek capitals: ΕΓΏ -> ΕΓΩ, ΔΎΟ -> ΔΥΟ.

    Greek writes capitals without accents (the dialytika stays: ΠΡΩΪΝΟ);
    lower-case and mixed-case words keep theirs (Εγώ).
    """
    out = []
    for word in text.split(" "):
        if _is_greek_capital_word(word):
            word = unicodedata.normalize("NFC", "".join(
                c for c in unicodedata.normalize("NFD", word) if c not in _TONOS))
        out.append(word)
    return " ".join(out)


def search_key(text: str) -> str:
    """What the index's search compares: accents stripped, case folded, final sigma as sigma.

    templates/static/index.js does the same in the browser (NFD, strip
    U+0300-U+036F, toLowerCase, ς -> σ), so «ευχαριστω» and «ΕΥΧΑΡΙΣΤΩ»
    both find «ευχαριστώ».
    """
    stripped = "".join(c for c in unicodedata.normalize("NFD", text) if not unicodedata.combining(c))
    return stripped.lower().replace("ς", "σ")
