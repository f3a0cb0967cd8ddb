"""Gallery stills across rebuilds, in a real headless Chromium on 127.0.0.1: an unchanged rebuild takes none, an edited script retakes only its entry's.

(Apart from test_gallery_browser.py: take_stills starts its own Playwright, which cannot run
while that module's browser fixture holds one in the same thread.)
"""

from __future__ import annotations

import pytest
from browserkit import missing_requirements
from test_gallery import GOOD, write_gallery

from step2vrml.gallery.build import build_site

pytestmark = pytest.mark.skipif(missing_requirements() is not None, reason=str(missing_requirements()))


def test_rebuilds_take_stills_of_changed_entries_only(tmp_path, monkeypatch):
    from step2vrml.gallery import build

    calls = []
    take = build.thumbnails.take_stills

    def recorded(site, pages, *args, **kwargs):
        calls.append(list(pages))
        return take(site, pages, *args, **kwargs)

    monkeypatch.setattr(build.thumbnails, "take_stills", recorded)
    src, site = write_gallery(tmp_path / "src", GOOD), tmp_path / "site"
    build_site(src, site, progress=False)
    assert calls == [["entries/nod/default.html", "entries/walk/default.html"]]
    stills = {e: (site / f"entries/{e}/thumb.png").stat().st_mtime_ns for e in ("nod", "walk")}
    report = build_site(src, site, progress=False)
    assert len(calls) == 1 and report.written == [] and report.built == []
    script = src / "nod.step"
    script.write_text(script.read_text("utf-8") + "\n% edited\n", "utf-8")
    report = build_site(src, site, progress=False)
    assert calls[1:] == [["entries/nod/default.html"]] and report.built == ["nod"]
    assert report.thumbnail_notes == {}
    assert (site / "entries/walk/thumb.png").stat().st_mtime_ns == stills["walk"]
    assert (site / "entries/nod/thumb.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
