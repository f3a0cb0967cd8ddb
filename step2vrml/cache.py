"""A kind of entry and the bytes it was built from in, the object built from them out: pickles in the user's cache folder.

What is cached (by the modules that build it): the parsed scene and
humanoids of an avatar file without Inlines (avatar/loader.py), the parsed
standard library with what the engine and combine() read off each sentence
(its Clause, templates, depth check: step/library.py), the GSL lexicon
(sign.py), and the STEP grammar's LALR table (step/parser.py). A cold command
reads them in milliseconds instead of parsing again.

Where: $STEP2VRML_CACHE, else $XDG_CACHE_HOME/step2vrml, else
~/.cache/step2vrml; STEP2VRML_CACHE=off (or an empty value) turns caching off.

Why it is safe:
- an entry's name is the sha256 of its kind, the input bytes (and names: spans
  quote the file name), FORMAT, the Python version, and a stamp of the
  installed package: its folder and the size and mtime of each of its .py and
  .lark files. That stands for the package version (a new version installs
  new files; importlib.metadata alone would cost a cold run ~30 ms) and also
  catches edited code in a checkout, so a changed input or changed code misses;
- the entry holds its key again and is used only when the key matches, and
  anything that fails while reading it (truncated, corrupt, an old class) is
  a miss: the caller builds the object again and rewrites the entry;
- entries are written to a temporary file in the folder and renamed over the
  entry (os.replace), so two processes racing leave one whole entry;
- entries written by other code (the stamp is part of the name) and unused
  for a week are removed whenever an entry is written, so edits in a checkout
  do not fill the disk;
- pickles are read only from a folder owned by this user that no one else may
  write to, and only ever written by this module: unpickling runs code, so a
  pickle from anywhere else is never read.
"""

from __future__ import annotations

import functools
import gc
import os
import pickle
import stat
import sys
from pathlib import Path
from typing import Callable, Iterable, TypeVar

try:  # CPython's own SHA-256: importing hashlib loads OpenSSL, ~5 ms of a cold command
    from _sha2 import sha256  # Python 3.12+
except ImportError:
    try:
        from _sha256 import sha256  # Python 3.11
    except ImportError:  # another Python: the same digest through hashlib
        from hashlib import sha256

FORMAT = 1  # bump when the layout of an entry changes
STALE_SECONDS = 7 * 24 * 3600  # an entry of other code unused this long is removed when we write
MAX_ENTRY_BYTES = 64 * 1024 * 1024  # a larger object is rebuilt each run rather than stored
PACKAGE_DIR = Path(__file__).resolve().parent

T = TypeVar("T")


def folder() -> Path | None:
    """The cache folder, or None when caching is off."""
    value = os.environ.get("STEP2VRML_CACHE")
    if value is not None:
        return None if value.strip().lower() in ("", "off", "0", "no", "false") else Path(value)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "step2vrml"


