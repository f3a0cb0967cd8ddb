"""The timeline's reduce hook (a gait's linear runs reduced by the mm rule, holds thinned) and the
emitters' per-track rounding of rotation keys, checked against the dense motion."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from step2vrml.emit import common
from step2vrml.emit.common import AXIS_UNIT_TOL, ROTATION_DECIMALS, prepare_rotation_items, rotation_items
from step2vrml.motion import quat as Q
from step2vrml.motion.reduce import LEVER_FALLBACK_M, Reduction
from step2vrml.timeline import ROTATION, Timeline

REACH = 0.3  # metres: about a forearm and hand from the elbow


def _player(times, quats, at):
    """What a player shows of keys (times, quats) at the times `at` (slerp between neighbours)."""
    out = []
    for t in at:
        k = min(max(int(np.searchsorted(times, t, side="right")), 1), len(times) - 1)
        dt = times[k] - times[k - 1]
        u = 1.0 if dt <= 0 else min(max((t - times[k - 1]) / dt, 0.0), 1.0)
        out.append(Q.slerp(quats[k - 1], quats[k], u))
    return np.array(out)


def _gait_like(n=401, seconds=4.0):
    """A knee-like swing solved at 100 Hz: (times (n,), quats (n, 4)) about x."""
    times = np.linspace(0.0, seconds, n)
    angles = 0.5 * (1 - np.cos(2 * np.pi * times / 1.1))
    return times, np.array([Q.from_axis_angle((1, 0, 0), a) for a in angles])


def _timeline(tol_mm=2.0):
    return Timeline(reduction=Reduction("mm", tol_mm), reaches={"knee": REACH})


def test_a_linear_run_is_reduced_within_the_tolerance_at_every_solved_key():
    times, quats = _gait_like()
    tl = _timeline()
    ch = tl.channel("joint:knee", ROTATION, Q.identity(), "knee")
    for i in range(1, len(times)):  # as gaits.py schedules a solved gait
        tl.schedule(ch, times[i - 1], times[i], quats[i], None, "gait", linear=True)
    built = tl.build(float(times[-1]))
    kt, kq = built.rotations["knee"]
    assert len(kt) < 0.5 * len(times)  # fewer keys than the solved ones
    chord = 2 * REACH * np.sin(0.5 * Q.angles_between(_player(kt, kq, times), quats))
    assert np.max(chord) <= Reduction("mm", 2.0).interpolation_m() * (1 + 1e-6)
    assert built.resolutions["knee"] == pytest.approx(2 * math.asin(0.0004 / (2 * REACH)))


def test_holds_keep_only_their_ends_and_the_motion_is_unchanged():
    tl = _timeline()
    ch = tl.channel("joint:knee", ROTATION, Q.identity(), "knee")
    bent = Q.from_axis_angle((1, 0, 0), 1.0)
    for start, target in ((0.0, bent), (1.0, bent), (2.0, bent), (3.0, Q.identity())):
        tl.schedule(ch, start, start + 0.5, target, None, "turn")
    kt, kq = tl.build(4.0).rotations["knee"]
    same = [i for i in range(1, len(kq) - 1) if np.allclose(kq[i - 1], kq[i]) and np.allclose(kq[i], kq[i + 1])]
    assert not same  # no key inside a hold
    assert 0.5 in kt and 3.0 in kt and 1.0 not in kt and 2.5 not in kt  # the hold from 0.5 to 3 s: its ends
    dense = np.arange(121) / 30.0  # the timeline's samples (30 per second from each segment's start)
    full = np.array([ch.value_at(t) for t in dense])
    chord = 2 * REACH * np.sin(0.5 * Q.angles_between(_player(kt, kq, dense), full))
    assert np.max(chord) <= 0.002


def _read_back(items) -> np.ndarray:
    """(n, 4) w x y z of flat SFRotation numbers, the axis normalised as players do."""
    aa = np.array(items, dtype=float).reshape(-1, 4)
    axis = aa[:, :3] / np.linalg.norm(aa[:, :3], axis=1, keepdims=True)
    return np.hstack([np.cos(aa[:, 3:] / 2), np.sin(aa[:, 3:] / 2) * axis])


@pytest.mark.parametrize("resolution", [3e-4, 1e-3, 5e-3, 0.02])
def test_rotation_numbers_round_trip_within_the_resolution(resolution):
    rng = np.random.default_rng(7)
    quats = Q.normalize(rng.normal(size=(300, 4)))
    quats[:50] = [Q.from_axis_angle(rng.normal(size=3), a) for a in rng.uniform(0, 0.05, 50)]  # small turns
    quats[50:60] = Q.from_axis_angle((0, 0, 1), 0.3)  # a fixed axis
    items = rotation_items(quats, resolution)
    err = Q.angles_between(_read_back(items), quats)
    assert np.max(err) <= resolution * (1 + 1e-5)
    decimals = [len(str(v).partition(".")[2]) for v in items]
    assert max(decimals) <= ROTATION_DECIMALS
    full = rotation_items(quats)  # no resolution: ROTATION_DECIMALS for every number
    assert sum(len(str(v)) for v in items) < sum(len(str(v)) for v in full)
    assert rotation_items(quats, resolution) == items  # the same digits every time
    axes = np.array(items, dtype=float).reshape(-1, 4)[:, :3]
    assert np.max(np.abs(np.linalg.norm(axes, axis=1) - 1.0)) <= AXIS_UNIT_TOL  # the spec's unit axis


def test_rotation_numbers_worked_out_together_equal_one_track_at_a_time(monkeypatch):
    rng = np.random.default_rng(11)
    tracks = [(Q.normalize(rng.normal(size=(int(n), 4))), res)
              for n, res in zip(rng.integers(1, 40, 12), [3e-4, 1e-3, 5e-3, 0.02] * 3)]
    monkeypatch.setattr(common, "_ROTATIONS", {})
    alone = [rotation_items(q, res) for q, res in tracks]
    common._ROTATIONS.clear()
    prepare_rotation_items(tracks)
    assert len(common._ROTATIONS) == len(tracks)  # all worked out in the one batch
    assert [rotation_items(q, res) for q, res in tracks] == alone


def test_a_coarse_resolution_writes_short_numbers():
    q = Q.from_axis_angle((0, 0, -1), 1.7453)
    assert rotation_items(q[None, :], 0.01) == [0, 0, -1, 1.75]
    assert rotation_items(Q.identity()[None, :], 0.01) == [0, 0, 1, 0]


# ---------------------------------------------------------------- whole clips, as written

_INTERP = re.compile(r"DEF step2vrml_clip_(\w+)_Rot OrientationInterpolator \{\s*key \[([^\]]*)\]\s*keyValue \[([^\]]*)\]")


@pytest.fixture(scope="module")
def avatar():
    from step2vrml.avatar.loader import load_avatar

    scene, humanoids = load_avatar("default")
    return scene, humanoids[0]


@pytest.mark.parametrize("text", [
    "walk_forward(h, 0.7, 2).",
    ("turn(h, r_shoulder, front, fast), turn(h, r_elbow, rotation(1, 0, 0, -1.2), fast), "
     "par([turn(h, r_shoulder, up, slow), turn(h, r_wrist, rotation(0, 1, 1, 0.8), fast)]), pose_reset(h)."),
    "greet(h), nod(h).",
])
def test_written_clips_stay_within_the_tolerance_at_every_sample(text, avatar):
    """Every joint of the file as written (numbers read back, slerped as a player does) is within 2 mm,
    at its chain's reach, of the nearly unreduced motion at each of that motion's samples."""
    from step2vrml.emit import EmitOptions, animation_part, emit
    from step2vrml.evaluate import evaluate
    from step2vrml.motion.reduce import chain_reach
    from step2vrml.step.library import stdlib_programs
    from step2vrml.step.parser import parse

    scene, humanoid = avatar
    program, library = parse(text, "clip.step"), stdlib_programs()
    reference = evaluate(program, humanoid, library=library, reduction=Reduction("angle", 1e-6))
    reduced = evaluate(program, humanoid, library=library, reduction=Reduction("mm", 2.0))
    part = animation_part(emit("wrl", scene, humanoid, [reduced], EmitOptions(), []), "wrl")
    written = {}
    for name, key, value in _INTERP.findall(part):
        written[name] = (np.array(key.split(), dtype=float) * reduced.duration, _read_back(value.split()))
    assert written
    reach = chain_reach(humanoid.joints)
    worst = 0.0
    for name, track in reference.tracks.items():
        times, quats = written.get(name, (np.zeros(1), track.rotations[:1]))  # left out: stays at its start
        got = _player(times, quats, track.times) if len(times) > 1 else np.tile(quats[0], (len(track.times), 1))
        chord = 2 * reach.get(name, LEVER_FALLBACK_M) * np.sin(0.5 * Q.angles_between(got, track.rotations))
        worst = max(worst, float(np.max(chord)))
    assert worst <= 0.002 * (1 + 1e-6), f"{worst * 1000:.3f} mm"
