"""The gallery's example scripts (gallery/body, gallery/thesis) compile cleanly and the thesis's worked examples do what the thesis says."""

from __future__ import annotations


import numpy as np
import pytest

from animkit import deg as _deg, state_at
from conftest import GALLERY
from step2vrml.check import check
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.directions import direction
from step2vrml.motion.kinematics import segment_direction, world_positions
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

# the body and thesis examples (the sign-language ones have their own tests)
EXAMPLES = sorted(GALLERY.glob("body/*.step")) + sorted(GALLERY.glob("thesis/*.step"))
BODY = ["walk", "run", "jump", "greet", "bow", "nod", "shake_head", "shrug"]
THESIS = ["walk_forward", "run", "run_e", "look_at_ball", "run_to_ball", "touch_relative", "touch_absolute"]




def compile_example(path, humanoid):
    program = parse(path.read_text(encoding="utf-8"), str(path))
    return evaluate(program, humanoid, library=stdlib_programs(), name=path.stem)


def test_the_gallery_has_every_example():
    names = {(p.parent.name, p.stem) for p in EXAMPLES}
    assert {("body", n) for n in BODY} | {("thesis", n) for n in THESIS} <= names
    assert (GALLERY / "body" / "walk.step").is_file()  # `make demo` compiles it


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_example_has_a_header_and_compiles_cleanly(path, humanoid):
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("% title: ") and lines[1].startswith("% shows: ")
    program = parse("\n".join(lines), str(path))
    assert [d.message for d in check(program, humanoid, library=stdlib_programs())] == []
    anim = compile_example(path, humanoid)
    assert anim.duration > 0 and anim.warnings == []
    assert anim.tracks or anim.translation or anim.body_rotation


# ---------------------------------------------------------------- the thesis's worked examples (2.4)


def thesis(name, humanoid):
    return compile_example(GALLERY / "thesis" / f"{name}.step", humanoid)


def _segment(humanoid, pose, joint):
    return segment_direction(humanoid, pose, humanoid.joint(joint).name)


def test_walk_forward_walks_four_steps_of_07(humanoid):
    anim = thesis("walk_forward", humanoid)
    assert np.allclose(anim.translation.positions[-1], (0, 0, 2.8), atol=1e-6)
    assert anim.duration == pytest.approx(4 * 2 + 1)  # four two-beat steps, then pose_reset
    pose, _, _ = state_at(anim, 1.0)  # the first pose: left arm and right leg forward, the others back
    assert _deg(_segment(humanoid, pose, "l_shoulder"), direction("front_down2")) < 0.5
    assert _deg(_segment(humanoid, pose, "r_hip"), direction("front_down2")) < 0.5
    assert _deg(_segment(humanoid, pose, "r_shoulder"), direction("back_down2")) < 0.5
    assert _deg(_segment(humanoid, pose, "l_hip"), direction("back_down2")) < 0.5
    pose, _, _ = state_at(anim, 2.0)  # then the mirror image
    assert _deg(_segment(humanoid, pose, "l_shoulder"), direction("back_down2")) < 0.5
    assert _deg(_segment(humanoid, pose, "r_hip"), direction("back_down2")) < 0.5


def test_run_takes_the_running_pose_then_walks(humanoid):
    anim = thesis("run", humanoid)
    pose, _, _ = state_at(anim, 1.0)  # the basic run pose
    for side in "lr":
        assert _deg(_segment(humanoid, pose, f"{side}_elbow"), direction("front")) < 0.5
        assert _deg(_segment(humanoid, pose, f"{side}_hip"), direction("front_down2")) < 0.5
    # the knee's back_down is read in the thigh's rest frame: it composes with the hip's turn
    calf = _segment(humanoid, pose, "l_knee")
    thigh_rot = pose[humanoid.joint("l_hip").name]
    assert _deg(calf, quat.rotate(thigh_rot, direction("back_down"))) < 0.5
    assert np.allclose(anim.translation.positions[-1], (0, 0, 4 * 0.9), atol=1e-6)


def test_run_e_sets_the_elbow_angle(humanoid):
    anim = thesis("run_e", humanoid)
    pose, _, _ = state_at(anim, 1.0)
    for side in "lr":
        q = pose[humanoid.joint(f"{side}_elbow").name]
        assert quat.angle_between(q, quat.from_axis_angle((1, 0, 0), -1.2)) < 1e-3
        assert _segment(humanoid, pose, f"{side}_elbow")[2] > 0.85  # the forearm swings forward


def test_look_at_ball_faces_the_ball(humanoid):
    anim = thesis("look_at_ball", humanoid)
    _, pos, rot = state_at(anim, anim.duration)
    assert _deg(quat.rotate(rot, (0, 0, 1)), np.array([1.5, 0.0, 2.0]) - pos) < 1.0
    # the thesis's setRotation is instant: at the end of the first beat the body turns at once
    assert anim.body_rotation.times[1] == anim.body_rotation.times[2] == pytest.approx(1.0)


def test_run_to_ball_arrives_at_the_ball(humanoid):
    anim = thesis("run_to_ball", humanoid)
    _, pos, rot = state_at(anim, anim.duration)
    assert np.allclose(pos, (1.5, 0.0, 3.0), atol=0.01)
    assert _deg(quat.rotate(rot, (0, 0, 1)), (1.5, 0.0, 3.0)) < 1.0


def test_touch_relative_touches_and_points(humanoid):
    anim = thesis("touch_relative", humanoid)
    pose, _, _ = state_at(anim, 1.0)  # the left hand's touch is done
    pts = world_positions(humanoid, pose)
    assert np.linalg.norm(pts[humanoid.joint("l_wrist").name] - (0.1, 1.25, 0.35)) < 0.01
    pose, _, _ = state_at(anim, 3.0)  # the right hand's target is out of reach: the arm points at it
    pts = world_positions(humanoid, pose)
    s, w = pts[humanoid.joint("r_shoulder").name], pts[humanoid.joint("r_wrist").name]
    assert _deg(w - s, np.array([-0.6, 1.6, 0.6]) - s) < 1.0


def test_touch_absolute_touches_the_ball(humanoid):
    anim = thesis("touch_absolute", humanoid)
    t = 2 + 1 + 1  # one walk step (two beats), the turn, the touch
    pose, pos, rot = state_at(anim, t)
    wrist = world_positions(humanoid, pose, pos, rot)[humanoid.joint("l_wrist").name]
    assert np.linalg.norm(wrist - (0.35, 1.2, 0.5)) < 0.01
