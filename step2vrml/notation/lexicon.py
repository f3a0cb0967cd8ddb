"""A lexicon in (a JSON file `{id: {"gloss", "hamnosys"}}` or a folder of .sigml files), its entries out, each read on its own and looked up by normalised gloss.

Each entry keeps either its `Sign` or its `StepError` (`error`): one bad
entry never stops the lexicon. Glosses are normalised like the GSL
lexicon's keys (`step2vrml.greektext.normalize`, the rule sign.py uses too:
accents stripped, case folded, final sigma as sigma, punctuation and `_` as spaces); several entries may share a gloss (`lookup` gives
them all, in file order). Bounds: `MAX_ENTRIES` entries, `MAX_BYTES` of
JSON.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ..diagnostics import Span, StepError, fail
from ..greektext import normalize
from .hamnosys import read_hamnosys
from .model import Sign
from .sigml import read_sigml

MAX_ENTRIES = 100_000
MAX_BYTES = 64 << 20


@dataclass(frozen=True)
class LexEntry:
    """One entry: its `id` (JSON key or file stem), `gloss`, and either `sign` or `error`."""

    id: str
    gloss: str
    sign: Sign | None = None
    error: StepError | None = None
    notation: str = ""  # the HamNoSys string, when the entry has one


@dataclass(frozen=True)
class Lexicon:
    """Entries in file order, and an index of normalised gloss -> entries."""

    source: str
    entries: tuple[LexEntry, ...]

    def lookup(self, gloss: str) -> list[LexEntry]:
        key = normalize(gloss)
        return [e for e in self.entries if normalize(e.gloss) == key]

    @property
    def signs(self) -> list[Sign]:
        return [e.sign for e in self.entries if e.sign is not None]

    @property
    def errors(self) -> list[LexEntry]:
        return [e for e in self.entries if e.error is not None]


def _json_entry(key: str, value, source: str) -> LexEntry:
    label = f"{source}[{key}]"
    if not isinstance(value, dict) or not isinstance(value.get("hamnosys"), str):
        return LexEntry(key, "", error=fail(f"entry {key}: expected {{\"gloss\": ..., \"hamnosys\": ...}}",
                                            Span(source, 1, 1)))
    gloss = str(value.get("gloss", ""))
    try:
        return LexEntry(key, gloss, sign=read_hamnosys(value["hamnosys"], gloss, label), notation=value["hamnosys"])
    except StepError as err:
        return LexEntry(key, gloss, error=err, notation=value["hamnosys"])


def load_json(path: "str | Path") -> Lexicon:
    """A HamNoSys lexicon in JSON; a file that is not such JSON at all is a `StepError`."""
    path = Path(path)
    if path.stat().st_size > MAX_BYTES:
        raise fail(f"lexicon of {path.stat().st_size} bytes, more than the limit of {MAX_BYTES}", Span(str(path), 1, 1))
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        line, col = (err.lineno, err.colno) if isinstance(err, json.JSONDecodeError) else (1, 1)
        raise fail(f"malformed lexicon JSON: {err}", Span(str(path), line, col)) from None
    if not isinstance(data, dict):
        raise fail("a lexicon is a JSON object {id: {\"gloss\", \"hamnosys\"}}", Span(str(path), 1, 1))
    if len(data) > MAX_ENTRIES:
        raise fail(f"{len(data)} entries, more than the limit of {MAX_ENTRIES}", Span(str(path), 1, 1))
    return Lexicon(str(path), tuple(_json_entry(str(k), v, str(path)) for k, v in data.items()))


def load_folder(path: "str | Path") -> Lexicon:
    """A folder of .sigml files, one entry per sign (files in name order)."""
    path = Path(path)
    files = sorted(path.glob("*.sigml"))
    if len(files) > MAX_ENTRIES:
        raise fail(f"{len(files)} SiGML files, more than the limit of {MAX_ENTRIES}", Span(str(path), 1, 1))
    entries = []
    for f in files:
        try:
            signs = read_sigml(f)
        except StepError as err:
            entries.append(LexEntry(f.stem, "", error=err))
            continue
        entries.extend(LexEntry(f.stem if len(signs) == 1 else f"{f.stem}#{n}", s.gloss, sign=s)
                       for n, s in enumerate(signs))
    return Lexicon(str(path), tuple(entries))


def load_lexicon(path: "str | Path") -> Lexicon:
    """A JSON lexicon or a folder of SiGML files, by what `path` is."""
    path = Path(path)
    if path.is_dir():
        return load_folder(path)
    if path.suffix.lower() == ".sigml":
        return Lexicon(str(path), tuple(LexEntry(path.stem, s.gloss, sign=s) for s in read_sigml(path)))
    return load_json(path)