@functools.lru_cache(maxsize=1)
def code_stamp() -> str:
    """A digest of the package's version and its source files' sizes and mtimes."""
    digest = sha256(f"{FORMAT} {sys.version_info[:2]} {PACKAGE_DIR}\n".encode())
    for name, st in sorted(_source_files(str(PACKAGE_DIR), "")):
        digest.update(f"{name} {st.st_size} {st.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def _source_files(folder: str, prefix: str) -> list[tuple[str, os.stat_result]]:
    """(relative name, stat) of each .py and .lark file under folder; os.scandir rather than
    Path.rglob, which costs a cold command ~5 ms, and no walk into __pycache__."""
    found = []
    with os.scandir(folder) as entries:
        for entry in entries:
            if entry.is_dir(follow_symlinks=False):
                if entry.name != "__pycache__":
                    found += _source_files(entry.path, f"{prefix}{entry.name}/")
            elif entry.name.endswith((".py", ".lark")):
                found.append((prefix + entry.name, entry.stat()))
    return found


def key(kind: str, parts: Iterable[bytes | str]) -> str:
    """The entry name for `kind` built from `parts` (file names and file bytes, in order)."""
    digest = sha256(f"{kind}\0{code_stamp()}\0".encode())
    for part in parts:
        data = part.encode("utf-8", "surrogatepass") if isinstance(part, str) else part
        digest.update(len(data).to_bytes(8, "little"))
        digest.update(data)
    return f"{kind}-{code_stamp()[:12]}-{digest.hexdigest()}"


def cached(kind: str, parts: Iterable[bytes | str], build: Callable[[], T],
           store: Callable[[T], bool] = lambda value: True) -> T:
    """The object `build()` makes from `parts`: read from the cache, else built (and stored if `store(value)`)."""
    where = folder()
    if where is None:
        return build()
    name = key(kind, parts)
    found = load(where, name)
    if found is not None:
        return found[0]
    value = build()
    if store(value):
        save(where, name, value)
    return value


def load(where: Path, name: str) -> tuple[object] | None:
    """(the object,) of entry `name`, or None when it is missing, unreadable, foreign or not ours."""
    path = where / f"{name}.pickle"
    try:
        if not _trusted(where):
            return None
        with open(path, "rb") as fh:
            if not _trusted_file(os.fstat(fh.fileno())):
                return None
            entry = _unpickle(fh.read())
    except Exception:  # noqa: BLE001 - missing, truncated or corrupt, a class that moved: a miss
        return None
    if type(entry) is not tuple or len(entry) != 2 or entry[0] != name:
        return None
    try:
        os.utime(path)  # in use: not stale (_prune)
    except OSError:
        pass
    return (entry[1],)


# Set by a one-shot command (cli.py): what it loads lives until the process ends.
_LOADS_LAST = False


def loads_last_the_process() -> None:
    """Say that what is loaded from now on lives as long as the process (a one-shot command)."""
    global _LOADS_LAST
    _LOADS_LAST = True


def _unpickle(data: bytes) -> object:
    """pickle.loads with the cyclic garbage collector paused: the ~16,000 small objects of
    the stdlib would otherwise set off collections that find nothing (~40% of the load).

    In a one-shot command (loads_last_the_process), then gc.freeze(): the collector
    stops scanning what was loaded (and everything older), which would otherwise be
    walked again by every later collection of the older generations, for nothing.
    A long process (the gallery, the authoring server) loads avatars again and again
    and drops them, so there the objects stay collectable."""
    paused = gc.isenabled()
    gc.disable()
    try:
        return pickle.loads(data)
    finally:
        if paused:
            if _LOADS_LAST:
                gc.freeze()
            gc.enable()


def save(where: Path, name: str, value: object) -> bool:
    """Write entry `name` atomically; False (and nothing left behind) when it cannot be written."""
    try:
        data = pickle.dumps((name, value), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # noqa: BLE001 - an object that does not pickle is simply not cached
        return False
    if len(data) > MAX_ENTRY_BYTES:
        return False
    tmp = None
    try:
        where.mkdir(parents=True, exist_ok=True, mode=0o700)
        if not _trusted(where):
            return False
        import tempfile  # noqa: PLC0415 - only a miss pays for it

        fd, tmp = tempfile.mkstemp(dir=where, prefix=f".{name[:16]}-", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, where / f"{name}.pickle")
        _prune(where)
        return True
    except OSError:  # a read-only or full disk: the command still works, uncached
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        return False


def _prune(where: Path) -> None:
    """Remove entries made by other code (another version, edited sources) unused for STALE_SECONDS.

    Another install sharing the folder has its own stamp, so its entries are
    left alone while they are in use (a hit refreshes an entry's mtime)."""
    import time  # noqa: PLC0415

    mine, limit = f"-{code_stamp()[:12]}-", time.time() - STALE_SECONDS
    try:
        with os.scandir(where) as entries:
            for entry in entries:
                ours = mine in entry.name or not entry.name.endswith((".pickle", ".tmp"))
                if not ours and entry.stat().st_mtime < limit:
                    os.unlink(entry.path)
    except OSError:  # pruning is housekeeping: a failure changes nothing else
        pass


def _trusted(where: Path) -> bool:
    return _trusted_file(os.stat(where))


def _trusted_file(st: os.stat_result) -> bool:
    """Owned by this user and writable by no one else (on systems with owners)."""
    if not hasattr(os, "getuid"):
        return True
    return st.st_uid == os.getuid() and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
