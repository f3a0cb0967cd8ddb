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


def chain_fk(h, pose, trans, rot, names):
    """World (rotation, position) of the named joints only (a walk drives the legs; the full FK is slower)."""
    out = {}

    def visit(name):
        if name not in out:
            joint = h.joints[name]
            local = pose.get(name, quat.identity())
            if joint.parent is None:
                w = quat.mul(rot, local) if rot is not None else local
                p = trans + (quat.rotate(rot, joint.center) if rot is not None else joint.center)
            else:
                pw, pp = visit(joint.parent)
                w = quat.mul(pw, local)
                p = pp + quat.rotate(pw, joint.center - h.joints[joint.parent].center)
            out[name] = (w, p)
        return out[name]

    for name in names:
        visit(name)
    return out


def frames(h, anim):
    """(times, then per side: ankle positions (n, 3), foot tilt from flat in degrees (n,), lowest foot-skin
    height above the floor (n,); body translation (n, 3))."""
    ts = np.arange(0.0, anim.duration + 1e-9, 1.0 / FPS)
    ankles = {s: [] for s in "lr"}
    tilt = {s: [] for s in "lr"}  # degrees the foot is turned from flat
    skin = {s: [] for s in "lr"}
    body = []
    floor = sole_height(h)
    feet = {s: foot_joints(h, s) for s in "lr"}
    pts = {s: {j: segment_points(h, [j]) for j in feet[s]} for s in "lr"}
    for t in ts:
        pose, trans, rot = state_at(anim, t)
        fk = chain_fk(h, pose, trans, rot, feet["l"] + feet["r"])
        body.append(trans)
        for s in "lr":
            w, p = fk[h.joint(f"{s}_ankle").name]
            ankles[s].append(p)
            tilt[s].append(np.degrees(quat.angle_between(w, rot if rot is not None else quat.identity())))
            low = [np.min((fk[j][1] + quat.rotate(fk[j][0], p - h.joints[j].center))[:, 1])
                   for j, p in pts[s].items() if len(p)]
            skin[s].append(min(low) - floor if low else np.nan)
    arrays = [{s: np.array(v) for s, v in d.items()} for d in (ankles, tilt, skin)]
    return ts, *arrays, np.array(body)


def planted_slides(ankle: np.ndarray, tilt: np.ndarray, rest_y: float) -> list[float]:
    """Horizontal extent (m) of the ankle over each run of frames where the foot is planted.

    Planted: flat on the floor, the ankle within 5 mm of its rest height and
    the foot within 3 degrees of level (a foot rolling over its heel or ball
    moves its ankle by design: that is not sliding).
    """
    down = (np.abs(ankle[:, 1] - rest_y) < 0.005) & (tilt < 3.0)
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
    _, ankles, tilt, _, body = frames(h, anim)
    rest = {s: float(h.joint(f"{s}_ankle").center[1]) for s in "lr"}
    lower = np.minimum(ankles["l"][:, 1] - rest["l"], ankles["r"][:, 1] - rest["r"])
    assert np.max(np.abs(lower)) < 0.03, f"lower ankle off its rest height by {np.max(np.abs(lower)):.3f} m"
    for s in "lr":
        slides = planted_slides(ankles[s], tilt[s], rest[s])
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
    _, _, _, skin, body = frames(h, anim)
    both_off = (skin["l"] > 0.01) & (skin["r"] > 0.01)
    assert both_off.sum() >= 4, "no flight phase"
    lowest = min(np.nanmin(skin["l"]), np.nanmin(skin["r"]))
    # 2 mm: the player's interpolation between the standing pose and the first solved key (nancy's
    # longer feet dip 1.1 mm there); everywhere else the soles stay above the floor
    assert lowest > -0.002, f"a foot goes {-lowest:.4f} m below the floor"
    assert abs(body[-1][2] - body[0][2] - 4 * 0.9) < 0.02


def test_walk_follows_a_turned_body(library):
    _, anim = run_script("turn_body(h, left, time(0.5, second)), walk_forward(h, 0.5, 2).", "default", library)
    trans = anim.translation.positions
    assert abs(trans[-1][0] - trans[0][0] - 1.0) < 0.02 and abs(trans[-1][2] - trans[0][2]) < 0.02


def test_run_to_reaches_the_object(library):
    _, anim = run_script("object(ball, position(1.2, 0.1, 2.0)).\nrun_to(h, ball, 3).", "default", library)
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


# ---------------------------------------------------------------- the world: floor and fixed viewpoints


def _compiled(tmp_path, *extra, script="walk_forward(h, 0.7, 2).", suffix=".wrl"):
    from step2vrml.avatar.vrml_reader import parse_vrml
    from step2vrml.cli import main

    src = tmp_path / "walk.step"
    src.write_text(script, encoding="utf-8")
    out = tmp_path / f"out{suffix}"
    assert main([str(src), "default", "-o", str(out), *extra]) == 0
    text = out.read_text(encoding="utf-8")
    return text, (parse_vrml(text, out.name) if suffix == ".wrl" else None)


