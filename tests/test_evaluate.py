"""Tests of the evaluator: golden cases (tests/cases/eval), geometry by forward kinematics, semantics, properties.

A case is tests/cases/eval/NAME.step. With a NAME.err beside it, evaluating
it must raise StepError whose formatted diagnostics are exactly that file;
otherwise its Animation, as JSON rounded to 4 decimals, must equal
tests/golden/eval/NAME.json. `% options: key=value ...` lines in a case set
evaluate()'s arguments (avatar, entry, seed, tempo, strict, object=NAME=X,Y,Z,
and any Limits field). STEP2VRML_UPDATE_GOLDEN=1 rewrites the expected files.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import CORPUS, MODELS, ROOT
from step2vrml.avatar.loader import load_avatar
from step2vrml.diagnostics import StepError, format_diagnostic
from step2vrml.evaluate import evaluate
from step2vrml.operators import OPERATORS
from step2vrml.actions import PRIMITIVES
from step2vrml.gaits import PRIMITIVES as GAIT_PRIMITIVES
from step2vrml.motion import quat
from step2vrml.motion.directions import BASE_DIRECTIONS, DIRECTION_NAMES, direction
from step2vrml.motion.kinematics import segment_direction
from step2vrml.step.engine import Limits
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse
from step2vrml.step.vocabulary import VOCABULARY

CASES = ROOT / "tests" / "cases" / "eval"
GOLDEN = ROOT / "tests" / "golden" / "eval"
UPDATE = os.environ.get("STEP2VRML_UPDATE_GOLDEN") == "1"
CASE_FILES = sorted(CASES.glob("*.step"))


def avatar_source() -> str:
    """The shipped default avatar, or the corpus's Humanoid4 (2.0 names, full hands) before it exists."""
    default = MODELS / "default.wrl"
    return str(default) if default.exists() else str(CORPUS / "hier2x3d" / "Humanoid4.x3d")


_AVATARS: dict[str, object] = {}


def avatar(name: str | None = None):
    key = name or avatar_source()
    if key not in _AVATARS:
        _AVATARS[key] = load_avatar(key)[1][0]
    return _AVATARS[key]


@pytest.fixture(scope="module")
def humanoid():
    return avatar()


def run(text: str, humanoid=None, *, stdlib: bool = True, filename: str = "test.step", **kw):
    program = parse(text, filename)
    return evaluate(program, humanoid or avatar(), library=stdlib_programs() if stdlib else (), **kw)


# ---------------------------------------------------------------- golden cases


def _r(x) -> float:
    return round(float(x), 4) + 0.0  # + 0.0 turns -0.0 into 0.0


def _track(tr, field: str):
    if tr is None:
        return None
    return {"times": [_r(t) for t in tr.times], field: [[_r(v) for v in row] for row in getattr(tr, field)]}


def animation_json(anim) -> dict:
    return {
        "duration": _r(anim.duration),
        "name": anim.name,
        "keys_before_reduction": anim.keys_before_reduction,
        "tracks": {n: _track(t, "rotations") for n, t in sorted(anim.tracks.items())},
        "translation": _track(anim.translation, "positions"),
        "root_translation": _track(anim.root_translation, "positions"),
        "body_rotation": _track(anim.body_rotation, "rotations"),
        "captions": [{"start": _r(c.start), "end": _r(c.end), "text": c.text} for c in anim.captions],
        "objects": {n: _track(t, "positions") for n, t in anim.objects.items()},
        "warnings": [format_diagnostic(w) for w in anim.warnings],
    }


