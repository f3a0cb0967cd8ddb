"""Tests of the standard library (step2vrml/stdlib/*.step): loading, shadowing, and what each movement does.

Geometry is checked by forward kinematics on the Animation's tracks: touch
puts the wrist within 1 cm of reachable targets and points the arm within 1
degree of unreachable ones; look_at faces the object within 1 degree.
"""

from __future__ import annotations


import numpy as np
import pytest

from animkit import deg as _deg, state_at
from conftest import CORPUS
from step2vrml.avatar.loader import load_avatar
from step2vrml.check import check
from step2vrml.diagnostics import StepError
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.kinematics import world_positions
from step2vrml.resources import STDLIB_DIR
from step2vrml.step.library import defined_scripts, load_programs, stdlib_programs
from step2vrml.step.parser import parse

SCRIPTS = ["walk_pose/1", "walk_forward_step/1", "walk_forward_step_var/2", "walk_forward/3",
           "basic_run_pose/1", "run_pose/2", "run/3", "basic_run_pose_elbow/2", "run_e/4", "jump/1", "wave/1",
           "greet/1", "bow/1", "nod/1", "shake_head/1", "shrug/1", "look_at_position/4", "look_at/2",
           "look_at/3", "run_to/3", "run_steps/3", "touch/3", "touch_absolute/3", "getABvalue/5", "getDvalue/4",
           "getVvalue/4", "turn_to_direction/3"]
CALLS = ["walk_pose(h)", "walk_forward_step(h)", "walk_forward(h, 0.5, 2)", "basic_run_pose(h)", "run_pose(h, 1)",
         "run(h, 0.7, 2)", "run_e(h, 0.7, 1, -1.0)", "jump(h)", "wave(h)", "greet(h)", "bow(h)", "nod(h)",
         "shake_head(h)", "shrug(h)", "look_at_position(h, 1, 0, 1)", "look_at(h, ball)", "run_to(h, ball, 3)",
         "touch(h, position(0.2, 1.2, 0.35), l)", "touch(h, position(-0.2, 1.2, 0.35), r)",
         "touch_absolute(h, position(0.2, 1.2, 0.35), left)"]




def run(text: str, humanoid, **kw):
    kw.setdefault("objects", {"ball": (1.0, 0.1, 2.0)})
    return evaluate(parse(text, "stdlib_test.step"), humanoid, library=stdlib_programs(), **kw)


# ---------------------------------------------------------------- loading


def test_stdlib_is_parsed_once_and_defines_the_scripts():
    first, second = stdlib_programs(), stdlib_programs()
    assert [p.filename for p in first] == sorted(str(p) for p in STDLIB_DIR.rglob("*.step"))
    assert all(a is b for a, b in zip(first, second))
    defined = {f"{n}/{a}" for n, a in defined_scripts(first)}
    assert sorted(set(SCRIPTS) - defined) == []


@pytest.mark.parametrize("program", stdlib_programs(), ids=lambda p: p.filename.rsplit("/", 1)[-1])
def test_stdlib_files_check_clean(program):
    others = [p for p in stdlib_programs() if p is not program]
    assert [d.message for d in check(program, library=others)] == []


@pytest.mark.parametrize("avatar", ["default", "loa1", str(CORPUS / "nancy" / "nancy.wrl"),
                                    str(CORPUS / "hier2x3d" / "Humanoid4.x3d")])
def test_every_movement_runs_on_every_avatar(avatar):
    """Low levels of articulation only make movements poorer (warnings), never fail."""
    h = load_avatar(avatar)[1][0]
    anim = run(", pose_reset(h), ".join(CALLS) + ".", h)
    assert anim.duration > 2 * len(CALLS)
    assert all(w.severity == "warning" for w in anim.warnings)


def test_user_scripts_shadow_the_library(humanoid):
    user = "script(basic_run_pose(H), Action) :- Action = turn(H, l_shoulder, up, fast).\nrun_pose(h, 0)."
    anim = run(user, humanoid)
    assert set(anim.tracks) == {humanoid.joint("l_shoulder").name}
    # shadowing is by name/arity: a failing user clause does not fall back to the library's
    failing = "script(nod(H), Action) :- fail, Action = wait(fast).\nnod(h)."
    with pytest.raises(StepError, match="no clause of script 'nod'"):
        run(failing, humanoid)


