"""Tests of the user's cache (step2vrml/cache.py): a hit gives what a miss builds, and a bad entry, a changed input, a race or STEP2VRML_CACHE=off never changes a result.

conftest.py points STEP2VRML_CACHE at a private folder for the whole run;
each test here that looks at entries uses its own folder.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import MODELS, ROOT

from step2vrml import cache
from step2vrml.avatar.loader import load_avatar
from step2vrml.avatar.vrml_writer import write_vrml
from step2vrml.step import parser as parser_mod

SIGN = ["sign", "Καλημέρα", "-a", "default"]


@pytest.fixture
def folder(tmp_path, monkeypatch) -> Path:
    where = tmp_path / "cache"
    monkeypatch.setenv("STEP2VRML_CACHE", str(where))
    return where


def _entries(where: Path, kind: str = "") -> list[Path]:
    return sorted(where.glob(f"{kind}*.pickle")) if where.is_dir() else []


def _wrl(avatar: str) -> str:
    """The avatar's scene written out, with its first humanoid's joint names."""
    scene, humanoids = load_avatar(avatar)
    return write_vrml(scene) + " ".join(humanoids[0].joints)


def _command(env_cache: str, out: Path, argv=SIGN) -> bytes:
    env = dict(os.environ, STEP2VRML_CACHE=env_cache, PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-m", "step2vrml", *argv, "-o", str(out)], env=env, check=True,
                   capture_output=True)
    return out.read_bytes()


def test_cached_and_uncached_compiles_give_the_same_bytes(tmp_path):
    where = tmp_path / "cache"
    uncached = _command("off", tmp_path / "off.wrl")
    filling = _command(str(where), tmp_path / "fill.wrl")
    kinds = {p.name.split("-")[0] for p in _entries(where)}
    assert kinds == {"avatar", "emit", "lexicon", "stdlib", "step"}  # step-grammar; emit: the avatar's written text
    hit = _command(str(where), tmp_path / "hit.wrl")
    assert uncached == filling == hit


def test_a_warm_compile_to_wrl_imports_no_parser_library(tmp_path):
    """With the avatar, stdlib and grammar cached, neither lark nor lxml is imported for .wrl output."""
    where = str(tmp_path / "cache")
    _command(where, tmp_path / "fill.wrl")
    code = ("import sys\nfrom step2vrml.cli import main\n"
            f"assert main({[*SIGN, '-o', str(tmp_path / 'hit.wrl')]!r}) == 0\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('lark', 'lxml')))\n")
    env = dict(os.environ, STEP2VRML_CACHE=where, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
    assert done.stdout.strip() == "[]"
    assert (tmp_path / "hit.wrl").read_bytes() == (tmp_path / "fill.wrl").read_bytes()


def test_an_avatar_hit_equals_a_fresh_parse(folder):
    fresh = _wrl("default")
    assert len(_entries(folder, "avatar")) == 1
    assert _wrl("default") == fresh
    scene, humanoids = load_avatar("default")
    assert humanoids[0].joints and scene.filename.endswith("default.wrl")


def test_a_corrupt_entry_is_ignored_and_rebuilt(folder):
    fresh = _wrl("default")
    (entry,) = _entries(folder, "avatar")
    for damage in (b"", b"not a pickle", entry.read_bytes()[:1000],
                   pickle.dumps(("some-other-key", "wrong"))):
        entry.write_bytes(damage)
        assert _wrl("default") == fresh
        assert cache.load(folder, entry.stem) is not None  # rewritten whole


def test_a_changed_input_misses(folder, tmp_path):
    avatar = tmp_path / "mine.wrl"
    text = (MODELS / "default.wrl").read_text(encoding="utf-8")
    avatar.write_text(text, encoding="utf-8")
    first = _wrl(str(avatar))
    avatar.write_text(text.replace("#VRML V2.0 utf8", "#VRML V2.0 utf8\nWorldInfo { title \"changed\" }", 1),
                      encoding="utf-8")
    second = _wrl(str(avatar))
    assert len(_entries(folder, "avatar")) == 2
    assert "changed" in second and "changed" not in first


def test_the_key_covers_names_bytes_and_kind():
    base = cache.key("avatar", ["a.wrl", b"x"])
    assert base == cache.key("avatar", ["a.wrl", b"x"])
    assert len({base, cache.key("avatar", ["b.wrl", b"x"]), cache.key("avatar", ["a.wrl", b"y"]),
                cache.key("stdlib", ["a.wrl", b"x"]), cache.key("avatar", ["a.wrlx", b""])}) == 5


def test_two_processes_racing_leave_a_valid_cache(tmp_path):
    where = tmp_path / "cache"
    code = ("from step2vrml.avatar.loader import load_avatar\n"
            "from step2vrml.step.library import stdlib_programs\n"
            "load_avatar('default'); stdlib_programs()\n")
    env = dict(os.environ, STEP2VRML_CACHE=str(where), PYTHONPATH=str(ROOT))
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env) for _ in range(2)]
    assert [p.wait() for p in procs] == [0, 0]
    entries = _entries(where)
    assert {p.name.split("-")[0] for p in entries} == {"avatar", "stdlib", "step"}
    assert all(cache.load(where, p.stem) is not None for p in entries)
    assert not list(where.glob("*.tmp"))  # no temporary file left behind


def test_off_writes_nothing(tmp_path, monkeypatch):
    home = tmp_path / "home"
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    for off in ("off", "OFF", ""):
        monkeypatch.setenv("STEP2VRML_CACHE", off)
        assert cache.folder() is None
        assert cache.cached("avatar", [b"x"], lambda: 42) == 42
        _wrl("default")
    assert not home.exists() and not (tmp_path / "xdg").exists()
    monkeypatch.delenv("STEP2VRML_CACHE")
    assert cache.folder() == tmp_path / "xdg" / "step2vrml"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache.folder() == home / ".cache" / "step2vrml"


@pytest.mark.skipif(not hasattr(os, "getuid"), reason="no file owners on this system")
def test_a_folder_others_may_write_to_is_not_read(folder):
    cache.cached("stdlib", [b"x"], lambda: "built")
    (entry,) = _entries(folder)
    assert cache.load(folder, entry.stem) == ("built",)
    folder.chmod(0o777)
    assert cache.load(folder, entry.stem) is None
    assert cache.cached("stdlib", [b"x"], lambda: "rebuilt") == "rebuilt"
    folder.chmod(0o700)
    entry.chmod(0o666)
    assert cache.load(folder, entry.stem) is None


def test_an_unwritable_folder_only_means_no_cache(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("STEP2VRML_CACHE", str(blocker / "cache"))
    assert cache.cached("avatar", [b"x"], lambda: [1, 2]) == [1, 2]


def test_the_grammar_table_from_the_cache_parses_alike(folder):
    source = (ROOT / "gallery" / "signs" / "kalimera.step").read_text(encoding="utf-8")
    parser_mod._driver.cache_clear()
    try:
        built = parser_mod.parse(source, "k.step")
        assert len(_entries(folder, "step-grammar")) == 1
        parser_mod._driver.cache_clear()
        again = parser_mod.parse(source, "k.step")
    finally:
        parser_mod._driver.cache_clear()
    assert [s.term for s in built.sentences] == [s.term for s in again.sentences]
    assert [s.span for s in built.sentences] == [s.span for s in again.sentences]


def test_a_hit_still_quotes_the_lines_of_the_readers_warnings(folder, tmp_path):
    """A gzipped avatar's warning, read from the cache in a new process, quotes the unzipped line."""
    import gzip

    from step2vrml.diagnostics import SOURCES, format_diagnostic

    text = (MODELS / "default.wrl").read_text(encoding="utf-8").replace(
        "#VRML V2.0 utf8", '#VRML V2.0 utf8\nWorldInfo { title "a" title "b" }', 1)
    avatar = tmp_path / "twice.wrz"
    avatar.write_bytes(gzip.compress(text.encode("utf-8")))
    first = [format_diagnostic(d) for d in load_avatar(str(avatar))[0].warnings]
    assert first and 'title "a" title "b"' in first[0]
    SOURCES.texts.pop(str(avatar))  # as in a new process
    again = [format_diagnostic(d) for d in load_avatar(str(avatar))[0].warnings]
    assert len(_entries(folder, "avatar")) == 1 and again == first


def test_stale_entries_of_other_code_are_pruned_when_writing(folder):
    folder.mkdir(mode=0o700)
    other = folder / "avatar-000000000000-abc.pickle"
    recent = folder / "avatar-111111111111-abc.pickle"
    for path in (other, recent):
        path.write_bytes(b"x")
    os.utime(other, (1, 1))  # unused for decades
    cache.cached("stdlib", [b"x"], lambda: "built")
    assert not other.exists() and recent.exists()
    assert cache.cached("stdlib", [b"x"], lambda: "rebuilt") == "built"


def test_the_digest_is_sha256_whichever_module_gives_it():
    """cache.py takes CPython's own SHA-256 (hashlib would load OpenSSL): keys must not change with it."""
    import hashlib

    assert cache.sha256(b"step2vrml").hexdigest() == hashlib.sha256(b"step2vrml").hexdigest()
    assert cache.key("k", [b"a", "b"]) == cache.key("k", [b"a", "b"])
