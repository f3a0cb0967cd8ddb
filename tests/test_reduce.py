"""Timing tables, the easing profile, dense eased sampling and keyframe reduction."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from step2vrml.motion import quat as Q
from step2vrml.motion import reduce as R
from step2vrml.motion import timing as T

SETTINGS = settings(max_examples=60, deadline=None)


@pytest.mark.parametrize(
    "kind, amount, tempo, seconds",
    [
        ("fast", None, 60.0, 1.0),  # the thesis: fast is one beat, a beat a second at 60 bpm
        ("slow", None, 60.0, 3.0),
        ("very_fast", None, 60.0, 0.5),
        ("very_slow", None, 60.0, 5.0),
        ("intermedium", None, 60.0, 2.0),
        ("normal", None, 60.0, 2.0),
        ("fast", None, 120.0, 0.5),  # doubling the tempo halves every relative duration
        ("slow", 2.0, 60.0, 6.0),
        ("beat", 4.0, 120.0, 2.0),
        ("beats", None, 30.0, 2.0),
        ("second", 2.0, 120.0, 2.0),  # explicit units ignore the tempo
        ("seconds", 0.25, 60.0, 0.25),
        ("ms", 500.0, 90.0, 0.5),
        ("millisecond", 20.0, 60.0, 0.02),
        ("s", 3.0, 60.0, 3.0),
        ("minute", 1.0, 60.0, 60.0),
    ],
)
def test_duration_seconds(kind, amount, tempo, seconds):
    assert math.isclose(T.duration_seconds(kind, amount, tempo), seconds)


@pytest.mark.parametrize("kind", ["quick", "secs", "", "Fast"])
def test_unknown_duration_word(kind):
    assert T.duration_seconds(kind, 1.0, 60.0) is None
    assert kind not in T.DURATION_WORDS


def test_tables_and_tempo():
    assert T.DEFAULT_TEMPO_BPM == 60.0 and T.beats_to_seconds(3) == 3.0
    assert T.SPEED_BEATS["fast"] == 1.0 and T.SPEED_BEATS["slow"] == 3.0
    assert set(T.SPEED_BEATS) | set(T.UNIT_SECONDS) <= set(T.DURATION_WORDS)
    for bad in (0.0, -60.0, math.inf, math.nan):
        with pytest.raises(ValueError):
            T.beats_to_seconds(1.0, bad)


def test_ease_profile():
    u = np.linspace(0, 1, 1001)
    e = T.ease(u)
    assert T.ease(0.0) == 0.0 and T.ease(1.0) == 1.0 and math.isclose(T.ease(0.5), 0.5)
    assert np.all(np.diff(e) >= 0)  # monotone
    assert T.ease_velocity(0.0) == 0.0 and T.ease_velocity(1.0) == 0.0
    # the velocity is the derivative of the profile
    assert np.allclose(np.gradient(e, u)[1:-1], T.ease_velocity(u)[1:-1], atol=1e-3)
    assert np.allclose(T.ease(1 - u), 1 - e)  # symmetric: ease-in mirrors ease-out
    assert T.ease(-0.5) == 0.0 and T.ease(2.0) == 1.0  # clipped outside [0, 1]


@pytest.mark.parametrize("t0, t1, sps, n", [(0.0, 1.0, 30, 31), (2.0, 2.5, 30, 16), (0.0, 0.01, 30, 2), (1.0, 1.0, 30, 2)])
def test_sample_times(t0, t1, sps, n):
    ts = R.sample_times(t0, t1, sps)
    assert len(ts) == n and ts[0] == t0 and ts[-1] == t1
    assert np.all(np.diff(ts) <= 1.0 / sps + 1e-12) and np.all(np.diff(ts) >= 0)


def test_eased_rotation_samples_follow_the_curve():
    q0 = Q.from_axis_angle((0, 1, 0), 0.3)
    q1 = -Q.from_axis_angle((1, 0, 0), 1.2)  # other hemisphere on purpose
    ts, qs = R.sample_eased_rotation(q0, q1, 1.0, 3.0)
    assert qs.shape == (len(ts), 4) and np.allclose(qs[0], q0) and np.allclose(abs(qs[-1] @ q1), 1.0)
    assert np.all(np.einsum("ij,ij->i", qs[1:], qs[:-1]) > 0)
    total = Q.angle_between(q0, q1)
    done = np.array([Q.angle_between(q0, q) for q in qs]) / total
    assert np.allclose(done, T.ease((ts - 1.0) / 2.0), atol=1e-7)


def test_instant_changes_are_jumps():
    ts, qs = R.sample_eased_rotation(Q.identity(), Q.from_axis_angle((0, 0, 1), 1.0), 2.0, 2.0)
    assert ts.tolist() == [2.0, 2.0] and np.allclose(qs[0], Q.identity())
    ts, ps = R.sample_eased_position((0, 0, 0), (0, 0, 0.7), 1.0, 1.0)
    assert ts.tolist() == [1.0, 1.0] and np.allclose(ps, [(0, 0, 0), (0, 0, 0.7)])


def test_eased_position_samples():
    ts, ps = R.sample_eased_position((0, 0, 0), (0, 0, 0.7), 0.0, 1.0)
    assert np.allclose(ps[:, 2], 0.7 * T.ease(ts)) and np.allclose(ps[:, :2], 0)


def _max_rotation_error(times, quats, keep):
    err = 0.0
    for i, j in zip(keep[:-1], keep[1:]):
        if j - i < 2:
            continue
        dt = times[j] - times[i]
        u = np.zeros(j - i - 1) if dt <= 0 else (times[i + 1 : j] - times[i]) / dt
        interp = Q.slerp(quats[i], quats[j], u)
        err = max(err, float(np.max(Q.angles_between(interp, quats[i + 1 : j]))))
    return math.degrees(err)


def _eased_track(segments):
    """Concatenate eased turns (target, duration) into one dense track, as the evaluator does."""
    times, quats, t, q = [], [], 0.0, Q.identity()
    for target, dur in segments:
        ts, qs = R.sample_eased_rotation(q, target, t, t + dur)
        if quats:
            qs = qs * np.sign(qs[0] @ quats[-1][-1])
            ts, qs = ts[1:], qs[1:]
        times.append(ts), quats.append(qs)
        t, q = t + dur, qs[-1]
    return np.concatenate(times), np.concatenate(quats)


def test_a_smooth_eased_turn_loses_most_keys():
    times, quats = _eased_track([(Q.from_axis_angle((1, 0, 0), -math.pi / 2), 2.0),
                                 (Q.from_axis_angle((0, 1, 1), 2.0), 3.0),
                                 (Q.identity(), 1.0)])
    keep = R.reduce_rotation_keys(times, quats, tol_deg=0.5)
    ratio = len(keep) / len(times)
    print(f"eased turns: {len(times)} keys -> {len(keep)} ({ratio:.0%})")
    assert keep[0] == 0 and keep[-1] == len(times) - 1 and np.all(np.diff(keep) > 0)
    assert _max_rotation_error(times, quats, keep) <= 0.5
    assert ratio < 0.35


@SETTINGS
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(0.1, 3.0)), min_size=1, max_size=4),
       st.floats(0.05, 5.0))
def test_rotation_reduction_stays_within_tolerance(turns, tol):
    segs = [(Q.from_axis_angle((x, y, z + 1e-3), 2.5 * abs(x)), dur) for x, y, z, dur in turns]
    times, quats = _eased_track(segs)
    keep = R.reduce_rotation_keys(times, quats, tol_deg=tol)
    assert keep[0] == 0 and keep[-1] == len(times) - 1
    assert _max_rotation_error(times, quats, keep) <= tol + 1e-9


@SETTINGS
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(0.0, 2.0)), min_size=1, max_size=5),
       st.floats(1e-4, 0.05))
def test_position_reduction_stays_within_tolerance(moves, tol):
    times, points, t, p = [], [], 0.0, np.zeros(3)
    for x, y, z, dur in moves:
        ts, ps = R.sample_eased_position(p, p + (x, y, z), t, t + dur)
        times.append(ts), points.append(ps)
        t, p = t + dur, ps[-1]
    times, points = np.concatenate(times), np.concatenate(points)
    keep = R.reduce_position_keys(times, points, tol_m=tol)
    assert keep[0] == 0 and keep[-1] == len(times) - 1
    for i, j in zip(keep[:-1], keep[1:]):
        dt = times[j] - times[i]
        u = np.zeros(j - i - 1) if dt <= 0 else (times[i + 1 : j] - times[i]) / dt
        interp = points[i] + (points[j] - points[i]) * u[:, None]
        assert np.all(np.linalg.norm(interp - points[i + 1 : j], axis=1) <= tol + 1e-12)


@pytest.mark.parametrize("n", [0, 1, 2])
def test_tiny_tracks_keep_everything(n):
    keep = R.reduce_rotation_keys(np.arange(n, dtype=float), np.tile(Q.identity(), (n, 1)))
    assert keep.tolist() == list(range(n))


def test_constant_and_linear_tracks_reduce_to_their_ends():
    times = np.linspace(0, 10, 500)
    assert R.reduce_rotation_keys(times, np.tile(Q.identity(), (500, 1))).tolist() == [0, 499]
    line = np.column_stack([times, 2 * times, -times])
    assert R.reduce_position_keys(times, line).tolist() == [0, 499]


def test_jumps_at_one_time_are_kept():
    times = np.array([0.0, 1.0, 1.0, 2.0])
    a, b = Q.identity(), Q.from_axis_angle((0, 0, 1), 1.0)
    keep = R.reduce_rotation_keys(times, np.array([a, a, b, b]))
    assert keep.tolist() == [0, 1, 2, 3]


def test_bad_shapes_are_errors():
    with pytest.raises(ValueError):
        R.reduce_rotation_keys([0.0, 1.0], np.zeros((2, 3)))
    with pytest.raises(ValueError):
        R.reduce_position_keys([1.0, 0.0], np.zeros((2, 3)))


def test_ten_thousand_keys_reduce_within_tolerance():
    n = 10_000
    times = np.linspace(0, 300, n)
    angle = 1.2 * np.sin(times / 3.0)
    quats = np.column_stack([np.cos(angle / 2), np.sin(angle / 2), np.zeros(n), np.zeros(n)])
    keep = R.reduce_rotation_keys(times, quats, tol_deg=0.5)
    assert _max_rotation_error(times, quats, keep) <= 0.5
    assert len(keep) < n / 10


def test_tracks_reduced_together_keep_what_each_keeps_alone():
    a = _eased_track([(Q.from_axis_angle((1, 0, 0), -1.5), 2.0), (Q.identity(), 1.0)])
    b = _eased_track([(Q.from_axis_angle((0, 1, 1), 2.0), 3.0)])
    tiny = (np.array([0.0]), Q.identity()[None, :])
    empty = (np.zeros(0), np.zeros((0, 4)))
    tracks = [a, empty, b, tiny, a]
    together = R.reduce_rotation_tracks(tracks, 0.3)
    assert [k.tolist() for k in together] == [R.reduce_rotation_keys(t, q, 0.3).tolist() for t, q in tracks]
    moves = [(np.linspace(0, 1, 40), np.column_stack([np.sin(np.linspace(0, 3, 40)), np.zeros(40), np.zeros(40)])),
             (np.array([0.0, 1.0]), np.zeros((2, 3)))]
    assert [k.tolist() for k in R.reduce_position_tracks(moves, 1e-3)] == \
        [R.reduce_position_keys(t, p, 1e-3).tolist() for t, p in moves]


def _max_chord_error(times, quats, keep, reach):
    err = 0.0
    for i, j in zip(keep[:-1], keep[1:]):
        if j - i < 2:
            continue
        dt = times[j] - times[i]
        u = np.zeros(j - i - 1) if dt <= 0 else (times[i + 1 : j] - times[i]) / dt
        interp = Q.slerp(quats[i], quats[j], u)
        err = max(err, float(np.max(2 * reach * np.sin(0.5 * Q.angles_between(interp, quats[i + 1 : j])))))
    return err


@SETTINGS
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(0.1, 3.0)), min_size=1, max_size=4),
       st.floats(0.0005, 0.01), st.floats(0.01, 0.9))
def test_reach_reduction_keeps_every_sample_within_tolerance(turns, tol, reach):
    segs = [(Q.from_axis_angle((x, y, z + 1e-3), 2.5 * abs(x)), dur) for x, y, z, dur in turns]
    times, quats = _eased_track(segs)
    keep = R.reduce_reach_tracks([(times, quats)], [reach], tol)[0]
    assert keep[0] == 0 and keep[-1] == len(times) - 1
    assert _max_chord_error(times, quats, keep, reach) <= tol * (1 + 1e-6)


def test_a_long_chain_keeps_more_keys_than_a_short_one():
    times, quats = _eased_track([(Q.from_axis_angle((1, 0, 0), -1.5), 2.0), (Q.identity(), 1.0)])
    arm = R.reduce_reach_tracks([(times, quats)], [0.7], 0.002)[0]
    finger = R.reduce_reach_tracks([(times, quats)], [0.02], 0.002)[0]
    assert len(finger) < len(arm)
    # tracks reduced together keep what each keeps alone
    both = R.reduce_reach_tracks([(times, quats), (times, quats)], [0.7, 0.02], 0.002)
    assert [k.tolist() for k in both] == [arm.tolist(), finger.tolist()]


def test_chain_reach_adds_the_segments_below():
    from step2vrml.avatar.model import Joint

    def joint(name, y, parent=None, children=(), length=None):
        return Joint(name, name, None, np.array([0.0, y, 0.0]), parent, list(children), segment_length=length)

    joints = {"shoulder": joint("shoulder", 1.4, None, ["elbow"], 0.3),
              "elbow": joint("elbow", 1.1, "shoulder", ["wrist"], 0.25),
              "wrist": joint("wrist", 0.85, "elbow", [], 0.18),
              "lonely": joint("lonely", 0.0)}
    reach = R.chain_reach(joints)
    assert reach == pytest.approx({"shoulder": 0.73, "elbow": 0.43, "wrist": 0.18})  # no geometry: no reach


@pytest.mark.parametrize("text, mode, tol", [("angle:0.5", "angle", 0.5), ("mm:2", "mm", 2.0), ("mm", "mm", 2.0),
                                             ("angle", "angle", 0.5), (" mm:0.25 ", "mm", 0.25)])
def test_reduction_options(text, mode, tol):
    r = R.Reduction.parse(text)
    assert (r.mode, r.tol) == (mode, tol)


@pytest.mark.parametrize("text", ["cm:2", "mm:x", "mm:0", "angle:-1", "mm:nan", "mm:inf", ""])
def test_bad_reduction_options(text):
    with pytest.raises(ValueError):
        R.Reduction.parse(text)


def test_mm_mode_drops_tracks_that_never_move_and_keeps_held_poses():
    from step2vrml.avatar.loader import load_avatar
    from step2vrml.evaluate import evaluate
    from step2vrml.step.parser import parse

    humanoid = load_avatar("default")[1][0]
    program = parse("turn(h, l_shoulder, front, fast), turn(h, l_elbow, rotation(1, 0, 0, 0.001), fast), "
                    "wait(time(2, second)).", "test.step")
    angle = evaluate(program, humanoid, reduction=R.Reduction.parse("angle:0.5"))
    mm = evaluate(program, humanoid, reduction=R.Reduction.parse("mm:2"))
    assert {"l_shoulder", "l_elbow"} <= set(angle.tracks)
    assert "l_elbow" not in mm.tracks  # its forearm's far end moves well under 2 mm
    held = mm.tracks["l_shoulder"]  # driven to a non-rest pose and held there: kept
    assert np.allclose(held.rotations[-1], angle.tracks["l_shoulder"].rotations[-1])
    assert Q.angle_between(held.rotations[-1], Q.identity()) > 1.0