def _options(text: str) -> dict:
    """evaluate() keyword arguments from the case's `% options:` lines."""
    kw: dict = {}
    limits: dict = {}
    fields = {f.name: f.type for f in dataclasses.fields(Limits)}
    for line in text.splitlines():
        if not line.startswith("% options:"):
            continue
        for item in line.split(":", 1)[1].split():
            key, value = item.split("=", 1)
            if key == "avatar":
                kw["humanoid"] = avatar(value)
            elif key == "entry":
                kw["entry"] = value
            elif key in ("seed",):
                kw[key] = int(value)
            elif key == "tempo":
                kw[key] = float(value)
            elif key == "strict":
                kw[key] = value == "1"
            elif key == "object":
                name, xyz = value.split("=")
                kw.setdefault("objects", {})[name] = tuple(float(v) for v in xyz.split(","))
            elif key in fields:
                limits[key] = float(value) if key == "max_duration_s" else int(value)
            else:
                raise AssertionError(f"unknown case option {key!r}")
    if limits:
        kw["limits"] = Limits(**limits)
    return kw


def _compare(expected_path: Path, actual: str) -> None:
    if UPDATE:
        expected_path.write_text(actual, encoding="utf-8")
        return
    if not expected_path.exists():
        pytest.fail(f"{expected_path} is missing; run with STEP2VRML_UPDATE_GOLDEN=1 to create it")
    expected = expected_path.read_text(encoding="utf-8")
    if expected != actual:
        diff = "".join(difflib.unified_diff(expected.splitlines(True), actual.splitlines(True),
                                            str(expected_path), "actual"))
        pytest.fail(f"{expected_path.name} differs:\n{diff}")


@pytest.mark.parametrize("case", CASE_FILES, ids=[p.stem for p in CASE_FILES])
def test_case(case: Path):
    text = case.read_text(encoding="utf-8")
    rel = str(case.relative_to(ROOT))
    err_path = case.with_suffix(".err")
    kw = _options(text)
    try:
        anim = run(text, filename=rel, **kw)
    except StepError as err:
        if not err_path.exists():
            pytest.fail("unexpected error:\n" + "\n".join(format_diagnostic(d) for d in err.diagnostics))
        _compare(err_path, "\n".join(format_diagnostic(d) for d in err.diagnostics) + "\n")
        return
    if err_path.exists():
        pytest.fail(f"{case.name} should fail as {err_path.name} says, but it evaluated")
    _compare(GOLDEN / f"{case.stem}.json", json.dumps(animation_json(anim), indent=1) + "\n")


def test_every_golden_has_a_case():
    stems = {p.stem for p in CASE_FILES}
    assert sorted(p.stem for p in GOLDEN.glob("*.json") if p.stem not in stems) == []


# ---------------------------------------------------------------- the vocabulary table


def test_every_form_has_a_handler_and_back():
    handlers = {**PRIMITIVES, **GAIT_PRIMITIVES, **OPERATORS}
    assert set(handlers) == set(VOCABULARY)


# ---------------------------------------------------------------- geometry (forward kinematics)


def _final_pose(anim) -> dict:
    return {name: track.rotations[-1] for name, track in anim.tracks.items()}


def _angle_deg(u, v) -> float:
    u = np.asarray(u) / np.linalg.norm(u)
    v = np.asarray(v) / np.linalg.norm(v)
    return math.degrees(math.acos(max(-1.0, min(1.0, float(np.dot(u, v))))))


def test_left_shoulder_front_points_the_upper_arm_forward(humanoid):
    anim = run("turn(h, l_shoulder, front, fast).", humanoid, stdlib=False)
    j = humanoid.joint("l_shoulder").name
    assert _angle_deg(segment_direction(humanoid, _final_pose(anim), j), (0, 0, 1)) < 0.5


@pytest.mark.parametrize("joint", ["l_shoulder", "r_elbow", "l_hip", "r_knee"])
def test_every_named_direction_points_the_segment(humanoid, joint):
    """Each of the 26 directions (and the interpolated ones of two words) from rest, within 0.5 degree."""
    j = humanoid.joint(joint).name
    names = list(BASE_DIRECTIONS) + [n for n in DIRECTION_NAMES if n.endswith("2") and n.count("_") == 1][:12]
    for name in names:
        anim = run(f"turn(h, {joint}, {name}, fast).", humanoid, stdlib=False)
        got = segment_direction(humanoid, _final_pose(anim), j)
        assert _angle_deg(got, direction(name)) < 0.5, (joint, name)


