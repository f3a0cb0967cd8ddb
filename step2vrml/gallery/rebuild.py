"""A gallery entry's inputs in, the keys that say whether a rebuild must redo it out, and the last build's state file read back.

An entry's key hashes its manifest table, script, libraries and avatar
files over the build key, which hashes what every entry depends on:
step2vrml's version and code stamp (its Python source), the STEP library,
the templates, the shipped avatars' names, pygments and the X3DOM mode.
build.py keeps each key beside what the entry produced in SITE/STATE_FILE.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..diagnostics import StepError
from ..resources import PACKAGE_DIR, data_dir, package_version
from .manifest import Entry

STATE_FILE = ".build-state.json"
STATE_VERSION = 2


def load_state(site: Path) -> dict:
    """The last build's record: build_key; entries (id -> meta); made (site file -> [inputs key, sha256]);
    avatars (avatar argument -> its file). Empty when missing, unreadable or of another version."""
    try:
        data = json.loads((site / STATE_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) and data.get("version") == STATE_VERSION else {}


def build_key(x3dom_js: str, thumbnails_on: bool, lang: str | None = None) -> str:
    """Hash of what every entry depends on: step2vrml's version and code stamp (its Python source:
    an edited compiler rebuilds every entry, about 15 ms to hash), its STEP library, the templates,
    the shipped avatars' names, pygments' version (the highlighting) and the X3DOM mode."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        pygments = version("pygments")
    except PackageNotFoundError:
        pygments = "?"
    h = hashlib.sha256(f"{package_version()}\0{pygments}\0{x3dom_js}\0{thumbnails_on}\0{lang}".encode())
    try:
        h.update(repr(sorted(p.name for p in data_dir("hanim_models").iterdir())).encode())
    except FileNotFoundError:
        pass
    for folder, patterns in ((PACKAGE_DIR, ("*.py",)), (PACKAGE_DIR / "stdlib", ("*.step",)),
                             (data_dir("templates"), ("*",))):
        for path in sorted(p for pat in patterns for p in folder.rglob(pat) if p.is_file()):
            if "__pycache__" not in path.parts:
                h.update(str(path.relative_to(folder)).encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def entry_key(entry: Entry, build_key: str, digests: dict | None = None) -> str:
    """Hash of one entry's inputs: its manifest table (and its file's `clocks`), script, libraries and avatar files.

    `digests` (path -> sha256 of its bytes, shared by one build's entries) reads each avatar
    or library file once per build, not once per entry; the key is the same either way."""
    digests = {} if digests is None else digests
    h = hashlib.sha256(build_key.encode())
    h.update(json.dumps(entry.raw, sort_keys=True, default=str).encode())
    h.update(json.dumps([entry.id, entry.avatars, entry.problem is None, entry.clocks]).encode())  # clocks: also a file's
    files = [entry.script] if entry.script else []
    if entry.scene is not None:  # a cast: its scene file (the avatars it names are read by their name)
        files.append(entry.scene)
    for inc in entry.include:
        files += _library_files(inc, digests)
    files += [_avatar_file(a, digests) for a in entry.avatars]
    for path in files:
        if path is not None:
            if path not in digests:
                digests[path] = hashlib.sha256(path.read_bytes()).digest() if path.is_file() else None
            if digests[path] is not None:
                h.update(str(path).encode() + b"\0" + digests[path])
    return h.hexdigest()


def _library_files(include: Path, digests: dict) -> list[Path]:
    if ("dir", include) not in digests:
        digests[("dir", include)] = sorted(include.rglob("*.step")) if include.is_dir() else [include]
    return digests[("dir", include)]


def _avatar_file(avatar: str, digests: dict) -> Path | None:
    """The file `avatar` names (loader.resolve_avatar), or None. A shipped name the last build resolved
    under the same build key (which covers the shipped avatars' names) is taken from its state, so an
    unchanged rebuild does not import the avatar loader (and numpy)."""
    if ("avatar", avatar) not in digests:
        path, known = Path(avatar), digests.get(("known", avatar))
        try:
            is_file, exists = path.is_file(), path.exists()
        except OSError:
            is_file = exists = True  # resolve_avatar words the refusal
        if is_file and exists:  # an avatar file: resolve_avatar's own first answer
            digests[("avatar", avatar)] = path
        elif known is not None and not exists and known.is_file():
            digests[("avatar", avatar)] = known
        else:
            from ..avatar.loader import resolve_avatar

            try:
                digests[("avatar", avatar)] = resolve_avatar(avatar)
            except StepError:
                digests[("avatar", avatar)] = None
    return digests[("avatar", avatar)]
