"""A path's keys sharing one ease: path_part's arithmetic, the checker and the evaluator on its arguments, and the wrist's speed along realised circles and arcs (hand-written HamNoSys) against the old stop at every key."""

from __future__ import annotations

import functools
import re

import numpy as np
import pytest
from animkit import state_at

from step2vrml.avatar.loader import load_avatar
from step2vrml.check import check
from step2vrml.diagnostics import StepError
from step2vrml.evaluate import Evaluator, Limits, evaluate
from step2vrml.motion import quat
from step2vrml.motion.kinematics import joint_world_position
from step2vrml.motion.timing import ease, ease_inverse, eased_part, path_part
from step2vrml.notation import paths
from step2vrml.notation.hamnosys import read_hamnosys
from step2vrml.notation.realise import realise
from step2vrml.step.library import combine, stdlib_programs
from step2vrml.step.parser import parse

# ------------------------------------------------------------------ path_part's arithmetic


@pytest.mark.parametrize("n", [1, 2, 3, 7, 8, 12, 16])
def test_the_parts_of_a_path_chain_to_exactly_the_whole_ease(n):
    parts = [path_part(k, n) for k in range(n)]
    assert parts[0][0] == 0.0 and parts[-1][1] == 1.0
    assert all(a < b for a, b in parts)
    assert all(parts[k][1] == parts[k + 1][0] for k in range(n - 1))  # the joins are one number
    for a, b in parts:  # each part runs exactly from its start value to its target
        assert eased_part(0.0, (a, b)) == 0.0 and eased_part(1.0, (a, b)) == 1.0
    # key k covers progress k/n .. (k+1)/n: chained, the parts are the whole path's one ease
    t = np.linspace(0.0, 1.0, 2001)
    bounds = np.array(parts)
    keys = np.clip(np.searchsorted(bounds[:, 1], t, side="right"), 0, n - 1)
    chained = np.array([(k + eased_part((u - bounds[k, 0]) / (bounds[k, 1] - bounds[k, 0]), parts[k])) / n
                        for u, k in zip(t, keys)])
    assert np.max(np.abs(chained - ease(t))) < 1e-12
    # the speed (d progress / d t of the whole path) is the same on both sides of every join, zero at the ends only
    h = 1e-7
    for k in range(n - 1):
        (a0, b0), (a1, b1) = parts[k], parts[k + 1]
        left = (1.0 - eased_part(1.0 - h / (b0 - a0), (a0, b0))) / n / h
        right = eased_part(h / (b1 - a1), (a1, b1)) / n / h
        assert left == pytest.approx(right, rel=1e-4) and left > 0.01
    assert eased_part(h / parts[0][1], parts[0]) / n / h < 1e-6


def test_ease_inverse_is_exact_and_symmetric():
    for s in (0.0, 1e-9, 0.125, 1 / 3, 0.5, 0.9, 1.0):
        assert ease(ease_inverse(s)) == pytest.approx(s, abs=1e-15)
    for s in (0.0, 0.125, 0.25, 0.375, 0.5):  # exact complements: the mirror is exact too
        assert ease_inverse(1.0 - s) == 1.0 - ease_inverse(s)
    assert ease_inverse(0.0) == 0.0 and ease_inverse(1.0) == 1.0 and ease_inverse(0.5) == 0.5


@pytest.mark.parametrize("k, n", [(2, 2), (0, 0), (-1, 3), (0, 10**7)])
def test_path_part_refuses_a_key_outside_its_path(k, n):
    with pytest.raises(ValueError):
        path_part(k, n)


# ------------------------------------------------------------------ the checker and the evaluator


def check_messages(text: str) -> list[str]:
    found = check(parse(text, "c.step"), None, library=stdlib_programs())
    return [f"{d.span.line}:{d.span.column}: {d.message}" for d in found]


def test_check_accepts_path_parts_as_durations():
    assert check_messages("seq([turn(h, r_elbow, front, path_part(1, 0, 2)), turn(h, r_elbow, up, path_part(1, 1, 2)),"
                          " move(h, root, up, path_part(time(2, second), 0, 1)), wait(path_part(fast, 3, 4))]).") == []


@pytest.mark.parametrize("duration, expected", [
    ("path_part(1, 2, 2)", "1:38: path_part's key K counts from 0 and must be below N = 2, not 2"),
    ("path_part(1, 0, 0)", "1:41: path_part's number of keys N must be a whole number from 1 to 1000000, not 0"),
    ("path_part(1, -1, 3)", "1:38: path_part's key K must be a whole number from 0 to 1000000, not -1"),
    ("path_part(1, 0.5, 3)", "1:38: path_part's key K must be a whole number from 0 to 1000000, not 0.5"),
    ("path_part(-1, 0, 3)", "1:35: a duration cannot be negative (-1 beats)"),
    ("path_part(fsat, 0, 3)", "1:35: unknown duration 'fsat'; did you mean 'fast'?"),
    ("path_part(path_part(1, 0, 2), 0, 3)",
     "1:35: a path part's first argument is the whole path's duration, not another part"),
])
def test_bad_path_parts_are_located_errors_in_check_and_at_run_time(duration, expected):
    text = f"turn(h, r_elbow, front, {duration})."
    assert check_messages(text) == [expected]
    h = humanoid()
    if "fsat" in duration:
        return  # the evaluator names an unknown word the same way (actions.seconds); checked above
    with pytest.raises(StepError) as err:
        evaluate(parse(text, "c.step"), h)
    d = err.value.diagnostics[0]
    assert d.span is not None and d.span.line == 1
    assert "path_part" in d.message or "negative" in d.message or "part" in d.message


