"""The gallery's process pool: a parallel build writes the serial build's bytes, results keep entry order, a dead worker costs one entry."""

from __future__ import annotations

import functools
import os
import subprocess
import sys

import pytest

from conftest import ROOT
from step2vrml.gallery import parallel
from step2vrml.gallery.build import STATE_FILE, build_site
from step2vrml.gallery.compiler import Workshop
from test_gallery import BROKEN, GOOD, write_gallery

pytestmark = pytest.mark.skipif(not parallel.can_fork(), reason="the pool needs fork (Linux)")


def _files(site):
    return {str(p.relative_to(site)): p.read_bytes() for p in sorted(site.rglob("*")) if p.is_file()}


def test_parallel_build_writes_the_serial_bytes(tmp_path):
    src = write_gallery(tmp_path / "src", GOOD + BROKEN)
    serial = build_site(src, tmp_path / "one", thumbnails_on=False, progress=False, jobs=1)
    pooled = build_site(src, tmp_path / "two", thumbnails_on=False, progress=False, jobs=2)
    assert serial.built == pooled.built == ["nod", "walk"] and set(pooled.failed) == {"broken"}
    assert serial.written == pooled.written  # same files, same order
    one, two = _files(tmp_path / "one"), _files(tmp_path / "two")
    assert sorted(one) == sorted(two) and STATE_FILE in one
    assert [name for name in one if one[name] != two[name]] == []


def _square(n, dies=5):
    if n == 3:
        raise ValueError("three")
    if n == dies:
        os._exit(7)  # a worker dying, as on a segfault
    return n * n


@pytest.mark.parametrize("dies", [5, 0])  # 0: the pool breaks while items are still being handed out
def test_ordered_map_keeps_order_and_isolates_failures(dies):
    got = list(parallel.ordered_map(functools.partial(_square, dies=dies), list(range(9)), 2,
                                    lambda item, exc: ("failed", item, type(exc).__name__)))
    want = [("failed", n, "ValueError") if n == 3 else ("failed", n, "BrokenProcessPool") if n == dies
            else n * n for n in range(9)]
    assert got == want


def test_serial_map_runs_here():
    assert list(parallel.ordered_map(lambda n: (n, os.getpid()), [1, 2], 1, None)) == [(1, os.getpid()),
                                                                                       (2, os.getpid())]


def test_a_dead_worker_fails_only_its_entry(tmp_path, monkeypatch):
    src = write_gallery(tmp_path / "src", GOOD)
    compile_one = Workshop.compile

    def dies_on_nod(self, entry, avatar):
        if entry.id == "nod":
            os._exit(9)
        return compile_one(self, entry, avatar)

    monkeypatch.setattr(Workshop, "compile", dies_on_nod)  # the forked workers inherit it
    report = build_site(src, tmp_path / "site", thumbnails_on=False, progress=False, jobs=2)
    assert report.built == ["walk"] and list(report.failed) == ["nod"]
    assert "worker process died" in report.failed["nod"] and "manifest.toml:" in report.failed["nod"]
    assert (tmp_path / "site" / "entries" / "walk" / "default.html").is_file()


def test_jobs_below_one_is_an_error(tmp_path):
    run = subprocess.run([sys.executable, "-m", "step2vrml", "gallery", str(write_gallery(tmp_path / "src")),
                          "-o", str(tmp_path / "site"), "--jobs", "0", "-q"],
                         capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 2 and "--jobs 0" in run.stderr and "Traceback" not in run.stderr