def test_child_direction_composes_with_the_parent(humanoid):
    """Thesis 2.3.1.2: shoulder front, then elbow front: the forearm points up."""
    anim = run("turn(h, l_shoulder, front, fast), turn(h, l_elbow, front, fast).", humanoid, stdlib=False)
    pose = _final_pose(anim)
    forearm = segment_direction(humanoid, pose, humanoid.joint("l_elbow").name)
    # exactly: the elbow's 'front' turned by the shoulder's rotation (ancestors compose on top)
    expected = quat.rotate(pose[humanoid.joint("l_shoulder").name], (0, 0, 1))
    assert _angle_deg(forearm, expected) < 0.5
    # and so about up: the avatar's upper arm hangs a few degrees back of vertical at rest
    assert _angle_deg(forearm, (0, 1, 0)) < 8.0


def test_rotation_is_the_local_axis_angle(humanoid):
    anim = run("turn(h, r_elbow, rotation(1, 0, 0, -1.5708), fast).", humanoid, stdlib=False)
    q = anim.tracks[humanoid.joint("r_elbow").name].rotations[-1]
    assert quat.angle_between(q, quat.from_axis_angle((1, 0, 0), -1.5708)) < 1e-6


def test_turn_body_faces_the_direction(humanoid):
    anim = run("turn_body(h, left_back, fast).", humanoid, stdlib=False)
    front = quat.rotate(anim.body_rotation.rotations[-1], (0, 0, 1))
    assert _angle_deg(front, (1, 0, -1)) < 0.5


def test_move_body_front_follows_the_facing(humanoid):
    anim = run("turn_body(h, left, fast), move_body(h, front, fast).", humanoid, stdlib=False)
    assert np.allclose(anim.translation.positions[-1], (0.7, 0, 0), atol=1e-6)


# ---------------------------------------------------------------- timing and easing


def test_turn_is_eased_and_reduced(humanoid):
    anim = run("turn(h, l_shoulder, front, fast).", humanoid, stdlib=False)
    track = anim.tracks[humanoid.joint("l_shoulder").name]
    assert track.times[0] == 0 and track.times[-1] == pytest.approx(1.0)
    assert len(track.times) < anim.keys_before_reduction
    # ease-in: after 10% of the time the joint has turned much less than 10% of the way
    q = track.rotations
    total = quat.angle_between(q[0], q[-1])
    i = int(np.searchsorted(track.times, 0.1))
    assert quat.angle_between(q[0], q[i]) < 0.05 * total


@pytest.mark.parametrize("duration, seconds", [
    ("very_fast", 0.5), ("fast", 1.0), ("intermedium", 2.0), ("normal", 2.0), ("slow", 3.0),
    ("very_slow", 5.0), ("2", 2.0), ("0.25", 0.25), ("time(2, second)", 2.0), ("time(2, seconds)", 2.0),
    ("time(300, millisecond)", 0.3), ("time(300, ms)", 0.3), ("time(3, beat)", 3.0), ("1 + 1", 2.0),
])
def test_duration_forms(humanoid, duration, seconds):
    anim = run(f"turn(h, l_shoulder, front, {duration}).", humanoid, stdlib=False)
    assert anim.duration == pytest.approx(seconds)


@pytest.mark.parametrize("script, cli, seconds", [
    ("wait(fast).", 120, 0.5),
    ("wait(time(1, second)).", 120, 1.0),
    ("set_tempo(120), wait(fast).", None, 0.5),
    ("set_tempo(120), wait(slow).", 120, 0.75),
    ("wait(time(2, beat)).", 30, 4.0),
])
def test_tempo(humanoid, script, cli, seconds):
    assert run(script, humanoid, stdlib=False, tempo=cli).duration == pytest.approx(seconds)