def test_a_path_part_lasts_its_share_of_the_whole_and_the_parts_add_up():
    h = humanoid()
    text = "seq([" + ", ".join(f"turn(h, r_elbow, {d}, path_part(2, {k}, 4))"
                           for k, d in enumerate(("front", "up", "left", "down"))) + "]), wait(0)."
    anim = evaluate(parse(text, "c.step"), h)
    assert anim.duration == pytest.approx(2.0, abs=1e-12)


# ------------------------------------------------------------------ realised movements: the hand moves on


@functools.cache
def humanoid():
    return load_avatar("default")[1][0]


CIRCLE = "hamfinger2 hamextfingeru hampalmd hamchest hamcircleo"
ARC = "hamflathand hamextfingero hampalmd hamchest hammover hamarcu"
CIRCLES = "hamfist hamextfingero hampalml hamshoulders hamcirclel hamrepeatcontinue"


def old_script(script: str) -> str:
    """The script with each key eased alone (T / N), as the realiser timed keys before paths shared one ease."""
    return re.sub(r"path_part\(([\d.]+), (\d+), (\d+)\)", lambda m: f"{float(m[1]) / int(m[3]):.4f}", script)


def wrist_speeds(script: str, ts: np.ndarray, played: bool) -> np.ndarray:
    """m/s of the right wrist between consecutive times: the timeline's exact curve, or the reduced
    tracks as a player interpolates them."""
    h = humanoid()
    wrist = h.joint("r_wrist").name
    if played:
        anim = evaluate(parse(script, "s.step"), h, library=stdlib_programs())
        poses = [state_at(anim, t)[0] for t in ts]
    else:
        ev = Evaluator(combine(parse(script, "s.step"), stdlib_programs()), h, seed=0, tempo=None, objects=None,
                       limits=Limits(), strict=False, name="s")
        ev.run(None)
        chans = [ch for ch in ev.timeline.channels.values() if ch.kind == "rotation"]
        poses = [{ch.target: ch.value_at(t) for ch in chans} for t in ts]
    pts = np.array([joint_world_position(h, p, wrist, np.zeros(3), quat.identity(), np.zeros(3)) for p in poses])
    return np.linalg.norm(np.diff(pts, axis=0), axis=1) / np.diff(ts)


@pytest.mark.parametrize("text, keys", [(CIRCLE, 16), (ARC, 8), (CIRCLES, 32)])
def test_the_wrist_moves_on_through_every_key_of_a_circle_or_an_arc(text, keys):
    r = realise(read_hamnosys(text, "path"), humanoid())
    assert len(re.findall(r"path_part\(", r.script)) == keys
    t0, t1 = r.movements[0].start, r.movements[-1].end
    first = (t1 - t0) * ease_inverse(1 / keys)  # the first key's end, the last key's start: the path's inside
    ts = np.linspace(t0 + first, t1 - first, 241)
    for played in (False, True):
        v = wrist_speeds(r.script, ts, played)
        assert v.min() > 0.3 * np.median(v), (played, v.min(), np.median(v))
    old = wrist_speeds(old_script(r.script), ts, False)
    assert old.min() < 0.05 * np.median(old)  # the old realisation stopped at the keys inside


def test_a_single_key_a_reversal_and_a_corner_still_stop():
    h = humanoid()
    for text in ("hamfinger2 hamextfingeru hampalmd hamchest hammoveu",
                 "hamfinger2 hamextfingeru hampalmd hamchest hammoveu hamrepeatreverse",
                 "hamfinger2 hamextfingeru hampalmd hamchest hamseqbegin hammoveu hammover hamseqend",
                 "hamfinger2 hamextfingeru hampalmd hamchest hammoveo hamzigzag",
                 "hamflathand hamextfingero hampalmd hamchest hamnodding"):
        assert "path_part" not in realise(read_hamnosys(text, "x"), h).script, text


def test_flows_are_decided_per_join():
    circle = paths.circular(np.array([0.0, 0.0, 1.0]), None, 0.4, "c")
    assert paths.flows(circle) == [True] * (paths.CIRCLE_KEYS - 1)
    back = circle.then(circle.reversed_back())
    assert paths.flows(back)[paths.CIRCLE_KEYS - 1] is False  # the turn back is a reversal
    hold = paths.Path(circle.keys + paths.hold(0.3).keys + paths.hold(0.3).keys)
    assert paths.flows(hold)[-2:] == [False, None]  # coming to rest stops; still on both sides abstains


def test_a_handshape_changing_over_a_path_runs_beside_its_keys_not_before_them():
    # Before, the change's par([shape over the whole path, first key]) lasted the whole path, so the
    # hand reached its first key and waited there: this arc took 0.875 s instead of 0.5 (the sign 2.175 for 1.8).
    h = humanoid()
    r = realise(read_hamnosys("hamfist hamextfingeru hampalmd hamchest hammover hamarcu hamflathand", "x"), h)
    assert "par([ham_handshape(h, right, flat" in r.script and "seq([ham_place(h, right" in r.script
    anim = evaluate(parse(r.script, "s.step"), h, library=stdlib_programs())
    assert anim.duration == pytest.approx(r.duration, abs=1e-3)
    t0, t1 = r.movements[0].start, r.movements[-1].end
    first = (t1 - t0) * ease_inverse(1 / 8)
    v = wrist_speeds(r.script, np.linspace(t0 + first, t1 - first, 121), False)
    assert v.min() > 0.3 * np.median(v)
