"""Avatar files sent by the page (an upload, or a URL when --allow-url) and notation text in; a stored avatar path or generated STEP out.

An uploaded or fetched avatar is written under the server's own temporary
folder (removed when the server closes) and then loaded like any other file:
through the AvatarCache, so it is parsed in a budgeted worker with the same
bounds and url confinement as the command line. A URL is fetched only when
the server was started with --allow-url: http/https only, at most
MAX_AVATAR_BYTES, within FETCH_TIMEOUT_S per read. Notation (HamNoSys or
SiGML) is read and realised in a worker too.
"""

from __future__ import annotations

import itertools
import re
import threading
import urllib.error
import urllib.request
from pathlib import Path
from urllib.parse import urlsplit

from ..diagnostics import StepError, fail
from . import api
from .avatars import AvatarCache

MAX_AVATAR_BYTES = 2 * 1024 * 1024  # an uploaded or fetched avatar file
FETCH_TIMEOUT_S = 10.0  # seconds per connect/read of a URL fetch
MAX_NOTATION_CHARS = 20_000
AVATAR_SUFFIXES = (".wrl", ".x3d", ".x3dv")
_counter = itertools.count(1)
_lock = threading.Lock()


def _safe_name(name: str) -> str:
    """The last part of a file name, reduced to [A-Za-z0-9._-], with an avatar suffix."""
    base = re.sub(r"[^A-Za-z0-9._-]", "_", name.replace("\\", "/").rsplit("/", 1)[-1]).lstrip(".") or "avatar"
    if not base.lower().endswith(AVATAR_SUFFIXES):
        raise fail(f"'{name[:80]}' is not an avatar file: give a {', '.join(AVATAR_SUFFIXES)} file")
    return base[-80:]


def store(folder: Path, name: str, data: bytes) -> Path:
    """`data` written as folder/upload-N/<name>; the size limit is checked first."""
    if len(data) > MAX_AVATAR_BYTES:
        raise fail(f"the avatar file is {len(data)} bytes; the page takes at most {MAX_AVATAR_BYTES}")
    safe = _safe_name(name)
    with _lock:
        sub = folder / f"upload-{next(_counter)}"
    sub.mkdir(parents=True)
    path = sub / safe
    path.write_bytes(data)
    return path


def load_stored(cache: AvatarCache, path: Path, shown: str) -> dict:
    """The avatar info for a stored file, its diagnostics naming the file as the user knows it."""
    out = api.avatar_info(cache, str(path))
    out["source"] = shown
    for d in out.get("diagnostics", []) + out.get("warnings", []):  # the temp path means nothing to the user
        d["text"] = d["text"].replace(str(path), shown)
        d["message"] = d["message"].replace(str(path), shown)
        d["file"] = shown if d["file"] == str(path) else d["file"]
    return out


def upload_avatar(cache: AvatarCache, folder: Path, payload: dict) -> dict:
    """POST /api/upload {name, text}: the file the user picked, stored and loaded."""
    name, text = payload.get("name"), payload.get("text")
    if not isinstance(name, str) or not isinstance(text, str):
        return api.failure(fail("the upload needs 'name' (the file's name) and 'text' (its content)"))
    try:
        path = store(folder, name, text.encode("utf-8"))
    except StepError as err:
        return api.failure(err)
    return load_stored(cache, path, name)


def fetch(url: str) -> bytes:
    """The bytes at an http(s) URL, at most MAX_AVATAR_BYTES, or a StepError saying why not."""
    try:
        parts = urlsplit(url)
    except ValueError:  # "http://[/x"
        parts = None
    if parts is None or parts.scheme not in ("http", "https") or not parts.netloc:
        raise fail(f"'{url[:120]}' is not an http:// or https:// URL")
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers={"User-Agent": "step2vrml-author"}),
                                    timeout=FETCH_TIMEOUT_S) as resp:
            data = resp.read(MAX_AVATAR_BYTES + 1)
    except (urllib.error.URLError, OSError, ValueError) as exc:
        raise fail(f"cannot fetch {url[:120]}: {getattr(exc, 'reason', exc)}") from None
    if len(data) > MAX_AVATAR_BYTES:
        raise fail(f"{url[:120]} is more than {MAX_AVATAR_BYTES} bytes; the page takes at most that")
    return data


def url_avatar(cache: AvatarCache, folder: Path, payload: dict, allowed: bool) -> dict:
    """POST /api/avatar-url {url}: fetched (only with --allow-url), stored and loaded."""
    url = payload.get("url")
    if not allowed:
        return api.failure(fail("this server does not fetch URLs", hint="start it with --allow-url"))
    if not isinstance(url, str) or not url.strip():
        return api.failure(fail("the request needs 'url' (an http:// or https:// address)"))
    try:
        path = store(folder, urlsplit(url).path or "avatar.wrl", fetch(url.strip()))
    except StepError as err:
        return api.failure(err)
    return load_stored(cache, path, url)


def notation_request(cache: AvatarCache, payload: dict) -> dict:
    """POST /api/notation {text, avatar}: HamNoSys (names or symbols) or SiGML in, the realised STEP out."""
    text, key = payload.get("text"), payload.get("avatar", "default")
    if not isinstance(text, str) or not isinstance(key, str) or not text.strip():
        return api.failure(fail("the request needs 'text' (a HamNoSys string or SiGML) and 'avatar'"))
    if len(text) > MAX_NOTATION_CHARS:
        return api.failure(fail(f"the notation is {len(text)} characters; the page takes at most "
                                f"{MAX_NOTATION_CHARS}"))
    try:
        return cache.run(_realise, cache.get(key), text)
    except StepError as err:
        return api.failure(err)


def _realise(av, text: str) -> dict:
    from ..diagnostics import SOURCES
    from ..notation.hamnosys import read_hamnosys
    from ..notation.realise import realise
    from ..notation.sigml import read_sigml_text

    source = "notation"
    SOURCES.add(source, text)
    try:
        if text.lstrip().startswith("<"):
            signs = read_sigml_text(text.encode("utf-8"), source)
            if not signs:
                raise fail("the SiGML holds no sign")
            sign = signs[0]
        else:
            sign = read_hamnosys(text.strip(), "sign", source)
        result = realise(sign, av.humanoid)
    except StepError as err:
        return api.failure(err)
    return {"ok": True, "script": result.script, "kind": "sigml" if text.lstrip().startswith("<") else "hamnosys",
            "problems": [p.message for p in result.problems]}
