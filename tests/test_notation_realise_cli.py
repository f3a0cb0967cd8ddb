"""`step2vrml notation`: a HamNoSys string, a .sigml file or a lexicon entry in; an animation file, the STEP script or the lexicon report out; bad input is one diagnostic and exit 2."""

from __future__ import annotations

import json
import shutil

from conftest import SHARED

from step2vrml.cli import main

NGT = SHARED / "sign-notation" / "ngt-sigml"
STRING = "hamsymmlr hamflathand hamextfingerol hampalml hamchest hammover"


def test_a_hamnosys_string_prints_its_readable_script(capsys):
    assert main(["notation", STRING, "-a", "default", "--format", "step"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("% step2vrml notation") and "ham_place(h, left," in out and "% hammover" in out


def test_a_sigml_file_compiles_to_x3d_and_the_script_compiles_alone(tmp_path, capsys):
    target = tmp_path / "een.x3d"
    assert main(["notation", str(NGT / "1.sigml"), "-a", "second", "-o", str(target)]) == 0
    assert "OrientationInterpolator" in target.read_text(encoding="utf-8")
    script = tmp_path / "een.step"
    assert main(["notation", str(NGT / "1.sigml"), "-a", "second", "-o", str(script)]) == 0
    assert main([str(script), "second", "-o", str(tmp_path / "again.x3d")]) == 0
    assert "OrientationInterpolator" in (tmp_path / "again.x3d").read_text(encoding="utf-8")


def test_a_lexicon_needs_a_gloss_and_suggests_one(tmp_path, capsys):
    folder = tmp_path / "lex"
    folder.mkdir()
    for name in ("1.sigml", "11.sigml"):
        shutil.copy(NGT / name, folder / name)
    assert main(["notation", str(folder), "--format", "step"]) == 2
    assert "--gloss" in capsys.readouterr().err
    assert main(["notation", str(folder), "--gloss", "EEN_l", "--format", "step"]) == 2
    assert "did you mean" in capsys.readouterr().err
    assert main(["notation", str(folder), "--gloss", "EEN_1", "--format", "step"]) == 0
    assert "EEN_1" in capsys.readouterr().out


def test_the_report_counts_full_partial_failed_and_dropped_symbols(tmp_path, capsys):
    folder = tmp_path / "lex"
    folder.mkdir()
    for name in ("1.sigml", "11.sigml", "13.sigml"):
        shutil.copy(NGT / name, folder / name)
    (folder / "bad.sigml").write_text("<sigml><hamgestural_sign", encoding="utf-8")
    assert main(["notation", "--report", str(folder), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["entries"] == 4 and rep["failed"] == 1
    assert rep["full"] + rep["partial"] == 3
    assert set(rep) == {"entries", "full", "partial", "failed", "dropped"}
    assert main(["notation", "--report", str(folder)]) == 0
    assert "4 entries:" in capsys.readouterr().out


def test_an_unknown_symbol_is_one_located_diagnostic(capsys):
    assert main(["notation", "hamflathand hamextfingerq", "--format", "step"]) == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err
