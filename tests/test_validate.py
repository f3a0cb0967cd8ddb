"""The H-Anim validator: golden cases per rule, the corpus's findings, our avatars, the `validate` command."""

from __future__ import annotations

import difflib
import os
from pathlib import Path

import pytest

from lxml import etree

from conftest import CORPUS, CORPUS_FILES, GALLERY, MODELS, ROOT
from step2vrml import compile_script
from step2vrml.avatar import names as N
from step2vrml.avatar.scene import Node, NodeList, Scene, Values
from step2vrml.avatar.validate import counts, validate_file, validate_scene
from step2vrml.avatar.vrml_reader import parse_vrml
from step2vrml.avatar.x3d_reader import parse_x3d
from step2vrml.cli import main
from step2vrml.commands.validate import finding_line
from step2vrml.diagnostics import StepError

CASES = ROOT / "tests" / "cases" / "validate"
CASE_FILES = sorted(p for p in CASES.iterdir() if p.suffix in (".wrl", ".x3d", ".x3dv"))
UPDATE = os.environ.get("STEP2VRML_UPDATE_GOLDEN") == "1"


def parse_case(path: Path) -> Scene:
    """Parse a case under its bare file name, so the golden output does not depend on the checkout's path."""
    if path.suffix == ".x3d":
        return parse_x3d(path.read_bytes(), path.name)
    return parse_vrml(path.read_text(encoding="utf-8"), path.name)


def render(findings, name: str) -> str:
    return "".join(finding_line(d, name) + "\n" for d in findings)


# ---------------------------------------------------------------- golden cases, one file per rule group

@pytest.mark.parametrize("case", CASE_FILES, ids=lambda p: p.name)
def test_case_matches_golden(case: Path):
    got = render(validate_scene(parse_case(case)), case.name)
    golden = case.with_name(case.name + ".out")
    if UPDATE:
        golden.write_text(got, encoding="utf-8")
        return
    assert golden.is_file(), f"no expected output {golden.name}; run with STEP2VRML_UPDATE_GOLDEN=1"
    expected = golden.read_text(encoding="utf-8")
    if got != expected:
        diff = difflib.unified_diff(expected.splitlines(True), got.splitlines(True), golden.name, "validator")
        pytest.fail("validator output differs from the golden file:\n" + "".join(diff))


@pytest.mark.parametrize("case", CASE_FILES, ids=lambda p: p.name)
def test_bad_cases_find_something_and_good_ones_nothing(case: Path):
    findings = validate_scene(parse_case(case))
    if case.name.startswith("ok_"):
        assert findings == []
    else:
        assert findings, f"{case.name} is meant to break a rule"


def test_every_golden_file_has_its_case():
    outs = {p.name[: -len(".out")] for p in CASES.glob("*.out")}
    assert outs == {p.name for p in CASE_FILES}


# ---------------------------------------------------------------- the corpus

# file -> (errors, warnings, messages that must appear). Measured and checked by reading the files:
# nancy's spine names (vl1, vc4) are standard 1.1 names; its one error is the torso segment 'l1'
# DEF'd as hanim_c7, and its viewpoints use "Front View"-style names. HAnimModelHandLeft puts the
# thumb's carpometacarpal joint under l_midcarpal_2 (2.0 hangs it on l_midcarpal_1) and names a
# segment 'l_wrist' on purpose. Humanoid1/Humanoid4 name their sites after the 2.0 feature points
# without the _pt suffix: every one of their warnings is that.
CORPUS_EXPECT = {
    "nancy/nancy.wrl": (1, 4, [
        "error: segment 'l1' has DEF name 'hanim_c7'; expected 'hanim_l1'",
        "warning: viewpoint 'Front View' is not an H-Anim viewpoint name",
        "did you mean 'Inclined_view'?",
    ]),
    "hier2x3d/HAnimModelHandLeft.x3d": (1, 1, [
        "error: joint 'l_carpometacarpal_1' hangs under 'l_midcarpal_2', but in the H-Anim hierarchy its "
        "nearest ancestor here is 'l_radiocarpal'",
        "warning: segment 'l_wrist' is not a standard H-Anim 2.0 name; joint 'l_radiocarpal' carries the "
        "segment 'l_carpal'",
    ]),
    "hier2x3d/Humanoid1.x3d": (0, 69, ["warning: site 'crotch' has no standard suffix"]),
    "hier2x3d/Humanoid2NoSegSite.x3dv": (0, 0, []),
    "hier2x3d/Humanoid4.x3d": (0, 92, ["warning: site 'l_asis' has no standard suffix"]),
}


