"""Tests of the static checker (step2vrml.check) and of `step2vrml check`: every diagnostic at once, exit 0/2."""

from __future__ import annotations

import pytest

from conftest import GALLERY
from step2vrml.avatar.loader import load_avatar
from step2vrml.check import check
from step2vrml.cli import main
from step2vrml.resources import STDLIB_DIR
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse


def diagnostics(text: str, humanoid=None, stdlib: bool = True) -> list[str]:
    program = parse(text, "c.step")
    found = check(program, humanoid, library=stdlib_programs() if stdlib else ())
    return [f"{d.span.line}:{d.span.column}: {d.severity}: {d.message}" if d.span else f"{d.severity}: {d.message}"
            for d in found]


# (script, the diagnostics expected, in order)
CASES = [
    ("turn(h, l_shoulder, front, fast).", []),
    ("walk_forward(h, 0.7, 4), touch(h, position(0.2, 1.2, 0.3), l).", []),
    ("wait(fast), walk_forwrd(h, 0.7, 3).",
     ["1:13: error: unknown action 'walk_forwrd/3'; did you mean 'walk_forward/3'?"]),
    ("walk_forwrd(h, 0.7, 3).",
     ["1:1: warning: 'walk_forwrd(h, 0.7, 3)' is read as a fact: no action is called 'walk_forwrd/3'; "
      "did you mean 'walk_forward/3'?"]),
    ("turn(h, l_shoulder, front).",
     ["1:1: error: 'turn' takes 4 arguments, not 3: turn(Humanoid, Joint, Direction, Duration)"]),
    ("wait(fast), walk_forward(h, 0.7).",
     ["1:13: error: script 'walk_forward' is not defined with 2 arguments (defined: walk_forward/3)"]),
    ("turn(h, l_sholder, front, fast).", ["1:9: error: unknown joint 'l_sholder'; did you mean 'l_shoulder'?"]),
    ("turn(h, l_shoulder, frnt, fast).", ["1:21: error: unknown direction 'frnt'; did you mean 'front'?"]),
    ("turn(h, l_shoulder, front, fst).", ["1:28: error: unknown duration 'fst'; did you mean 'fast'?"]),
    ("turn(h, l_shoulder, front, time(2, secnd)).",
     ["1:36: error: unknown time unit 'secnd'; did you mean 'second'?"]),
    ("wait(-2).", ["1:6: error: a duration cannot be negative (-2 beats)"]),
    ("wait(soon).", ["1:6: error: unknown duration 'soon'"]),
    ("turn(h, l_shoulder, towards(1), fast).",
     ["1:21: error: expected a direction word (front, left_front2, ...) or rotation(X, Y, Z, Angle) in turn, "
      "not 'towards(1)'"]),
    ("move(h, l_wrist, front, fast).",
     ["1:1: warning: only the whole body or HumanoidRoot can be moved; 'l_wrist' is not translated"]),
    ("move(h, root, up, fast), move(h, 'HumanoidRoot', increment(0, 1, 0), fast).", []),
    ("turn(h, l_shoulder, rotation(1, 0, 0, A), fast).",
     ["1:39: error: variable 'A' is not bound when the rotation of turn is used"]),
    ("do(A is 1), turn(h, l_shoulder, rotation(1, 0, 0, A), fast).", []),
    ("get_upperarm_length(h, L), turn(h, l_shoulder, rotation(1, 0, 0, L), fast).", []),
    ("turn(h, J, front, fast).", ["1:9: error: variable 'J' is not bound when the joint of turn is used"]),
    ("wait(T), repeat(wait(fast), N).",
     ["1:6: error: variable 'T' is not bound when the duration of wait is used",
      "1:29: error: variable 'N' is not bound when the count of repeat is used"]),
    ("turn(h, l_shoulder, front, _).",
     ["1:28: error: variable the anonymous variable '_' is not bound when the duration of turn is used"]),
    ("do(getPositon(h, X, Y, Z)).", ["1:4: error: unknown predicate 'getPositon/4'; did you mean 'getPosition/4'?"]),
    ("test((getPosition(h, X, _, _), X > 1 ; fial)).",
     ["1:40: error: unknown predicate 'fial/0'; did you mean 'fail/0'?"]),
    ("do(nod(h)).", ["1:4: error: 'nod/1' is an action, not a predicate: run it as an action, not inside a goal"]),
    ("object(ball, here).", ["1:14: error: an object is declared as object(Name, position(X, Y, Z)), not with 'here'"]),
    ("wait(fast), 42.", ["1:13: error: '42' is not an action"]),
    ("seq([wait(fast) | T]).", ["1:19: error: variable 'T' is not bound when the list of actions is used"]),
    ("par_turn(h, [body_direction(l_elbw, front), body_direction(r_elbow, upp)], fast).",
     ["1:29: error: unknown joint 'l_elbw'; did you mean 'l_elbow'?",
      "1:69: error: unknown direction 'upp'; did you mean 'up'?"]),
    ("if_then_else(X > 1, wait(fast), wait(slow)).", []),
    ("choice([turn(h, l_shoulder, front, fast), turn(h, l_elbw, front, fast)]).",
     ["1:51: error: unknown joint 'l_elbw'; did you mean 'l_elbow'?"]),
    ("script(wave_twice(H), Action) :-\n"
     "    Action = repeat(seq([turn(H, r_elbow, left_up, fast), turn(H, r_elbw, up, fst)]), 2).\n"
     "wave_twice(h).",
     ["2:67: error: unknown joint 'r_elbw'; did you mean 'r_elbow'?",
      "2:79: error: unknown duration 'fst'; did you mean 'fast'?"]),
    ("script(calc(H), Action) :-\n    Action = turn(H, l_shoulder, rotation(1, 0, 0, Q), fast).",
     ["2:52: error: variable 'Q' is not bound when the rotation of turn is used"]),
    ("script(calc(H, Q), Action) :- Action = turn(H, l_shoulder, rotation(1, 0, 0, Q), fast).", []),
    ("script(calc(H), Action) :- Q is 1, Action = turn(H, l_shoulder, rotation(1, 0, 0, Q), fast).", []),
    ("script(calc(H), seq([wait(fst)])).", ["1:27: error: unknown duration 'fst'; did you mean 'fast'?"]),
    ("helper(X) :- getPositon(X, _, _, _).",
     ["1:14: error: unknown predicate 'getPositon/4'; did you mean 'getPosition/4'?"]),
    ("turn(h, left_arm, front, fast), turn(h, l_radiocarpal, front, fast).", []),
]


