"""The gallery's two catalogues (el, en): every key in both, every template string from them, Greek pages without English, Greek capitals without accents, the search key, and the viewer's wording."""

from __future__ import annotations

import re
import textwrap

import pytest
from lxml import html

from conftest import GALLERY, ROOT
from step2vrml.gallery.build import build_site
from step2vrml.gallery.i18n import catalogue, greek_caps, page_language, search_key

TEMPLATES = ROOT / "templates"

SIGNS = """
[[entry]]
title = "ΕΥΧΑΡΙΣΤΏ (thank you)"
greek = "ευχαριστώ"
english = "thank you"
handshape = "flat"
category = "signs"
script = "efcharisto.step"
certainty = "unverified"
description = "Flat hand from the chin forward."

[[entry]]
id = "phrase"
title = "Καλημέρα, φίλε."
category = "phrases"
kind = "sign"
script = "phrase.txt"
certainty = "mixed"
description = "made by: step2vrml sign \\"Καλημέρα\\" -a default; each sign's source is on its page"

[[entry]]
title = "Nod"
category = "body"
script = "nod.step"
description = "The head nods."
"""


def _keys(table, prefix=""):
    out = set()
    for key, value in table.items():
        out |= _keys(value, f"{prefix}{key}.") if isinstance(value, dict) else {prefix + key}
    return out


def test_both_catalogues_have_the_same_keys():
    assert _keys(catalogue("el")) == _keys(catalogue("en"))


def test_every_message_a_template_uses_is_in_the_catalogues():
    used = set()
    for path in TEMPLATES.glob("gallery_*.html.j2"):
        used |= set(re.findall(r"\bt\.([a-z_]+(?:\.[a-z_]+)?)", path.read_text("utf-8")))
    keys = _keys(catalogue("el"))
    used = {u.removesuffix(".format").removesuffix(".get") for u in used}
    missing = sorted(u for u in used if u not in keys and u not in ("categories", "viewpoints"))
    assert not missing, f"templates use messages no catalogue has: {missing}"


def _visible_text(doc) -> list[str]:
    """Text a viewer sees: not scripts, styles, the STEP source, the scene, or what entries themselves say."""
    for bad in doc.xpath("//script|//style|//x3d|//*[contains(@class,'source')]|//pre"
                         "|//*[contains(@class,'description')]|//*[contains(@class,'card-title')]|//h1"
                         "|//table//td|//*[contains(@class,'made-by')]|//*[contains(@class,'certainty')]"):
        bad.getparent().remove(bad)
    return [t.strip() for t in doc.itertext() if t.strip()]


def _untranslated(text: list[str]) -> list[str]:
    """English catalogue strings (those that differ in Greek) found in `text`."""
    el, en = catalogue("el"), catalogue("en")
    english = {en_value for key, en_value in _flat(en).items()
               if isinstance(en_value, str) and en_value != _flat(el)[key] and len(en_value) > 3
               and "{" not in en_value}
    joined = "\n".join(text)
    return sorted(e for e in english if e in joined)


def _flat(table, prefix=""):
    out = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    src = tmp_path_factory.mktemp("src")
    (src / "manifest.toml").write_text(textwrap.dedent(SIGNS), encoding="utf-8")
    (src / "efcharisto.step").write_text((GALLERY / "signs" / "efcharisto.step").read_text("utf-8"), "utf-8")
    (src / "nod.step").write_text((GALLERY / "body" / "nod.step").read_text("utf-8"), "utf-8")
    (src / "phrase.txt").write_text("Καλημέρα\n", "utf-8")
    folder = tmp_path_factory.mktemp("site")
    report = build_site(src, folder, thumbnails_on=False, progress=False)
    assert not report.failed, report.failed
    return src, folder


def test_pages_speak_greek_on_signs_and_english_on_body_movements(site):
    _, folder = site
    assert html.parse(str(folder / "index.html")).getroot().get("lang") == "el"
    assert html.parse(str(folder / "entries/efcharisto/default.html")).getroot().get("lang") == "el"
    assert html.parse(str(folder / "entries/nod/default.html")).getroot().get("lang") == "en"


def test_greek_pages_show_no_english_interface_string(site):
    _, folder = site
    for rel in ("index.html", "entries/efcharisto/default.html", "entries/phrase/default.html"):
        leftovers = _untranslated(_visible_text(html.parse(str(folder / rel)).getroot()))
        assert not leftovers, f"{rel}: untranslated: {leftovers}"


def test_lang_en_makes_every_page_english(site, tmp_path):
    src, _ = site
    build_site(src, tmp_path, thumbnails_on=False, progress=False, lang="en")
    for rel in ("index.html", "entries/efcharisto/default.html"):
        doc = html.parse(str(tmp_path / rel)).getroot()
        assert doc.get("lang") == "en"
        assert "Downloads" in doc.text_content() or rel == "index.html"


def test_viewer_wording_and_how_it_was_made(site):
    _, folder = site
    page = html.parse(str(folder / "entries/efcharisto/default.html")).getroot()
    assert catalogue("el").source_own in page.text_content()
    assert "unverified" not in " ".join(_visible_text(page))
    phrase = html.parse(str(folder / "entries/phrase/default.html")).getroot()
    (details,) = phrase.find_class("how-made")
    assert "step2vrml sign" in details.text_content()
    assert "step2vrml sign" not in phrase.find_class("description")[0].text_content()


def test_titles_in_greek_capitals_lose_their_accents(site):
    _, folder = site
    page = html.parse(str(folder / "entries/efcharisto/default.html")).getroot()
    assert page.findtext(".//h1") == "ΕΥΧΑΡΙΣΤΩ (thank you)"
    index = (folder / "index.html").read_text("utf-8")
    assert "ΕΥΧΑΡΙΣΤΩ (thank you)" in index and "ΕΥΧΑΡΙΣΤΏ" not in index.split('id="search-index"')[0]


@pytest.mark.parametrize("text, expected", [
    ("ΕΓΏ (I, me)", "ΕΓΩ (I, me)"), ("ΔΎΟ", "ΔΥΟ"), ("ΠΡΩΪΝΌ", "ΠΡΩΪΝΟ"), ("Εγώ, η κοινωνία.", "Εγώ, η κοινωνία."),
    ("Ά", "Ά"), ("Letter Ά", "Letter Ά"), ("WALK", "WALK"),
])
def test_greek_caps(text, expected):
    assert greek_caps(text) == expected


def test_search_key_folds_accents_case_and_final_sigma():
    assert search_key("ευχαριστώ") == search_key("ΕΥΧΑΡΙΣΤΩ") == search_key("ευχαριστω") == "ευχαριστω"
    assert search_key("ΦΊΛΟΣ") == search_key("φιλοσ") == "φιλοσ"


def test_page_language_rule():
    assert page_language(None, None) == "el" and page_language("signs", None) == "el"
    assert page_language("body", None) == "en" and page_language("signs", "en") == "en"


def test_shipped_sign_entries_carry_search_words():
    import tomllib

    entries = tomllib.loads((GALLERY / "gsl.toml").read_text("utf-8"))["entry"]
    signs = [e for e in entries if e["category"] == "signs"]
    assert signs and all(e.get("greek") and e.get("english") for e in signs)