def test_load_programs_from_folders_and_files(tmp_path, humanoid):
    (tmp_path / "mine.step").write_text("script(salute(H), A) :- A = turn(H, r_shoulder, right_up, fast).\n")
    (tmp_path / "nod.step").write_text("script(nod(H), A) :- A = turn(H, skullbase, rotation(1,0,0,0.1), fast).\n")
    from_dir = load_programs([tmp_path])
    assert [p.filename.rsplit("/", 1)[-1] for p in from_dir] == ["mine.step", "nod.step"]
    assert len(load_programs([tmp_path / "mine.step"])) == 1
    anim = evaluate(parse("salute(h), nod(h).", "x.step"), humanoid, library=from_dir + stdlib_programs())
    assert anim.duration == pytest.approx(2.0)  # the -I nod (one beat) hides the standard one
    with pytest.raises(StepError, match="no such STEP library"):
        load_programs([tmp_path / "missing"])


# ---------------------------------------------------------------- what the movements do


def _peak(anim, joint: str):
    """The rotation of a joint furthest from rest, and the final one."""
    track = anim.tracks[joint]
    far = max(track.rotations, key=lambda q: quat.angle_between(q, quat.identity()))
    return far, track.rotations[-1]


def test_nod_tips_the_head_forward_and_back(humanoid):
    far, last = _peak(run("nod(h).", humanoid), humanoid.joint("skullbase").name)
    axis, angle = quat.to_axis_angle(far)
    assert axis[0] > 0.99 and angle == pytest.approx(0.35, abs=1e-3)
    assert quat.angle_between(last, quat.identity()) < 1e-9


def test_shake_head_turns_both_ways(humanoid):
    anim = run("shake_head(h).", humanoid)
    yaws = [quat.rotate(q, (0, 0, 1))[0] for q in anim.tracks[humanoid.joint("skullbase").name].rotations]
    assert max(yaws) > 0.4 and min(yaws) < -0.4 and abs(yaws[-1]) < 1e-9


def test_bow_bends_forward_and_stands_up(humanoid):
    anim = run("bow(h).", humanoid)
    far, last = _peak(anim, humanoid.joint("vl5").name)
    up = quat.rotate(far, (0, 1, 0))
    assert up[2] > 0.6  # the trunk leans toward the front
    assert quat.angle_between(last, quat.identity()) < 1e-9


def test_jump_goes_up_and_lands(humanoid):
    anim = run("jump(h).", humanoid)
    heights = anim.translation.positions[:, 1]
    assert heights.max() == pytest.approx(0.3, abs=1e-6) and heights.min() == pytest.approx(-0.1, abs=1e-6)
    assert heights[-1] == pytest.approx(0.0, abs=1e-9)


def test_wave_raises_the_right_forearm(humanoid):
    anim = run("wave(h).", humanoid)
    pose, _, _ = state_at(anim, 1.0)  # after the first pose
    pts = world_positions(humanoid, pose)
    elbow, wrist = pts[humanoid.joint("r_elbow").name], pts[humanoid.joint("r_wrist").name]
    assert wrist[1] > elbow[1] + 0.2  # the forearm points up
    assert all(quat.angle_between(t.rotations[-1], quat.identity()) < 1e-9 for t in anim.tracks.values())


def test_shrug_raises_the_shoulders(humanoid):
    anim = run("shrug(h).", humanoid)
    pose, _, _ = state_at(anim, 1.0)
    rest = world_positions(humanoid, {})
    now = world_positions(humanoid, pose)
    for side in "lr":
        j = humanoid.joint(f"{side}_shoulder").name
        assert now[j][1] > rest[j][1] + 0.02


def test_walk_forward_moves_along_the_facing(humanoid):
    anim = run("turn_body(h, left, fast), walk_forward(h, 0.5, 3).", humanoid)
    assert np.allclose(anim.translation.positions[-1], (1.5, 0, 0), atol=1e-6)
    # three 0.6-beat steps, the first one's weight shift and swing (1.1 steps) and the closing half step
    assert anim.duration == pytest.approx(1 + (3 + 1.1 + 0.5) * 0.6)


# ---------------------------------------------------------------- interaction: look_at, run_to