@pytest.mark.parametrize("text, expected", CASES, ids=[c[0][:40] for c in CASES])
def test_check_cases(text, expected):
    got = diagnostics(text)
    assert [g.split("\nnote:")[0] for g in got] == expected


def test_all_diagnostics_at_once():
    text = ("walk_forwrd(h, 0.7, 3), turn(h, l_shoulder, frnt, time(2, secnd)),\n"
            "turn(h, l_shoulder, front), turn(h, r_elbw, up, fst).")
    got = diagnostics(text)
    assert len(got) == 6 and all(": error: " in g for g in got)
    assert [g.split(":")[0] for g in got] == ["1", "1", "1", "2", "2", "2"]


def test_an_avatar_turns_missing_standard_joints_into_warnings():
    loa1 = load_avatar("loa1")[1][0]
    got = diagnostics("turn(h, l_index1, front, fast), turn(h, l_indx1, front, fast).", loa1)
    assert got[0] == "1:9: warning: the avatar 'step2vrml_loa1' has no joint 'l_index1'; the action only takes its time"
    assert got[1].startswith("1:41: error: unknown joint 'l_indx1'")
    assert diagnostics("turn(h, l_index1, front, fast).") == []  # without an avatar: a standard name is fine


def test_stdlib_and_gallery_check_clean():
    default = load_avatar("default")[1][0]
    ours = [STDLIB_DIR / "*.step", GALLERY / "body" / "*.step", GALLERY / "thesis" / "*.step"]
    for path in [p for pattern in ours for p in sorted(pattern.parent.glob(pattern.name))]:
        program = parse(path.read_text(encoding="utf-8"), str(path))
        assert check(program, default, library=stdlib_programs()) == [], path


# ---------------------------------------------------------------- the command