def test_corpus_table_covers_the_corpus():
    assert {p.relative_to(CORPUS).as_posix() for p in CORPUS_FILES} == set(CORPUS_EXPECT)


@pytest.mark.parametrize("name", sorted(CORPUS_EXPECT))
def test_corpus_findings(name: str):
    errors, warnings, messages = CORPUS_EXPECT[name]
    findings = validate_file(CORPUS / name)
    lines = [f"{d.severity}: {d.message}" for d in findings]
    assert counts(findings) == (errors, warnings), "\n".join(lines)
    for expected in messages:
        assert any(expected in line for line in lines), f"missing: {expected}"
    assert all(d.span is not None and d.span.file == str(CORPUS / name) for d in findings)
    positions = [(d.span.line, d.span.column) for d in findings]
    assert positions == sorted(positions)


def test_nancy_spine_names_are_standard_and_site_warnings_are_all_suffixes():
    nancy = validate_file(CORPUS / "nancy" / "nancy.wrl")
    assert not any("joint 'vl1'" in d.message or "joint 'vc4'" in d.message for d in nancy)
    humanoid4 = validate_file(CORPUS / "hier2x3d" / "Humanoid4.x3d")
    assert all("has no standard suffix" in d.message for d in humanoid4 if d.severity == "warning")


# ---------------------------------------------------------------- our own avatars

SHIPPED = sorted(MODELS.glob("*.wrl")) + sorted(MODELS.glob("*.x3d"))


def test_shipped_avatars_exist_in_both_encodings():
    stems = {p.stem for p in SHIPPED}
    assert {"default", "second", "loa1"} <= stems
    assert all((MODELS / f"{s}.wrl").is_file() and (MODELS / f"{s}.x3d").is_file() for s in stems)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_avatars_have_no_errors(path: Path):
    findings = validate_file(path)
    errors = [finding_line(d, path.name) for d in findings if d.severity == "error"]
    assert not errors, "\n".join(errors)


# ---------------------------------------------------------------- 1.1 names in an X3D humanoid: one warning per kind

# shipped X3D avatar -> (joints, segments) spelled the H-Anim 1.1 way, measured (the 2.0 spelling differs)
FOREIGN_11 = {"default.x3d": (49, 48), "second.x3d": (49, 48), "loa1.x3d": (5, 4)}


def _spelled_11(path: Path, element: str, table: dict) -> int:
    """How many of the file's joints (segments) carry a 1.1-only name, counted straight from the XML."""
    only_11, only_20 = set(table["1.1"]), set(table["2.0"])
    names = [e.get("name") for e in etree.parse(str(path)).iter(element) if e.get("name")]
    return sum(1 for n in names if n in only_11 - only_20)


@pytest.mark.parametrize("name", sorted(FOREIGN_11))
def test_shipped_x3d_avatars_get_one_warning_per_kind_for_their_11_names(name: str):
    path = MODELS / name
    joints, segments = FOREIGN_11[name]
    assert _spelled_11(path, "HAnimJoint", {"1.1": N.PARENTS_11, "2.0": N.PARENTS_20}) == joints
    assert _spelled_11(path, "HAnimSegment", {"1.1": N.SEGMENTS_11.values(),
                                              "2.0": N.SEGMENTS_20.values()}) == segments
    findings = validate_file(path)
    assert counts(findings) == (0, 2), "\n".join(d.message for d in findings)
    joint, segment = (d.message for d in findings)
    assert f"uses H-Anim 1.1 joint names for {joints} joints (HumanoidRoot, l_ankle, " in joint
    assert "X3D 4.0 HAnim expects the 2.0 names (humanoid_root, l_talocrural, " in joint
    assert f"uses H-Anim 1.1 segment names for {segments} segments (l_hindfoot, " in segment
    assert all(m.endswith(": scripts work either way") for m in (joint, segment))
    assert all(d.span.line == findings[0].span.line for d in findings)  # on the humanoid


def test_joints_without_a_20_equivalent_are_named_in_the_summary():
    joint = validate_file(MODELS / "default.x3d")[0].message
    assert "; 6 of them have no 2.0 equivalent (l_subtalar, l_midtarsal, l_metatarsal, ...; " in joint


def test_an_x3d_file_compiled_from_vrml97_gets_the_summary_not_one_line_per_joint():
    text = compile_script(GALLERY / "body" / "walk.step", str(CORPUS / "nancy" / "nancy.wrl"), format="x3d")
    findings = validate_scene(parse_x3d(text.encode("utf-8"), "nancy.x3d"))
    foreign = [d for d in findings if "H-Anim 1.1 name" in d.message or "uses H-Anim 1.1" in d.message]
    assert [d.message.split(" (")[0] for d in foreign] == [
        "humanoid 'nancy' uses H-Anim 1.1 joint names for 5 joints",
        "humanoid 'nancy' uses H-Anim 1.1 segment names for 4 segments",
    ]


