"""The standard library's walk and run, checked the way a player shows them: forward kinematics at every 1/30 s.

On the default and second avatars and the corpus's nancy (H-Anim 1.1 by a
third party, legs not vertical, no foot joints): the lower ankle stays within
3 cm of its rest height, a planted foot slides less than 2 cm, the body
advances N x the step length, and the run has flight (both feet's skin off
the floor) and never puts a foot through it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from animkit import state_at
from step2vrml.avatar.extent import foot_joints, segment_points, sole_height
from step2vrml.avatar.loader import load_avatar
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.kinematics import world_positions, world_rotations
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "hanim-corpus"
AVATARS = ["default", "second", str(CORPUS / "nancy" / "nancy.wrl")]
FPS = 30.0


@pytest.fixture(scope="module")
def library():
    return stdlib_programs()


_loaded: dict = {}


def humanoid_of(avatar: str):
    if avatar not in _loaded:
        _loaded[avatar] = load_avatar(avatar)[1][0]
    return _loaded[avatar]


def run_script(text: str, avatar: str, library):
    h = humanoid_of(avatar)
    return h, evaluate(parse(text, "<gait>"), h, library=library)


def frames(h, anim):
    """(times, ankle positions {side: (n, 3)}, lowest foot-skin height above the floor {side: (n,)}, body (n, 3))."""
    ts = np.arange(0.0, anim.duration + 1e-9, 1.0 / FPS)
    ankles = {s: [] for s in "lr"}
    skin = {s: [] for s in "lr"}
    body = []
    floor = sole_height(h)
    feet = {s: foot_joints(h, s) for s in "lr"}
    pts = {s: {j: segment_points(h, [j]) for j in feet[s]} for s in "lr"}
    for t in ts:
        pose, trans, rot = state_at(anim, t)
        pos = world_positions(h, pose, trans, rot)
        rots = world_rotations(h, pose)
        body.append(trans)
        for s in "lr":
            ankles[s].append(pos[h.joint(f"{s}_ankle").name])
            low = []
            for j, p in pts[s].items():
                if len(p):
                    w = quat.mul(rot, rots[j]) if rot is not None else rots[j]
                    low.append(np.min((pos[j] + quat.rotate(w, p - h.joints[j].center))[:, 1]))
            skin[s].append(min(low) - floor if low else np.nan)
    return ts, {s: np.array(v) for s, v in ankles.items()}, {s: np.array(v) for s, v in skin.items()}, np.array(body)


def planted_slides(ankle: np.ndarray, rest_y: float) -> list[float]:
    """Horizontal extent (m) of the ankle over each run of frames where it is within 5 mm of its rest height."""
    down = np.abs(ankle[:, 1] - rest_y) < 0.005
    out, start = [], None
    for i, d in enumerate(np.append(down, False)):
        if d and start is None:
            start = i
        elif not d and start is not None:
            xz = ankle[start:i][:, [0, 2]]
            out.append(float(np.max(np.linalg.norm(xz - xz[0], axis=1))))
            start = None
    return out


@pytest.mark.parametrize("avatar", AVATARS)
def test_walk_plants_the_stance_foot_and_advances(avatar, library):
    h, anim = run_script("walk_forward(h, 0.7, 4).", avatar, library)
    ts, ankles, _, body = frames(h, anim)
    rest = {s: float(h.joint(f"{s}_ankle").center[1]) for s in "lr"}
    lower = np.minimum(ankles["l"][:, 1] - rest["l"], ankles["r"][:, 1] - rest["r"])
    assert np.max(np.abs(lower)) < 0.03, f"lower ankle off its rest height by {np.max(np.abs(lower)):.3f} m"
    for s in "lr":
        slides = planted_slides(ankles[s], rest[s])
        assert len(slides) >= 3  # each foot stands at the start, between its steps and at the end
        assert max(slides) < 0.02, f"{s} foot slides {max(slides):.3f} m while planted"
    assert abs(body[-1][2] - body[0][2] - 4 * 0.7) < 0.02
    assert abs(body[-1][0] - body[0][0]) < 0.02 and abs(body[-1][1] - body[0][1]) < 0.005
    # the knees bend in the swing, the hips drop a little
    knees = [2 * np.degrees(np.arccos(min(1.0, abs(q[0])))) for q in anim.tracks[h.joint("l_knee").name].rotations]
    assert max(knees) > 30
    leg = float(h.joint("l_hip").center[1] - sole_height(h))
    assert -0.15 * leg < body[:, 1].min() - body[0][1] < -0.01


@pytest.mark.parametrize("avatar", AVATARS)
def test_run_has_flight_and_never_goes_through_the_floor(avatar, library):
    h, anim = run_script("run(h, 0.9, 4).", avatar, library)
    ts, _, skin, body = frames(h, anim)
    both_off = (skin["l"] > 0.01) & (skin["r"] > 0.01)
    assert both_off.sum() >= 4, "no flight phase"
    lowest = min(np.nanmin(skin["l"]), np.nanmin(skin["r"]))
    assert lowest > -0.01, f"a foot goes {-lowest:.3f} m below the floor"
    assert abs(body[-1][2] - body[0][2] - 4 * 0.9) < 0.02


def test_walk_follows_a_turned_body(library):
    h, anim = run_script("turn_body(h, left, time(0.5, second)), walk_forward(h, 0.5, 2).", "default", library)
    trans = anim.translation.positions
    assert abs(trans[-1][0] - trans[0][0] - 1.0) < 0.02 and abs(trans[-1][2] - trans[0][2]) < 0.02


def test_run_to_reaches_the_object(library):
    h, anim = run_script("object(ball, position(1.2, 0.1, 2.0)).\nrun_to(h, ball, 3).", "default", library)
    end = anim.translation.positions[-1]
    assert np.hypot(end[0] - 1.2, end[2] - 2.0) < 0.03


@pytest.mark.parametrize("text, message", [
    ("gait_walk(h, 0.0, 2, 0.6).", "step length 0 m is out of range"),
    ("gait_walk(h, 5.0, 2, 0.6).", "out of range"),
    ("gait_walk(h, 0.7, 2, 0.01).", "too short"),
    ("gait_run(h, 0.9, 2, 0.4, 9.0).", "elbow angle"),
])
def test_bad_gait_arguments_are_located_errors(text, message, library):
    from step2vrml.diagnostics import StepError

    with pytest.raises(StepError) as err:
        run_script(text, "default", library)
    assert message in str(err.value)