def test_command_ok(tmp_path, capsys):
    script = tmp_path / "ok.step"
    script.write_text("walk_forward(h, 0.7, 2).\n")
    assert main(["check", str(script)]) == 0
    assert capsys.readouterr().err.strip().endswith("ok.step: ok")


def test_command_reports_everything_and_exits_2(tmp_path, capsys):
    script = tmp_path / "bad.step"
    script.write_text("turn(h, l_sholder, front, fst),\nmove(h, l_wrist, up, fast).\n")
    assert main(["check", str(script), "default"]) == 2
    err = capsys.readouterr().err
    assert f"{script}:1:9: error: unknown joint 'l_sholder'; did you mean 'l_shoulder'?" in err
    assert "    turn(h, l_sholder, front, fst)," in err and "            ^~~~~~~~~" in err
    assert f"{script}:1:27: error: unknown duration 'fst'" in err
    assert f"{script}:2:1: warning: only the whole body" in err
    assert err.strip().endswith("bad.step: 2 errors, 1 warning")


def test_command_warnings_only_exit_0(tmp_path, capsys):
    script = tmp_path / "warn.step"
    script.write_text("turn(h, l_index1, front, fast).\n")
    assert main(["check", str(script), "loa1"]) == 0
    assert "warning: the avatar 'step2vrml_loa1' has no joint 'l_index1'" in capsys.readouterr().err


def test_command_syntax_error_and_missing_file(tmp_path, capsys):
    script = tmp_path / "syntax.step"
    script.write_text("turn(h, l_shoulder, front, fast)\n")
    assert main(["check", str(script)]) == 2
    assert "error:" in capsys.readouterr().err
    assert main(["check", str(tmp_path / "none.step")]) == 2
    assert "cannot read script" in capsys.readouterr().err


def test_command_no_stdlib_and_include(tmp_path, capsys):
    script = tmp_path / "s.step"
    script.write_text("salute(h), nod(h).\n")
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "salute.step").write_text("script(salute(H), A) :- A = turn(H, r_shoulder, right_up, fast).\n")
    assert main(["check", str(script), "-I", str(lib)]) == 0
    capsys.readouterr()
    assert main(["check", str(script), "--no-stdlib", "-I", str(lib)]) == 2
    assert "unknown action 'nod/1'" in capsys.readouterr().err


# ---------------------------------------------------------------- a cast


CAST_SCRIPT = "turn(anna, l_index1, front, fast),\nturn(nicos, r_elbw, up, fast),\nturn(H, r_elbow, up, fast).\n"


@pytest.mark.parametrize("cast", [["-a", "anna=loa1", "-a", "nikos=default"], ["--scene", "{scene}"]])
def test_command_checks_each_action_against_the_member_it_names(tmp_path, capsys, cast):
    script = tmp_path / "cast.step"
    script.write_text(CAST_SCRIPT)
    scene = tmp_path / "cast.toml"
    scene.write_text('[[humanoid]]\nname = "anna"\navatar = "loa1"\n\n'
                     '[[humanoid]]\nname = "nikos"\navatar = "default"\nposition = [1, 0, 0]\n')
    assert main(["check", str(script), *(a.format(scene=scene) for a in cast)]) == 2
    err = capsys.readouterr().err
    # anna is loa1 (no fingers): a warning; nicos is a typo for a member; the joint is checked anyway
    assert f"{script}:1:12: warning: the avatar 'step2vrml_loa1' has no joint 'l_index1'" in err
    assert f"{script}:2:6: error: unknown humanoid 'nicos'; did you mean 'nikos'?" in err
    assert "note: the cast: anna, nikos" in err
    assert f"{script}:2:13: error: unknown joint 'r_elbw'; did you mean 'r_elbow'?" in err
    assert f"{script}:3:6: error: variable 'H' is not bound when the humanoid of turn is used" in err
    assert err.strip().endswith("cast.step: 3 errors, 1 warning")


def test_command_one_avatar_ignores_the_humanoid_argument(tmp_path, capsys):
    script = tmp_path / "one.step"
    script.write_text("turn(anybody, r_elbow, up, fast).\n")
    assert main(["check", str(script), "-a", "default"]) == 0
    assert main(["check", str(script), "default", "-a", "default"]) == 2
    assert "the avatar is given twice" in capsys.readouterr().err