# ---------------------------------------------------------------- semantics


def test_bindings_flow_to_later_actions(humanoid):
    anim = run("do(A is 0.5), turn(h, l_shoulder, rotation(1, 0, 0, A), fast).", humanoid, stdlib=False)
    _, angle = quat.to_axis_angle(anim.tracks[humanoid.joint("l_shoulder").name].rotations[-1])
    assert angle == pytest.approx(0.5)


def test_repeat_gives_each_iteration_fresh_variables(humanoid):
    src = "do(setPosition(ball, 0, 0, 0)), repeat(seq([do(getPosition(h, _, _, Z)), do(W is Z + 1), " \
          "move(h, position(0, 0, W), fast)]), 3)."
    anim = run(src, humanoid, stdlib=False, objects={"ball": (0, 0, 0)})
    assert anim.translation.positions[-1][2] == pytest.approx(3.0)


def test_disjunct_takes_back_a_failed_branch(humanoid):
    anim = run("disjunct([seq([turn(h, l_shoulder, up, fast), test(fail)]), wait(fast)]).", humanoid,
               stdlib=False)
    assert anim.tracks == {} and anim.duration == pytest.approx(1.0)


def test_choice_is_seeded(humanoid):
    src = "repeat(choice([turn(h, l_shoulder, front, fast), turn(h, l_shoulder, up, fast), " \
          "turn(h, l_shoulder, left, fast)]), 6)."
    a = [animation_json(run(src, humanoid, stdlib=False, seed=s)) for s in (1, 1, 2, 3)]
    assert a[0] == a[1]
    assert a[1] != a[2] or a[1] != a[3]


def test_until_stops_when_the_goal_no_longer_holds(humanoid):
    anim = run("until(move(h, increment(0.3, 0, 0), fast), (getPosition(h, X, _, _), X < 1)).", humanoid,
               stdlib=False)
    assert anim.translation.positions[-1][0] == pytest.approx(1.2)
    assert anim.duration == pytest.approx(4.0)


def test_overlap_warning_names_both_lines(humanoid):
    anim = run("par([turn(h, l_shoulder, front, slow),\n     turn(h, l_shoulder, up, fast)]).", humanoid,
               stdlib=False)
    (w,) = anim.warnings
    assert "line 1" in w.message and "line 2" in w.message and "later-started" in w.message
    # the later-started turn wins: the arm ends up
    up = segment_direction(humanoid, _final_pose(anim), humanoid.joint("l_shoulder").name)
    assert _angle_deg(up, (0, 1, 0)) < 0.5


def test_overridden_motion_does_not_jump(humanoid):
    anim = run("par([turn(h, l_shoulder, front, slow), seq([wait(fast), turn(h, l_shoulder, up, fast)])]).",
               humanoid, stdlib=False)
    track = anim.tracks[humanoid.joint("l_shoulder").name]
    q, t = track.rotations, track.times
    # no two keys at one instant with different values, and no speed beyond the eased turns' peak
    speeds = [quat.angle_between(a, b) / (t1 - t0) if t1 > t0 else (0.0 if quat.angle_between(a, b) < 1e-9
              else math.inf) for a, b, t0, t1 in zip(q, q[1:], t, t[1:])]
    assert max(speeds) < 1.875 * math.pi / 1.0


def test_pose_reset_leaves_fingers_and_finger_reset_resets_them(humanoid):
    if humanoid.joint("l_index1") is None:
        pytest.skip("the avatar has no fingers")
    src = "par([turn(h, l_shoulder, front, fast), turn(h, l_index1, rotation(0, 0, 1, 1), fast)]), pose_reset(h)."
    pose = _final_pose(run(src, humanoid, stdlib=False))
    assert quat.angle_between(pose[humanoid.joint("l_shoulder").name], quat.identity()) < 1e-9
    assert quat.angle_between(pose[humanoid.joint("l_index1").name], quat.identity()) > 0.9
    pose = _final_pose(run(src[:-1] + ", finger_reset(h).", humanoid, stdlib=False))
    assert quat.angle_between(pose[humanoid.joint("l_index1").name], quat.identity()) < 1e-9