@pytest.mark.parametrize("ball", [(1.0, 0.1, 2.0), (-2.0, 0.5, 0.3), (0.3, 0.0, -2.0), (0.0, 0.0, -1.0)])
def test_look_at_faces_the_object(humanoid, ball):
    anim = run("move(h, position(0.5, 0, 0.5), fast), turn_body(h, right, fast), look_at(h, ball).", humanoid,
               objects={"ball": ball})
    _, pos, rot = state_at(anim, anim.duration)
    front = quat.rotate(rot, (0, 0, 1))
    target = np.array(ball) - pos
    target[1] = 0
    assert _deg(front, target) < 1.0
    assert abs(front[1]) < 1e-9  # only about the vertical


def test_run_to_reaches_the_object(humanoid):
    anim = run("run_to(h, ball, 4).", humanoid, objects={"ball": (1.2, 0.1, 2.5)})
    _, pos, rot = state_at(anim, anim.duration)
    assert np.allclose(pos, (1.2, 0.0, 2.5), atol=0.01)
    assert _deg(quat.rotate(rot, (0, 0, 1)), (1.2, 0, 2.5)) < 1.0


# ---------------------------------------------------------------- touch (two-link IK)


def _arm(humanoid, side: str):
    return [humanoid.joint(f"{side}_{p}").name for p in ("shoulder", "elbow", "wrist")]


def _touch_targets(humanoid, side: str, reachable: bool, n: int = 12):
    rng = np.random.default_rng(7 if reachable else 8)
    s, e, w = (np.asarray(humanoid.joint(j).center) for j in _arm(humanoid, side))
    reach = np.linalg.norm(e - s) + np.linalg.norm(w - e)
    for _ in range(n):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        r = rng.uniform(0.2, 0.97) * reach if reachable else rng.uniform(1.1, 2.0) * reach
        yield s + r * d


def _touches(humanoid, side: str, targets) -> list[dict[str, np.ndarray]]:
    """Touch each target in turn (a pose_reset between); the joint positions at the end of each touch."""
    calls = [f"touch(h, position({', '.join(f'{v:.6f}' for v in t)}), {side})" for t in targets]
    anim = run(", pose_reset(h), ".join(calls) + ".", humanoid)
    return [world_positions(humanoid, state_at(anim, 2.0 * k + 1.0)[0]) for k in range(len(calls))]


@pytest.mark.parametrize("side", ["l", "r"])
def test_touch_reaches_reachable_targets(humanoid, side):
    targets = list(_touch_targets(humanoid, side, True))
    for target, pts in zip(targets, _touches(humanoid, side, targets)):
        assert np.linalg.norm(pts[_arm(humanoid, side)[2]] - target) < 0.01, (side, target)


@pytest.mark.parametrize("side", ["l", "r"])
def test_touch_points_at_unreachable_targets(humanoid, side):
    shoulder, _, wrist = _arm(humanoid, side)
    targets = list(_touch_targets(humanoid, side, False))
    for target, pts in zip(targets, _touches(humanoid, side, targets)):
        assert _deg(pts[wrist] - pts[shoulder], target - pts[shoulder]) < 1.0, (side, target)


def test_touch_at_the_shoulder_is_handled(humanoid):
    s = humanoid.joint("l_shoulder").center
    anim = run(f"touch(h, position({s[0]}, {s[1]}, {s[2]}), l).", humanoid)
    assert all(np.all(np.isfinite(t.rotations)) for t in anim.tracks.values())


def test_touch_absolute_reaches_world_targets(humanoid):
    setup = "move(h, position(1.0, 0, 2.0), fast), turn_body(h, rotation(0, 1, 0, 2.2), fast)"
    anim0 = run(setup + ".", humanoid)
    _, pos, rot = state_at(anim0, anim0.duration)
    local = np.array([0.15, 1.15, 0.35])
    world = pos + quat.rotate(rot, local)
    p = ", ".join(f"{v:.6f}" for v in world)
    anim = run(f"{setup}, touch_absolute(h, position({p}), l).", humanoid)
    pose, pos, rot = state_at(anim, anim.duration)
    wrist = world_positions(humanoid, pose, pos, rot)[humanoid.joint("l_wrist").name]
    assert np.linalg.norm(wrist - world) < 0.01