def _under(node, kind: str) -> list:
    from step2vrml.avatar.scene import Node, NodeList

    found = []
    for value in node.fields.values():
        for child in value.nodes if isinstance(value, NodeList) else [value] if isinstance(value, Node) else []:
            if isinstance(child, Node):
                found += ([child] if child.type == kind else []) + _under(child, kind)
    return found


def test_floor_at_the_soles_and_off_with_no_floor(tmp_path):
    text, scene = _compiled(tmp_path)
    floor = next(n for n in scene.nodes() if n.def_name == "step2vrml_Floor")
    slab = next(n for n in _under(floor, "Transform"))
    box = _under(slab, "Box")[0]
    y = slab.fields["translation"].floats()[1] + box.fields["size"].floats()[1] / 2
    assert abs(y - sole_height(humanoid_of("default"))) < 1e-3
    width, _, depth = box.fields["size"].floats()
    assert depth > 1.4 + 2.0 and width >= 2.0  # the path (2 x 0.7 m) and a margin
    text, scene = _compiled(tmp_path, "--no-floor")
    assert "step2vrml_Floor" not in text and not any(n.type == "Box" for n in scene.nodes())


@pytest.mark.parametrize("suffix", [".wrl", ".x3d"])
def test_viewpoints_stay_in_the_world_while_the_body_walks(tmp_path, suffix):
    text, scene = _compiled(tmp_path, suffix=suffix)
    if scene is None:
        from step2vrml.avatar.x3d_reader import parse_x3d

        scene = parse_x3d(text, "out.x3d")
    humanoid = next(n for n in scene.nodes() if n.type in ("Humanoid", "HAnimHumanoid"))
    assert not _under(humanoid, "Viewpoint")  # nothing inside the node the walk moves
    views = {v.fields["description"].items[0]: v for v in scene.nodes() if v.type == "Viewpoint"}
    assert next(iter(views)) == "Path_view"  # bound at load: the whole walk in view
    rest = {v.description: v.position for v in humanoid_of("default").viewpoints}
    for name, position in rest.items():
        assert np.allclose(views[name].fields["position"].floats(), position, atol=1e-4)


def test_no_path_view_for_a_clip_that_stays(tmp_path):
    _, scene = _compiled(tmp_path, script="nod(h).")
    descriptions = [v.fields["description"].items[0] for v in scene.nodes() if v.type == "Viewpoint"]
    assert descriptions[0] == "Front_view" and "Path_view" not in descriptions


def test_a_gait_longer_than_the_limit_fails_before_it_is_solved(library):
    from step2vrml.diagnostics import StepError

    with pytest.raises(StepError, match="would last more than"):
        run_script("gait_walk(h, 0.7, 9000, time(1, second)).", "default", library)


def test_run_brakes_over_shortening_strides_into_a_standing_stop():
    """The run's last step is split into shorter strides while its speed eases to 0: a still-running
    body a second before the end, no jump in speed or acceleration (the walk's constant deceleration
    stops with one), the arms' swing fading with the speed."""
    from step2vrml.motion import gait

    h = humanoid_of("default")
    strides = np.diff([0.0, *gait.footsteps(4, 0.9, gait.RUN)])
    assert np.allclose(strides, [0.9, 0.9, 0.9, 0.54, 0.36])
    solved = gait.synthesize(h, "run", 0.9, 4, 0.36)
    t, z = solved.times, solved.offsets[:, 2]
    v = np.gradient(z, t)
    a = np.gradient(v, t)
    dt = float(t[1] - t[0])
    late = t > solved.duration - 1.2
    assert v[late][0] > 2.0 and abs(v[-1]) < 0.01  # still running 1.2 s before the end, standing at it
    assert np.all(np.diff(v[late]) < 1e-6), "the run speeds up again while it stops"
    stopping = t[1:] > solved.duration - 1.6  # from the steady run on (the start keeps its constant push)
    jerk = np.abs(np.diff(a))[stopping] / dt
    assert jerk.max() < 15.0, f"the acceleration jumps ({jerk.max():.0f} m/s^3)"  # the old stop: 73
    assert np.max(np.abs(a[late])) < 4.0 and abs(a[-1]) < 0.5
    assert abs(z[-1] - 4 * 0.9) < 1e-6
    swing = np.degrees(2 * np.arccos(np.minimum(1.0, np.abs(solved.rotations[h.joint("l_shoulder").name][:, 0]))))
    assert swing[t > solved.duration - 0.5].max() < 0.3 * swing.max()
    elbow = np.degrees(2 * np.arccos(np.minimum(1.0, np.abs(solved.rotations[h.joint("l_elbow").name][:, 0]))))
    at = int(np.searchsorted(t, solved.duration - 0.5))
    assert elbow[at] > 30.0 and elbow[-1] < 0.5  # still bent during the last short strides, then hanging