def test_captions(humanoid):
    anim = run('speak("one two three four five six seven"), wait(slow), say(hi), wait(fast).', humanoid,
               stdlib=False)
    first, second = anim.captions
    assert (first.start, first.end) == (0.0, pytest.approx(0.35 * 7))
    assert (second.start, second.end) == (3.0, 4.0)  # max(1.5 s, ...) cut at the clip's end


def test_missing_joint_warns_and_strict_fails():
    loa1 = avatar("loa1")
    anim = run("turn(h, r_thumb2, front, fast), turn(h, l_shoulder, front, fast).", loa1, stdlib=False)
    assert anim.duration == pytest.approx(2.0)
    assert any("r_thumb2" in w.message for w in anim.warnings)
    with pytest.raises(StepError):
        run("turn(h, r_thumb2, front, fast).", loa1, stdlib=False, strict=True)


def test_joint_limits_are_clamped(humanoid):
    limited = load_avatar(avatar_source())[1][0]
    elbow = limited.joint("l_elbow")
    elbow.llimit, elbow.ulimit = (-1.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    anim = run("turn(h, l_elbow, rotation(1, 0, 0, -2.0), fast).", limited, stdlib=False)
    axis, angle = quat.to_axis_angle(anim.tracks[elbow.name].rotations[-1])
    assert angle == pytest.approx(1.0, abs=1e-6) and axis[0] == pytest.approx(-1.0)
    assert any("joint limits" in w.message for w in anim.warnings)


def test_entry_and_objects(humanoid):
    anim = run("look_at(h, ball).", humanoid, objects={"ball": (-3.0, 0.0, 0.0)})
    front = quat.rotate(anim.body_rotation.rotations[-1], (0, 0, 1))
    assert _angle_deg(front, (-1, 0, 0)) < 1.0
    anim = run("script(sway(H), A) :- A = turn(H, vl5, rotation(0, 0, 1, 0.2), fast).", humanoid, entry="sway")
    assert humanoid.joint("vl5").name in anim.tracks


def test_keyframe_figures_on_the_standard_library(humanoid):
    """keys before and after reduction over the standard library's eased movements (the figure for the docs;
    the gaits' keys are solved and thinned by the gait, so their samples are already sparse)."""
    src = "jump(h), greet(h), bow(h), nod(h), shake_head(h), shrug(h)."
    anim = run(src, humanoid)
    tracks = list(anim.tracks.values()) + [t for t in (anim.translation, anim.body_rotation) if t is not None]
    after = sum(len(t.times) for t in tracks)
    print(f"\nstandard library keyframes: {anim.keys_before_reduction} sampled, {after} kept "
          f"({after / anim.keys_before_reduction:.0%})")
    assert after < 0.5 * anim.keys_before_reduction


def test_deep_recursion_within_the_limit(humanoid):
    src = ("script(steps(H, 0), A) :- A = wait(0).\n"
           "script(steps(H, N), A) :- N > 0, A = seq([wait(0.01), do(M is N - 1), steps(H, M)]).\n"
           "steps(h, 400).")
    assert run(src, humanoid, stdlib=False).duration == pytest.approx(4.0)


# ---------------------------------------------------------------- properties (hypothesis)

_WORDS = ["turn(h, l_shoulder, front, fast)", "turn(h, r_elbow, up, very_fast)", "wait(fast)",
          "move(h, increment(0, 0, 0.5), fast)", "turn_body(h, left, fast)", "pose_reset(h)",
          "say(hello)", "do(X is 1)", "test(1 < 2)", "nod(h)", "repeat(wait(0.1), 2)",
          "choice([wait(fast), nod(h)])", "par([wait(fast), turn(h, l_hip, back, fast)])",
          "touch(h, position(0.2, 1.2, 0.4), l)", "look_at(h, ball)", "finger_reset(h)"]
_SETTINGS = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _evaluates_or_step_error(text: str, humanoid, seed: int = 0, stdlib: bool = True):
    try:
        program = parse(text, "prop.step")
    except StepError:
        return None
    try:
        return evaluate(program, humanoid, library=stdlib_programs() if stdlib else (), seed=seed,
                        objects={"ball": (1.0, 0.0, 2.0)}, limits=Limits(max_steps=20_000, max_keys=50_000,
                                                                         max_duration_s=300.0))
    except StepError:
        return None


@_SETTINGS
@given(st.lists(st.sampled_from(_WORDS[:13]), min_size=1, max_size=6), st.integers(0, 5))
def test_same_script_and_seed_same_animation(items, seed):
    h = avatar()
    text = ", ".join(items) + "."
    a, b = (_evaluates_or_step_error(text, h, seed, stdlib="nod" in text) for _ in range(2))
    assert (a is None) == (b is None)
    if a is not None:
        assert animation_json(a) == animation_json(b)


@_SETTINGS
@given(st.lists(st.sampled_from(_WORDS), min_size=1, max_size=4), st.data())
def test_mutated_scripts_raise_only_step_errors(items, data):
    text = ", ".join(items) + "."
    chars = list(text)
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(chars) - 1))
        op = data.draw(st.sampled_from(["delete", "insert", "replace"]))
        c = data.draw(st.sampled_from(list("()[],._ aXZ019-+*/'\"|%=<>")))
        if op == "delete" and len(chars) > 1:
            del chars[i]
        elif op == "insert":
            chars.insert(i, c)
        else:
            chars[i] = c
    _evaluates_or_step_error("".join(chars), avatar())


