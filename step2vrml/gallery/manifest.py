"""The gallery's TOML manifests (gallery/manifest.toml first, then every other gallery/*.toml) in; a list of checked `Entry` values out.

The schema is documented at the top of gallery/manifest.toml. A malformed
TOML file stops the build (a StepError at the file's line and column); a
bad *entry* (unknown category, missing script, a misspelt key) does not:
it comes back as an Entry whose `problem` is the diagnostic, so the build
lists it as failed and carries on with the others.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..diagnostics import SOURCES, Diagnostic, Span, did_you_mean, fail
from ..inputs import read_text
from ..motion.clockmodes import CLOCK_MODES

# category key -> heading on the index, in index order
CATEGORIES: dict[str, str] = {
    "body": "Body movements",
    "thesis": "The thesis's worked examples",
    "interaction": "Interaction",
    "signs": "Signs",
    "phrases": "Phrases",
    "handshapes": "Handshapes",
    "fingerspelling": "Fingerspelling",
    "dicta": "Signs of the Dicta-Sign lexicon",  # built from `step2vrml gallery --lexicon`, not a manifest
}
CATEGORY_ALIASES = {"alphabet": "fingerspelling"}
# category -> the viewpoint its pages start at when the entry names none: signing
# is watched at upper-body framing (the avatars' Best_view: head to waist).
DEFAULT_VIEWPOINTS: dict[str, str] = {"signs": "Best_view", "phrases": "Best_view",
                                      "handshapes": "Best_view", "fingerspelling": "Best_view",
                                      "dicta": "Best_view"}
KINDS = ("step", "sign")  # a lexicon's entries (gallery --lexicon) are kind "notation"
KEYS = {"id", "title", "category", "description", "script", "kind", "avatars", "repeat", "entry",
        "tempo", "include", "certainty", "viewpoint", "greek", "english", "handshape",
        "scene", "clocks"}
REQUIRED = ("title", "category", "description", "script")
FILE_KEYS = ("include", "clocks")  # top-level keys of a manifest file: they apply to each of its entries
FIRST_MANIFEST = "manifest.toml"
_ID = re.compile(r"^[a-z0-9][a-z0-9_-]*$")


@dataclass
class Entry:
    """One gallery page: what to compile, for which avatars, and how the index shows it."""

    id: str  # page folder name under entries/, [a-z0-9_-]
    title: str
    category: str  # a CATEGORIES key
    description: str
    script: Path | None  # resolved script (or sign text) file; None when it could not be found
    span: Span  # where the entry starts in its manifest (its [[entry]] line)
    kind: str = "step"  # "step" or "sign"
    avatars: list[str] = field(default_factory=lambda: ["default"])  # shipped names or files
    repeat: int = 1  # plays before stopping when loop is off
    entry: str | None = None  # action compiled instead of the top-level actions
    tempo: float | None = None  # beats per minute; None: the evaluator's default (60)
    include: list[Path] = field(default_factory=list)  # extra STEP library folders/files
    certainty: str | None = None
    viewpoint: str | None = None  # the page's first viewpoint (description or DEF); None: the avatar's first
    greek: str = ""  # the Greek word(s) the index's search finds the entry by
    english: str = ""  # the English gloss the search finds it by
    handshape: str = ""  # the handshape(s) it uses, for the search
    notation: object | None = None  # kind "notation": the notation lexicon's LexEntry (lexicon_entries.py)
    credit: str = ""  # kind "notation": the lexicon's name as the page credits it
    scene: Path | None = None  # a cast scene file (several humanoids, avatar/cast.py) instead of `avatars`
    clocks: str | None = None  # a CLOCK_MODES value (--clocks); None: its command's (motion/clockmodes.py)
    raw: dict = field(default_factory=dict)  # the manifest table itself (hashed for rebuilds)
    problem: Diagnostic | None = None  # why this entry cannot be built, if it cannot


def manifest_files(src: Path) -> list[Path]:
    """The manifests of a gallery folder: manifest.toml first, then the other *.toml by name."""
    files = sorted(src.glob("*.toml"), key=lambda p: (p.name != FIRST_MANIFEST, p.name))
    if not files:
        raise fail(f"no manifest in '{src}': expected {src / FIRST_MANIFEST}",
                   hint="a gallery folder holds manifest.toml (see its schema) and the scripts")
    return files


def load_manifests(files: list[Path]) -> list[Entry]:
    """Every entry of every manifest, in order, with unique ids."""
    entries: list[Entry] = []
    for path in files:
        entries.extend(load_manifest(path))
    _unique_ids(entries)
    return entries


def load_manifest(path: Path) -> list[Entry]:
    """The entries of one manifest file (a StepError when it is not valid TOML)."""
    text = read_text(path, "manifest")
    SOURCES.add(str(path), text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail(f"manifest is not valid TOML: {_toml_message(exc)}", _toml_span(path, exc)) from None
    except RecursionError:  # tomllib recurses into nested arrays and inline tables
        raise fail("manifest values are nested too deeply to read", _deepest_line(path, text)) from None
    tables = data.get("entry", [])
    lines = _entry_lines(text)
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        line = next((i for i, ln in enumerate(text.splitlines(), 1) if ln.lstrip().startswith("entry")), 1)
        raise fail("'entry' must be an array of tables: write each as [[entry]]", Span(str(path), line, 1))
    shared = {key: data[key] for key in FILE_KEYS if key in data}
    return [_entry(path, table, Span(str(path), lines[i] if i < len(lines) else 1, 1), shared)
            for i, table in enumerate(tables)]


def _entry(path: Path, table: dict, span: Span, shared: dict) -> Entry:
    """One [[entry]] table as an Entry (with `problem` set when it is not buildable)."""
    script = table.get("script")
    entry = Entry(id=str(table.get("id") or (Path(str(script)).stem if script else "entry")),
                  title=str(table.get("title", "untitled")), category=str(table.get("category", "")),
                  description=str(table.get("description", "")), script=None, span=span, raw=dict(table))
    try:
        _check_keys(table, span)
        entry.category = _category(entry.category, span)
        entry.kind = _choice(table.get("kind", "step"), KINDS, "kind", span)
        entry.avatars = _string_list(table.get("avatars", ["default"]), "avatars", span)
        entry.repeat = _positive_int(table.get("repeat", 1), "repeat", span)
        entry.entry = table.get("entry")
        entry.tempo = None if table.get("tempo") is None else float(table["tempo"])
        entry.certainty = table.get("certainty")
        entry.greek, entry.english, entry.handshape = (
            _text(table.get(key, ""), key, span) for key in ("greek", "english", "handshape"))
        entry.viewpoint = _viewpoint(table.get("viewpoint", DEFAULT_VIEWPOINTS.get(entry.category)), span)
        if not _ID.match(entry.id):
            raise fail(f"entry id '{entry.id}' must be lower-case letters, digits, '_' or '-'", span)
        entry.script = resolve_path(path, str(script), "script", span)
        clocks = table.get("clocks", None if table.get("scene") is not None else shared.get("clocks"))
        if clocks is not None:
            entry.clocks = _choice(clocks, CLOCK_MODES, "clocks", span)
        if table.get("scene") is not None:
            if "avatars" in table or "clocks" in table or entry.kind != "step":
                raise fail("an entry with a scene (several humanoids) takes no 'avatars' nor 'clocks' (a cast "
                           "has no shared clocks) and is kind = \"step\"", span)
            entry.scene = resolve_path(path, str(table["scene"]), "scene", span)
            entry.avatars = [str(entry.scene)]
        includes = _string_list(shared.get("include", []), "include", span) + _string_list(
            table.get("include", []), "include", span)
        entry.include = [resolve_path(path, inc, "include", span) for inc in includes]
    except Exception as exc:  # noqa: BLE001 - any bad value makes this entry (only) fail
        entry.problem = _diagnostic(exc, span)
    return entry


def _text(value, key: str, span: Span) -> str:
    if not isinstance(value, str):
        raise fail(f"'{key}' must be a string", span)
    return value


def _diagnostic(exc: Exception, span: Span) -> Diagnostic:
    diagnostics = getattr(exc, "diagnostics", None)
    if diagnostics:
        return diagnostics[0]
    return Diagnostic("error", f"bad manifest entry: {exc}", span)


def _check_keys(table: dict, span: Span) -> None:
    for key in table:
        if key not in KEYS:
            raise fail(f"unknown manifest key '{key}'{did_you_mean(key, KEYS)}", span,
                       hint="keys: " + ", ".join(sorted(KEYS)))
    for key in REQUIRED:
        if not table.get(key):
            raise fail(f"the entry has no '{key}'", span)


def _category(name: str, span: Span) -> str:
    name = CATEGORY_ALIASES.get(name, name)
    if name not in CATEGORIES:
        raise fail(f"unknown category '{name}'{did_you_mean(name, [*CATEGORIES, *CATEGORY_ALIASES])}",
                   span, hint="categories: " + ", ".join(CATEGORIES))
    return name


def _choice(value, choices, what: str, span: Span) -> str:
    if value not in choices:
        raise fail(f"unknown {what} '{value}'{did_you_mean(str(value), choices)}", span,
                   hint=f"{what}: " + ", ".join(choices))
    return value


def _viewpoint(value, span: Span) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise fail(f"'viewpoint' must be a viewpoint's name, e.g. viewpoint = \"Best_view\", not {value!r}", span)
    return value


def _string_list(value, what: str, span: Span) -> list[str]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise fail(f"'{what}' must be a list of names, e.g. {what} = [\"default\"]", span)
    return list(value)


def _positive_int(value, what: str, span: Span) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise fail(f"'{what}' must be a whole number >= 1, not {value!r}", span)
    return value


def resolve_path(manifest: Path, name: str, what: str, span: Span) -> Path:
    """A manifest path: relative to the manifest's folder, else to that folder's parent."""
    for base in (manifest.parent, manifest.parent.parent):
        candidate = (base / name)
        if candidate.exists():
            return candidate.resolve()
    raise fail(f"{what} '{name}' not found (looked in {manifest.parent} and {manifest.parent.parent})",
               span)


def _unique_ids(entries: list[Entry]) -> None:
    """Give clashing ids a -2, -3... suffix, in manifest order, so every page has its own folder."""
    seen: dict[str, int] = {}
    for entry in entries:
        count = seen.get(entry.id, 0) + 1
        seen[entry.id] = count
        if count > 1:
            entry.id = f"{entry.id}-{count}"
            seen.setdefault(entry.id, 1)


def _entry_lines(text: str) -> list[int]:
    """1-based line of each `[[entry]]` header, in order."""
    return [i for i, line in enumerate(text.splitlines(), 1) if line.strip().startswith("[[entry]]")]


def _deepest_line(path: Path, text: str) -> Span:
    """Where the brackets nest deepest: the place to point at for a manifest nested too deeply."""
    depth = best = 0
    where = (1, 1)
    line, column = 1, 0
    for ch in text:
        column += 1
        if ch == "\n":
            line, column = line + 1, 0
        elif ch in "[{":
            depth += 1
            if depth > best:
                best, where = depth, (line, column)
        elif ch in "]}":
            depth -= 1
    return Span(str(path), *where)


def _toml_message(exc: tomllib.TOMLDecodeError) -> str:
    return re.sub(r"\s*\(at (line \d+, column \d+|end of document)\)$", "", str(exc))


def _toml_span(path: Path, exc: tomllib.TOMLDecodeError) -> Span:
    match = re.search(r"at line (\d+), column (\d+)", str(exc))
    line, column = (int(match.group(1)), int(match.group(2))) if match else (1, 1)
    return Span(str(path), line, column)
