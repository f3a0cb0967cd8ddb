"""The notation readers: HamNoSys strings and SiGML files into the typed model, the gestural writer, the lexicon loader."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import pytest

from step2vrml.diagnostics import StepError, format_diagnostic
from step2vrml.notation import model as m
from step2vrml.notation.hamnosys import names, read_hamnosys, tokenize
from step2vrml.notation.lexicon import load_lexicon, normalize
from step2vrml.notation.sigml import read_sigml, read_sigml_text, write_gestural
from step2vrml.notation.symbols import BY_CHAR, BY_NAME, SYMBOLS

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared" / "sign-notation"
GSL = SHARED / "gsl-dicta-sign-hamnosys.json"
NGT = SHARED / "ngt-sigml"


def pua(names_text: str) -> str:
    return "".join(BY_NAME[n].char for n in names_text.replace(",", " ").split())


def manual(text: str) -> tuple:
    return read_hamnosys(text).manual.items


# ---------------------------------------------------------------- symbols


def test_symbol_table_facts():
    assert len(SYMBOLS) == len(BY_NAME) == len(BY_CHAR) == 209
    assert BY_NAME["hamfist"].code == 0xE000 and BY_NAME["hamversion40"].code == 0xE0F1
    assert (BY_NAME["hamflathand"].cls, BY_NAME["hamflathand"].value) == ("handshape", "flat")
    assert (BY_NAME["hamextfingerui"].cls, BY_NAME["hamextfingerui"].value) == ("extfidir", "ui")
    assert (BY_NAME["hampalmd"].cls, BY_NAME["hampalmd"].value) == ("palmor", "d")
    assert BY_NAME["hamceeopen"].value == "cee12open" and BY_NAME["hamindexfinger"].value == "2"
    assert BY_NAME["hamrepeatfromstartseveral"].value == "fromstart_several"
    assert (BY_NAME["hamfingerstraightmod"].value, BY_NAME["hamfingerbendmod"].value) == ("bent", "round")


# ---------------------------------------------------------------- each symbol class

CASES = [
    ("hamfinger2,hamthumbacrossmod,hamextfingerui,hampalmd",
     (m.HandConfig(handshape="finger2", thumbpos="across", extfidir="ui", palmor="d"),)),
    ("hamfinger2345 hamthumboutmod hamindexfinger hamdoublebent hamextfingero hampalml",
     (m.HandConfig(handshape="finger2345", thumbpos="out", bend2="dblbent", extfidir="o", palmor="l"),)),
    ("hamfinger23,hamthumbacrossmod,hamindexfinger,hamfingernail,hammiddlefinger,hamextfingero,hampalml",
     (m.HandConfig(handshape="finger23", thumbpos="across", contactpair="23", contactkind="nail",
                   extfidir="o", palmor="l"),)),
    ("hamflathand,hamfingerstraightmod,hamthumb,hampinky,hamextfingeru,hampalml",
     (m.HandConfig(handshape="flat", mainbend="bent", exempteddigits="15", extfidir="u", palmor="l"),)),
    ("hampinch12,hamfingertip,hamextfingeru,hampalml",
     (m.HandConfig(handshape="pinch12", thumbcontact="tip", extfidir="u", palmor="l"),)),
    ("hamflathand,hambetween,hamfinger2345,hamfingerbendmod,hamextfingeru,hamextfingero,hambetween,hamextfingeru,"
     "hampalmd,hambetween,hampalmdl",
     (m.HandConfig(handshape="flat", second_handshape="finger2345", second_mainbend="round", extfidir="uo",
                   second_extfidir="u", palmor="d", second_palmor="dl"),)),
    ("hamcee12,hamthumbacrossmod,hamextfingeru,hampalml",
     (m.HandConfig(handshape="cee12", ceeopening="tight", extfidir="u", palmor="l"),)),
    ("hamflathand,hamextfingeru,hampalml,hamlowerarm,hampalm,hamclose",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.LocationBodyArm(location="lowerarm", side="palmar", contact="close"))),
    ("hamflathand,hamextfingeru,hampalml,hamhead,hambehind",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"), m.LocationBodyArm(location="head", behind=True))),
    ("hamfist,hamextfingeru,hampalmd,hamshoulders,hambetween,hamchest,hamlrat,hamclose",
     (m.HandConfig(handshape="fist", extfidir="u", palmor="d"),
      m.LocationBodyArm(location="shoulders", second_location="chest", second_side="right_at", contact="close"))),
    ("hamfist,hamextfingeru,hampalmd,hamchin,hamlrbeside,hamseqbegin,hamtouch,hamindexfinger,hamfingertip,hamseqend",
     (m.HandConfig(handshape="fist", extfidir="u", palmor="d"),
      m.LocationBodyArm(location="chin", side="right_beside", contact="touch",
                        hand=m.LocationHand(digits="2", location="tip")))),
    ("hamfist,hamextfingeru,hampalmd,hamneutralspace,hammovedo,hamlargemod,hamarcu,hamsmallmod,hamfast",
     (m.HandConfig(handshape="fist", extfidir="u", palmor="d"), m.LocationBodyArm(),
      m.DirectedMotion(direction="do", size="big", curve="u", curve_size="small", fast=True))),
    ("hamfist,hamextfingeru,hampalmd,hammoveo,hamwavy,hamsmallmod,hamhalt",
     (m.HandConfig(handshape="fist", extfidir="u", palmor="d"),
      m.DirectedMotion(direction="o", zigzag_style="wavy", size="small", halt=True))),
    ("hamfist,hamextfingeru,hampalmd,hamcircleol,hamclocku,hamclockd,hamsmallmod,hamslow",
     (m.HandConfig(handshape="fist", extfidir="u", palmor="d"),
      m.CircularMotion(axis="ol", start="u", end="d", size="small", slow=True))),
    ("hamflathand,hamextfingeru,hampalml,hamswinging,hamsmallmod,hamfingerplay,hamindexfinger",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.WristMotion(motion="swinging", size="small"), m.FingerPlay(digits="2"))),
    ("hamflathand,hamextfingeru,hampalml,hamreplace,hamfist,hamthumbacrossmod,hamrepeatreverse",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.RptMotion(repetition="reverse", items=(
          m.TgtMotion(items=(m.ChangePosture(), m.HandConfig(handshape="fist", thumbpos="across"))),)))),
    ("hamflathand,hamextfingeru,hampalml,hammoved,hamchest,hamtouch",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.TgtMotion(items=(m.DirectedMotion(direction="d"), m.LocationBodyArm(location="chest", contact="touch"))))),
    ("hamflathand,hamextfingeru,hampalml,hammoveo,hamseqbegin,hamrepeatfromstartseveral,hammover,hamseqend",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.RptMotion(repetition="fromstart_several", repetition_baseshift="r", items=(m.DirectedMotion(direction="o"),)))),
    ("hamflathand,hamextfingeru,hampalml,hamseqbegin,hammoveu,hammoved,hamseqend,"
     "hamfusionbegin,hammovel,hammover,hamfusionend",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.SeqMotion(items=(m.DirectedMotion(direction="u"), m.DirectedMotion(direction="d"))),
      m.SeqMotion(fused=True, items=(m.DirectedMotion(direction="l"), m.DirectedMotion(direction="r"))))),
    ("hamflathand,hamextfingeru,hampalml,hamparbegin,hammoveu,hamplus,hamnomotion,hamparend",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.SplitMotion(dominant=m.DirectedMotion(direction="u"), nondominant=m.NoMotion()))),
    ("hamparbegin,hamflathand,hamextfingeru,hampalml,hamplus,hamfist,hamextfingero,hampalmr,hamparend,"
     "hamparbegin,hamchest,hamplus,hamstomach,hamparend",
     (m.SplitHandConfig(dominant=m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
                        nondominant=m.HandConfig(handshape="fist", extfidir="o", palmor="r")),
      m.SplitLocation(dominant=m.LocationBodyArm(location="chest"), nondominant=m.LocationBodyArm(location="stomach")))),
    ("hamflathand,hamextfingeru,hampalml,hamparbegin,hampalm,hamplus,hammiddlefinger,hamfingertip,hamparend,"
     "hamtouch,hamchest",
     (m.HandConfig(handshape="flat", extfidir="u", palmor="l"),
      m.HandConstellation(contact="touch", dominant_part=m.LocationHand(location="palm"),
                          nondominant_part=m.LocationHand(digits="3", location="tip"),
                          location=m.LocationBodyArm(location="chest")))),
]


@pytest.mark.parametrize("text, items", CASES, ids=[c[0].split(",")[-1].split()[-1] for c in CASES])
def test_each_construct(text, items):
    assert manual(text) == items
    assert manual(pua(text)) == items  # the PUA form reads the same


def test_symmetry_and_compound():
    sign = read_hamnosys("hamsymmlr,hamalternatingmotion,hamflathand,hamextfingeru,hampalml,hammoveu,"
                         "hamplus,hamfist,hamextfingero,hampalmd")
    first, second = sign.manual.items
    assert (first.both_hands, first.lr_symm, first.outofphase) == (True, True, True)
    assert second == m.SignManual(items=(m.HandConfig(handshape="fist", extfidir="o", palmor="d"),))


def test_names_equal_pua_and_positions():
    text = "hamfinger2,hamextfingeru,hampalml,hamforehead,hamcircleo,hamclockfull,hamversion40"
    assert names(pua(text)) == text
    a, b = read_hamnosys(text, "ΝΕΡΟ"), read_hamnosys(pua(text), "ΝΕΡΟ")
    assert a == b and a.manual.items[2].pos == 4
    assert [w.message for w in a.warnings] == ["gloss ΝΕΡΟ, symbol 6 (hamversion40): not understood here; ignored"]
    assert [t.index for t in tokenize(pua(text))] == list(range(7))


# ---------------------------------------------------------------- errors (golden text)

ERRORS = [
    ("hamflathand,hamextfingru", "t:1:13: error: gloss ΝΕΡΟ, symbol 1: unknown HamNoSys symbol 'hamextfingru'; "
                                 "did you mean 'hamextfingeru'?"),
    ("hamflathand,hamparend", "t:1:13: error: gloss ΝΕΡΟ, symbol 1 (hamparend): a closing bracket with no opening one"),
    ("hamflathand,hamparbegin,hammoveu", "t:1:13: error: gloss ΝΕΡΟ, symbol 1 (hamparbegin): this bracket is "
                                         "never closed (the string ends inside it)"),
    ("hamflathand hamsymmlr", "t:1:13: error: gloss ΝΕΡΟ, symbol 1 (hamsymmlr): a symmetry operator inside the sign"),
    ("\ue001A", "t:1:2: error: gloss ΝΕΡΟ, symbol 1: U+0041 is not a HamNoSys 4 symbol"),
    ("", "t:1:1: error: gloss ΝΕΡΟ, empty HamNoSys string"),
    ("hamflathand," + "hamparbegin," * 40 + "hammoveu," + "hamparend," * 40,
     "t:1:397: error: gloss ΝΕΡΟ, symbol 33 (hamparbegin): brackets nested more than 32 deep"),
]


@pytest.mark.parametrize("text, message", ERRORS, ids=range(len(ERRORS)))
def test_located_errors(text, message):
    with pytest.raises(StepError) as err:
        read_hamnosys(text, "ΝΕΡΟ", "t")
    assert format_diagnostic(err.value.diagnostics[0]).splitlines()[0] == message


def test_malformed_sigml_is_located(tmp_path):
    bad = tmp_path / "bad.sigml"
    bad.write_text("<sigml>\n  <hamgestural_sign gloss='X'>\n    <sign_manual>\n  </sigml>\n")
    with pytest.raises(StepError) as err:
        read_sigml(bad)
    assert str(err.value.diagnostics[0].span).startswith(f"{bad}:4:")
    bad.write_text("<sigml>\n<hamgestural_sign><sign_manual>\n<handconfg handshape='flat'/>"
                   "</sign_manual></hamgestural_sign></sigml>")
    with pytest.raises(StepError) as err:
        read_sigml(bad)
    assert format_diagnostic(err.value.diagnostics[0]).splitlines()[0] == \
        f"{bad}:3:1: error: unknown gestural element <handconfg>; did you mean 'handconfig'?"


def test_sigml_with_entities_refused():
    doc = (b'<?xml version="1.0"?><!DOCTYPE sigml [<!ENTITY x "flat">]><sigml><hamgestural_sign gloss="&x;">'
           b'<sign_manual/></hamgestural_sign></sigml>')
    with pytest.raises(StepError, match="DOCTYPE"):
        read_sigml_text(doc)


def test_sigml_nesting_bounded():
    doc = "<sigml><hamgestural_sign><sign_manual>" + "<par_motion>" * 40 + "</par_motion>" * 40
    with pytest.raises(StepError, match="nested more than 32 deep"):
        read_sigml_text((doc + "</sign_manual></hamgestural_sign></sigml>").encode())


def test_hns_sign_reads_like_the_string():
    doc = ("<sigml><hns_sign gloss='A'><hamnosys_manual><hamflathand/><hamextfingeru/><hampalml/>"
           "<hamchest/><hammoveo/></hamnosys_manual></hns_sign></sigml>").encode()
    assert read_sigml_text(doc)[0] == read_hamnosys("hamflathand,hamextfingeru,hampalml,hamchest,hammoveo", "A")
    with_nm = read_sigml_text(doc.replace(b"<hamnosys_manual>", b"<hamnosys_nonmanual/><hamnosys_manual>"))[0]
    assert [w.message for w in with_nm.warnings] == ["<hamnosys_nonmanual> is not read (only the manual HamNoSys)"]
    with pytest.raises(StepError) as err:
        read_sigml_text(doc.replace(b"<hammoveo/>", b"\n<hammovo/>"), "f.sigml")
    assert str(err.value.diagnostics[0].span) == "f.sigml:2:1"


# ---------------------------------------------------------------- the real lexicons


@lru_cache(maxsize=1)
def gsl():
    return load_lexicon(GSL)


def test_gsl_reads_and_round_trips():
    lex = gsl()
    assert len(lex.entries) == 889
    assert len(lex.signs) >= 0.95 * 889, [format_diagnostic(e.error.diagnostics[0]) for e in lex.errors][:5]
    text = write_gestural(lex.signs)
    assert write_gestural(lex.signs) == text  # deterministic
    assert read_sigml_text(text.encode()) == lex.signs  # HamNoSys -> model -> gestural SiGML -> model


def test_gsl_names_form_reads_the_same():
    lex = gsl()
    assert [read_hamnosys(names(e.notation), e.gloss) for e in lex.entries] == lex.signs


def test_gsl_lookup_normalised():
    entries = gsl().lookup("νερό")
    assert [e.gloss for e in entries] == ["ΝΕΡΟ"] and entries[0].sign.gloss == "ΝΕΡΟ"
    assert normalize("Ευχαριστώ") == normalize("ΕΥΧΑΡΙΣΤΩ")


def test_ngt_reads_and_round_trips():
    lex = load_lexicon(NGT)
    assert len(lex.entries) == 1102
    assert len(lex.signs) >= 0.95 * 1102
    assert read_sigml_text(write_gestural(lex.signs).encode()) == lex.signs
    een = lex.lookup("EEN_1")[0].sign
    assert een.nonmanual == (m.NonManualGroup(kind="mouthing_tier", items=(
        m.NonManualAction(kind="mouth_picture", picture="en"),)),)
    # the file's three <handconfig>s (handshape, extfidir, palmor) are one HandConfig
    assert een.manual.items[0] == m.HandConfig(handshape="finger2", thumbpos="across", extfidir="u", palmor="u")


def test_one_bad_entry_never_stops_the_lexicon(tmp_path):
    path = tmp_path / "lex.json"
    path.write_text(json.dumps({"a": {"gloss": "ΝΑΙ", "hamnosys": "hamfist,hammoveu"},
                                "b": {"gloss": "ΟΧΙ", "hamnosys": "hamfist,hamparend"},
                                "c": {"gloss": "ΕΓΩ"}}), encoding="utf-8")
    lex = load_lexicon(path)
    assert [e.id for e in lex.entries] == ["a", "b", "c"] and len(lex.signs) == 1
    assert "gloss ΟΧΙ, symbol 1 (hamparend)" in str(lex.entries[1].error)
    assert lex.entries[2].error is not None


def test_one_bad_file_never_stops_a_folder(tmp_path):
    (tmp_path / "a.sigml").write_text("<sigml><hamgestural_sign gloss='JA'><sign_manual>"
                                      "<handconfig handshape='fist'/><nomotion/></sign_manual></hamgestural_sign></sigml>")
    (tmp_path / "b.sigml").write_text("<sigml>\n<hamgestural_sign gloss='NEE'>\n<sign_manual>\n</sigml>")
    lex = load_lexicon(tmp_path)
    assert [(e.id, e.sign is not None) for e in lex.entries] == [("a", True), ("b", False)]
    assert lex.lookup("ja")[0].sign.manual.items == (m.HandConfig(handshape="fist"), m.NoMotion())
    assert str(lex.entries[1].error.diagnostics[0].span).startswith(f"{tmp_path / 'b.sigml'}:4:")