_TOKENS = st.sampled_from(["turn", "move", "seq", "par", "repeat", "until", "do", "test", "choice", "wait",
                           "h", "l_shoulder", "front", "fast", "X", "Y", "1", "-2.5", "[", "]", "(", ")", ",",
                           "rotation", "position", "increment", "time", "second", "is", "+", "script", ":-",
                           "Action", "=", "if_then_else", "true", "fail"])


@_SETTINGS
@given(st.lists(_TOKENS, min_size=1, max_size=25))
def test_random_token_scripts_raise_only_step_errors(tokens):
    _evaluates_or_step_error(" ".join(tokens) + ".", avatar())


_NAMES = sorted({f.name for f in VOCABULARY.values()}) + ["nod", "touch", "look_at", "walk_forward", "getPosition",
                                                         "foo"]
_LEAVES = st.sampled_from(["h", "l_shoulder", "r_elbow", "front", "up_front2", "fast", "slow", "1", "0", "-1", "2.5",
                           "X", "Y", "_", "ball", "[]", "10 ** 400", "-1e308", "time(1, second)",
                           "rotation(1, 0, 0, X)", "position(0, 1, 0)", "increment(0, 0, 1)", '"hi"', "true", "fail", "X is 1", "X > 0", "HumanoidRoot", "pi",
                           "body_direction(l_hip, back)"])
_TERMS = st.recursive(_LEAVES, lambda inner: st.one_of(
    st.tuples(st.sampled_from(_NAMES), st.lists(inner, max_size=4)).map(
        lambda p: f"{p[0]}({', '.join(p[1])})" if p[1] else p[0]),
    st.lists(inner, max_size=3).map(lambda xs: "[" + ", ".join(xs) + "]")), max_leaves=12)


@_SETTINGS
@given(st.lists(_TERMS, min_size=1, max_size=4))
def test_random_action_terms_raise_only_step_errors(items):
    """Well-formed terms built from the vocabulary with random arguments reach deep into the evaluator."""
    _evaluates_or_step_error(", ".join(items) + ".", avatar())
