"""`step2vrml gallery --lexicon`: a page per sign of the Dicta-Sign GSL lexicon (read from ../shared, never copied), credited, with its HamNoSys in the HamNoSys font and the generated STEP script."""

from __future__ import annotations

import pytest
from lxml import html

from conftest import GALLERY, SHARED
from step2vrml.cli import main
from step2vrml.gallery.build import build_site
from test_gallery_i18n import _untranslated, _visible_text

GSL = SHARED / "sign-notation" / "gsl-dicta-sign-hamnosys.json"
GLOSSES = ["ΕΥΧΑΡΙΣΤΩ", "καλημέρα", "ΝΕΡΟ"]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    if not GSL.is_file():
        pytest.fail(f"the GSL lexicon is missing: expected {GSL}")
    src = tmp_path_factory.mktemp("src")
    (src / "manifest.toml").write_text('[[entry]]\ntitle = "Nod"\ncategory = "body"\nscript = "nod.step"\n'
                                       'description = "Nods."\n', encoding="utf-8")
    (src / "nod.step").write_text((GALLERY / "body" / "nod.step").read_text("utf-8"), "utf-8")
    folder = tmp_path_factory.mktemp("site")
    report = build_site(src, folder, thumbnails_on=False, progress=False, lexicon=GSL, glosses=GLOSSES)
    assert not report.failed, report.failed
    return folder


def _pages(site):
    return sorted((site / "entries").glob("dicta-*/default.html"))


def test_each_chosen_sign_has_a_credited_page_with_its_notation(site):
    pages = _pages(site)
    assert len(pages) == 3
    for path in pages:
        page = html.parse(str(path)).getroot()
        text = page.text_content()
        assert "Dicta-Sign lexicon (GSL)" in text
        (notation,) = page.find_class("hamnosys")
        assert notation.text and all(0xE000 <= ord(c) <= 0xE0F1 for c in notation.text)
        assert any(link.get("href", "").endswith("static/hamnosys.css") for link in page.iter("link"))
        assert "ham_place" in page.find_class("source")[0].text_content()  # the realised script
        assert not _untranslated(_visible_text(page))


def test_the_index_has_the_lexicon_category_and_finds_its_signs(site):
    index = html.parse(str(site / "index.html")).getroot()
    section = index.get_element_by_id("cat-dicta")
    assert len(section.find_class("card")) == 3
    assert "ευχαριστω" in index.get_element_by_id("search-index").text


def test_the_font_ships_with_its_licence_and_the_lexicon_does_not(site):
    fonts = site / "static" / "fonts"
    assert (fonts / "HamNoSysUnicode.ttf").read_bytes() == (
        SHARED / "sign-notation" / "hamnosys4" / "HamNoSysUnicode.ttf").read_bytes()
    assert "LaTeX Project Public License" in (fonts / "LICENSE-HamNoSysUnicode.txt").read_text("utf-8")
    assert not list(site.rglob("*.json")) or all(p.stat().st_size < 20_000 for p in site.rglob("*.json"))


def test_an_unknown_gloss_is_an_error(tmp_path, capsys):
    assert main(["gallery", str(GALLERY), "-o", str(tmp_path / "s"), "--no-thumbnails", "-q",
                 "--lexicon", str(GSL), "--gloss", "ΧΧΧΧΧ"]) == 2
    assert "no sign glossed 'ΧΧΧΧΧ'" in capsys.readouterr().err
    assert main(["gallery", str(GALLERY), "-o", str(tmp_path / "s"), "--gloss", "ΝΕΡΟ"]) == 2
