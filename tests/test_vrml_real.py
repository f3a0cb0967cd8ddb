"""Small real-world-shaped VRML97 / ClassicVRML (and X3D XML) files (tests/cases/vrml-real) read as the browsers read them: golden findings per file.

Each file is written from the VRML97 / X3D specifications to cover one
corner: PROTO/EXTERNPROTO, Script and ROUTE, IMPORT/EXPORT, Inline, DEF/USE,
and what the established readers (castle's view3dscene and tovrmlx3d, X_ITE)
warn about and read past. `<file>.out` holds the reader's warnings, or its
one error, as the command line prints them (`ok` when there is nothing to
say). STEP2VRML_UPDATE_GOLDEN=1 rewrites them.
"""

from __future__ import annotations

import difflib
import os
from pathlib import Path

import pytest

from conftest import ROOT
from step2vrml.avatar.loader import load_scene
from step2vrml.avatar.vrml_writer import write_vrml
from step2vrml.diagnostics import StepError, format_diagnostic

CASES = ROOT / "tests" / "cases" / "vrml-real"
FILES = sorted(p for p in CASES.iterdir() if p.suffix in (".wrl", ".x3dv", ".x3d"))
UPDATE = os.environ.get("STEP2VRML_UPDATE_GOLDEN") == "1"


def _read(path: Path) -> tuple[str, object]:
    try:
        scene = load_scene(path.relative_to(ROOT))
    except StepError as err:
        return "\n".join(format_diagnostic(d) for d in err.diagnostics) + "\n", None
    return "".join(format_diagnostic(w) + "\n" for w in scene.warnings) or "ok\n", scene


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_case_reads_as_its_golden_says(path: Path, monkeypatch):
    monkeypatch.chdir(ROOT)  # file names in the messages relative to the checkout
    got, scene = _read(path)
    golden = path.with_name(path.name + ".out")
    if UPDATE:
        golden.write_text(got, encoding="utf-8")
        return
    expected = golden.read_text(encoding="utf-8")
    assert got == expected, "".join(difflib.unified_diff(expected.splitlines(True), got.splitlines(True)))
    if scene is not None and path.suffix != ".x3d":  # read, written, read again: the same, no warnings
        again = load_vrml_text(write_vrml(scene), path.suffix)
        assert again == scene and again.warnings == []


def load_vrml_text(text: str, suffix: str):
    from step2vrml.avatar.vrml_reader import parse_vrml

    return parse_vrml(text, f"again{suffix}")


def test_every_case_has_a_golden_file():
    assert {p.name + ".out" for p in FILES} == {p.name for p in CASES.glob("*.out")}