def test_a_lone_other_version_name_and_nonstandard_names_keep_their_own_line():
    lines = (CASES / "x3d_structure.x3d.out").read_text(encoding="utf-8").splitlines()
    assert "x3d_structure.x3d:21:13: warning: segment 'l_hindfoot' is an H-Anim 1.1 name; " \
           "H-Anim 2.0 calls it 'l_talus'" in lines
    names = render(validate_scene(parse_case(CASES / "names.wrl")), "names.wrl")
    assert "joint 'l_sholder' is not a standard H-Anim 1.1 name; did you mean 'l_shoulder'?" in names
    assert "humanoid 'case' uses H-Anim 2.0 joint names for 2 joints (l_radiocarpal); " in names


# ---------------------------------------------------------------- the API on its own

def test_scene_without_humanoid_and_in_memory_scene_without_spans():
    assert [(d.severity, d.span.line) for d in validate_scene(Scene("vrml97"))] == [("error", 1)]
    joint = Node("HAnimJoint", {"name": Values(["humanoid_root"])})  # no DEF, not listed, no spans
    humanoid = Node("HAnimHumanoid", {"name": Values(["m"]), "version": Values(["2.0"]),
                                      "skeleton": NodeList([joint])})
    findings = validate_scene(Scene("x3d", [humanoid], version="4.0"))
    assert [d.message for d in findings] == [
        "joint 'humanoid_root' has no DEF name; expected 'hanim_humanoid_root' "
        "(the humanoid's prefix plus its name)",
        "the humanoid's joints field is empty; it must list the joint of its body",
    ]
    assert all(d.span is None for d in findings)


def test_findings_are_deterministic():
    scene = parse_case(CASES / "names.wrl")
    assert validate_scene(scene) == validate_scene(scene)


def test_validate_file_raises_step_error_for_unreadable_files(tmp_path: Path):
    with pytest.raises(StepError, match="no such file"):
        validate_file(tmp_path / "missing.wrl")
    broken = tmp_path / "broken.wrl"
    broken.write_text("#VRML V2.0 utf8\nTransform { children [\n", encoding="utf-8")
    with pytest.raises(StepError) as caught:
        validate_file(broken)
    assert caught.value.diagnostics[0].span.file == str(broken)


# ---------------------------------------------------------------- the command

def test_cli_clean_file_exits_0(capsys):
    assert main(["validate", str(CASES / "ok_minimal.wrl")]) == 0
    out, err = capsys.readouterr()
    assert out == ""
    assert err.strip() == f"{CASES / 'ok_minimal.wrl'}: 0 errors, 0 warnings"


def test_cli_warnings_only_exit_0_and_quiet_hides_them(capsys):
    path = str(CORPUS / "hier2x3d" / "Humanoid1.x3d")
    assert main(["validate", path]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 69 and all(line.startswith(path + ":") for line in out.splitlines())
    assert "0 errors, 69 warnings" in err
    assert main(["validate", "--quiet", path]) == 0
    out, err = capsys.readouterr()
    assert out == "" and "0 errors, 69 warnings" in err


def test_cli_conformance_errors_exit_1_one_line_each(capsys):
    path = CASES / "def_names.wrl"
    assert main(["validate", str(path)]) == 1
    out, err = capsys.readouterr()
    expected = (CASES / "def_names.wrl.out").read_text(encoding="utf-8").replace("def_names.wrl:", f"{path}:")
    assert out == expected
    assert err.strip() == f"{path}: 5 errors, 0 warnings"


def test_cli_unreadable_file_exits_2_and_worst_status_wins(tmp_path: Path, capsys):
    broken = tmp_path / "broken.wrl"
    broken.write_text("#VRML V2.0 utf8\nTransform { children [ Shape { ] }\n", encoding="utf-8")
    assert main(["validate", str(broken)]) == 2
    out, err = capsys.readouterr()
    assert out.startswith(f"{broken}:2:") and ": error: " in out
    assert "cannot be read or parsed" in err
    files = [str(CASES / "ok_minimal.wrl"), str(CASES / "def_names.wrl"), str(tmp_path / "missing.x3d")]
    assert main(["validate", *files]) == 2
    assert main(["validate", *files[:2]]) == 1


def test_cli_accepts_a_shipped_avatar_name(capsys):
    assert main(["validate", "loa1"]) == 0
    assert "loa1: 0 errors" in capsys.readouterr().err
