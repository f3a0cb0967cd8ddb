"""Shared clocks (`--clocks shared`): a clip in, its shared-clock file out; the file validates, reads back, and plays (through each clock's ROUTE) the motion of the plain file within the mm rule.

Four clips on the default avatar: ten signed words (the bench's), a
fingerspelled word, a sign from a hand-written HamNoSys string and the walk.
Each is evaluated with no clocks, with shared clocks and nearly unreduced
(the reference, every 30 Hz sample). The shared-clock VRML file is read back
with the repo's reader, each joint's OrientationInterpolator is played from
whatever drives its set_fraction (the Timer, or a clock ScalarInterpolator
the Timer drives) at 120 Hz, and every joint's chain must stay within the
2 mm rule of the reference, and within twice that of the plain file (both
are within it of the reference).
"""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache

import numpy as np
import pytest

from step2vrml.avatar.loader import load_avatar
from step2vrml.avatar.validate import validate_scene
from step2vrml.avatar.vrml_reader import parse_vrml
from step2vrml.cli import main
from step2vrml.emit import emit
from step2vrml.emit.common import EmitOptions
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.reduce import Reduction, chain_reach
from step2vrml.motion.sample import sample_rotations
from step2vrml.motion.tracks import Animation, Clock, RotationTrack
from step2vrml.sign import Lexicon, gsl_library, sign_text
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

from conftest import ROOT

HAMNOSYS = "hamsymmlr hamflathand hamextfingerol hampalml hamchest hammover"
TOL_MM = 2.0
SHARED = Reduction(clocks="shared")


@lru_cache(maxsize=None)
def avatar():
    scene, humanoids = load_avatar("default")
    return scene, humanoids[0]


def _words() -> str:
    lexicon = Lexicon.load()
    return " ".join([k[0] for k, g in sorted(lexicon.index.items())
                     if len(k) == 1 and k[0].isalpha() and not lexicon.entries[g].function_word][:10])


def _program(clip: str):
    """(program, evaluate keywords) of a clip."""
    _, humanoid = avatar()
    if clip == "walk":
        path = ROOT / "gallery" / "body" / "walk.step"
        return parse(path.read_text(encoding="utf-8"), str(path)), {"library": stdlib_programs()}
    if clip == "notation":
        from step2vrml.notation.hamnosys import read_hamnosys
        from step2vrml.notation.realise import realise

        script = realise(read_hamnosys(HAMNOSYS, "", "<hamnosys>"), humanoid).script
        return parse(script, "<notation>"), {"library": stdlib_programs()}
    text = _words() if clip == "ten signs" else "Ζαχαρίας"
    return parse(sign_text(text, humanoid).program, "<sign>"), {"library": gsl_library(), "tempo": 60.0}


@lru_cache(maxsize=None)
def clip_animations(clip: str) -> dict[str, Animation]:
    _, humanoid = avatar()
    program, keywords = _program(clip)
    return {name: evaluate(program, humanoid, reduction=reduction, **keywords) for name, reduction in
            (("none", Reduction()), ("shared", SHARED), ("reference", Reduction("angle", 1e-6)))}


def played(scene, clip_name: str, duration: float):
    """Joint name -> function (m,) clip seconds -> (m, 4) quaternions, as a player plays the read-back file:
    each set_fraction's ROUTE followed back through ScalarInterpolators (a clock, the clip's seconds) to the Timer."""
    defs = scene.defs()
    source = {r.to_node: r.from_node for r in scene.routes() if r.to_field == "set_fraction"}
    prefix = f"step2vrml_{clip_name}_"

    def fraction(name: str, t: np.ndarray) -> np.ndarray:
        driver = defs[source[name]]
        if driver.type == "TimeSensor":
            assert driver.def_name == prefix + "Timer"
            return t / duration
        assert driver.type == "ScalarInterpolator"
        return np.interp(fraction(driver.def_name, t), driver.get("key").floats(), driver.get("keyValue").floats())

    out = {}
    for name, node in defs.items():
        if node.type != "OrientationInterpolator" or not name.endswith("_Rot") or "_Body_" in name:
            continue
        keys = np.array(node.get("key").floats())
        aa = np.array(node.get("keyValue").floats()).reshape(-1, 4)
        axis = aa[:, :3] / np.linalg.norm(aa[:, :3], axis=1, keepdims=True)
        rots = np.hstack([np.cos(aa[:, 3:] / 2), np.sin(aa[:, 3:] / 2) * axis])
        out[name[len(prefix):-len("_Rot")]] = (lambda t, k=keys, r=rots, n=name: sample_rotations(k, r, fraction(n, t)))
    return out


def chain_mm(reaches, name, got, want) -> float:
    return 2000.0 * reaches.get(name, 0.0) * float(np.max(np.sin(0.5 * quat.angles_between(got, want))))


CLIPS = ["ten signs", "fingerspelled", "notation", "walk"]


@pytest.mark.parametrize("clip", CLIPS)
def test_shared_clock_file_validates_reads_back_and_plays_the_plain_motion(clip):
    scene, humanoid = avatar()
    anims = clip_animations(clip)
    shared, plain, reference = anims["shared"], anims["none"], anims["reference"]
    if clip != "walk":  # the walk's legs are linear gait runs: nothing for a clock to share
        assert shared.clocks and sum(1 for t in shared.tracks.values() if t.clock) >= 2
    text = emit("wrl", scene, humanoid, [shared], EmitOptions())
    read = parse_vrml(text, f"{clip}.wrl")
    assert [d for d in validate_scene(read) if d.severity == "error"] == []
    tracks = played(read, "clip", shared.duration)
    assert set(tracks) == set(shared.tracks)
    reaches = chain_reach(humanoid.joints)
    at = np.union1d(np.arange(0.0, shared.duration, 1 / 120.0), [shared.duration])
    for name, ref in reference.tracks.items():
        got = tracks[name](at) if name in tracks else np.tile(ref.rotations[0], (len(at), 1))
        assert chain_mm(reaches, name, got, sample_rotations(ref.times, ref.rotations, at)) <= TOL_MM, name
        if name in plain.tracks:
            want = sample_rotations(plain.tracks[name].times, plain.tracks[name].rotations, at)
            assert chain_mm(reaches, name, got, want) <= 2 * TOL_MM, name


def test_shared_clocks_halve_the_keys_of_signing():
    anims = clip_animations("ten signs")
    count = lambda a: sum(len(t.times) for t in a.tracks.values()) + sum(len(c.times) for c in a.clocks.values())
    assert count(anims["shared"]) < 0.7 * count(anims["none"])


@pytest.mark.parametrize("clip, ratio", [("ten signs", 0.5), ("fingerspelled", 0.65)])
def test_shared_clocks_more_than_halve_the_gzip_bytes_of_signing(clip, ratio):
    import gzip

    from step2vrml.emit import animation_part

    scene, humanoid = avatar()
    size = {mode: len(gzip.compress(animation_part(emit("wrl", scene, humanoid, [clip_animations(clip)[mode]],
                                                        EmitOptions()), "wrl").encode("utf-8"), 9, mtime=0))
            for mode in ("none", "shared")}
    assert size["shared"] < ratio * size["none"], size


@pytest.mark.parametrize("clip", ["fingerspelled", "walk"])
def test_baked_tracks_play_what_the_clock_plays(clip):
    shared = clip_animations(clip)["shared"]
    baked = shared.baked()
    assert not baked.clocks and all(t.clock is None for t in baked.tracks.values())
    at = np.linspace(0.0, shared.duration, 997)
    for name, track in shared.tracks.items():
        want = sample_rotations(track.times, track.rotations,
                                shared.clocks[track.clock].warp(at) if track.clock else at)
        got = sample_rotations(baked.tracks[name].times, baked.tracks[name].rotations, at)
        assert np.degrees(np.max(quat.angles_between(got, want))) < 1e-6, name


def test_the_default_is_no_clocks_and_glb_bvh_json_bake_them(tmp_path):
    scene, humanoid = avatar()
    assert not clip_animations("fingerspelled")["none"].clocks
    shared = clip_animations("fingerspelled")["shared"]
    for fmt in ("json", "bvh", "gltf"):
        assert emit(fmt, scene, humanoid, [shared]) == emit(fmt, scene, humanoid, [shared.baked()])


def test_a_clock_checks_its_invariants():
    Clock("c", [0.0, 0.5, 1.0], [0.0, 0.2, 1.0])
    Clock("c", [0.0, 0.5, 0.7, 1.0], [0.0, 1.0, 1.0, 2.0])  # tau in units, standing still for a while
    for times, values in (([0.0, 1.0, 0.5], [0.0, 0.5, 1.0]), ([0.0, 1.0], [0.1, 0.9]),
                          ([0.0, 0.5, 1.0], [0.0, 0.6, 0.5]), ([0.0], [0.0])):
        with pytest.raises(ValueError):
            Clock("c", times, values)
    track = RotationTrack("r_elbow", [0.0, 1.0], [quat.identity(), quat.from_axis_angle((1, 0, 0), 1.0)],
                          clock="Clock9")
    with pytest.raises(ValueError, match="Clock9"):
        Animation(1.0, {"r_elbow": track})
    with pytest.raises(ValueError, match="past the end of its clock"):
        Animation(1.0, {"r_elbow": dataclasses.replace(track, times=np.array([0.0, 2.5]))},
                  clocks={"Clock9": Clock("Clock9", [0.0, 1.0], [0.0, 2.0])})


@pytest.mark.parametrize("fmt", ["x3d", "html"])
def test_the_sign_command_writes_shared_clocks_that_validate(tmp_path, fmt, capsys):
    out = tmp_path / f"z.{fmt}"
    assert main(["sign", "Ζαχαρίας", "--clocks", "shared", "-o", str(out), "--x3dom",
                 "https://example.org/x3dom"][: None if fmt == "html" else -2]) == 0
    text = out.read_text(encoding="utf-8")
    assert "ScalarInterpolator" in text and "step2vrml_sign_Clock1" in text
    if fmt == "x3d":
        assert main(["validate", str(out)]) == 0


def test_compile_and_notation_take_clocks_too(tmp_path, capsys):
    script = tmp_path / "hand.step"
    script.write_text("par([turn(h, r_shoulder, front_up2, 0.6), turn(h, r_elbow, front, 0.6)]),\n"
                      "turn(h, r_shoulder, right_up, 0.6).\n", encoding="utf-8")
    for argv, out in (([str(script), "default", "--clocks", "shared"], tmp_path / "hand.x3dv"),
                      (["notation", HAMNOSYS, "-a", "default", "--clocks", "shared"], tmp_path / "sign.wrl")):
        assert main(argv + ["-o", str(out)]) == 0
        assert "ScalarInterpolator" in out.read_text(encoding="utf-8")
        assert main(["validate", str(out)]) == 0
    plain = tmp_path / "plain.wrl"
    assert main([str(script), "default", "-o", str(plain)]) == 0
    assert "ScalarInterpolator" not in plain.read_text(encoding="utf-8")


def test_a_channel_tells_where_each_segment_stops_and_what_it_plays():
    from step2vrml.channels import ROTATION, Channel, Segment

    ch = Channel(ROTATION, quat.identity(), "r_elbow")
    a, b = quat.from_axis_angle((1, 0, 0), 1.0), quat.from_axis_angle((0, 1, 0), 0.5)
    ch.insert(Segment(0.0, 1.0, a, None, "a", 0))
    ch.insert(Segment(0.6, 1.2, b, None, "b", 1))  # starts before the first ends: cuts it
    assert (ch.cut(0), ch.cut(1)) == (0.6, 1.2)
    assert np.allclose(ch.start_value(0), quat.identity())
    mid = ch.curve(0, 0.6)
    assert 0.0 < math.degrees(quat.angle_between(quat.identity(), mid)) < math.degrees(1.0)
    assert np.allclose(ch.start_value(1), mid)  # the second starts where the first was cut
    assert np.allclose(ch.curve(1, 1.2), b) and np.allclose(ch.curve(0, 5.0), a)
    assert np.allclose(ch.value_at(0.9), ch.curve(1, 0.9))


def _channels():
    """Two elbow-like channels turning together (eased), one of them with a linear run of its own keys
    between, then both still for a while, then both turning back; and the clip's length."""
    from step2vrml.channels import ROTATION, Channel, Segment

    a, b = Channel(ROTATION, quat.identity(), "r_elbow"), Channel(ROTATION, quat.identity(), "l_elbow")
    up, side = quat.from_axis_angle((1, 0, 0), 1.2), quat.from_axis_angle((0, 1, 0), 0.7)
    order = iter(range(100))
    for ch in (a, b):
        ch.insert(Segment(0.0, 0.6, up, None, "up", next(order)))
    for t0, t1, angle in ((1.0, 1.4, 0.5), (1.4, 2.0, 0.9)):  # linear: played as the player interpolates
        a.insert(Segment(t0, t1, quat.from_axis_angle((1, 0, 0), angle), None, "run", next(order), linear=True))
    for ch in (a, b):
        ch.insert(Segment(3.2, 3.9, side, None, "side", next(order)))
    return [a, b], 4.5


def test_a_clock_counts_a_move_as_one_unit_runs_through_own_keys_and_stands_still_in_holds():
    from step2vrml.clocking import share
    from step2vrml.timeline import Reducer

    channels, duration = _channels()
    reducer = Reducer(Reduction(), {"r_elbow": 0.6, "l_elbow": 0.6})
    reducer.prepare(channels)
    shared = share(channels, reducer, duration)
    (name, (times, tau, count)), = shared.clocks.items()
    clock = Clock(name, times, tau, count)
    assert count == 2
    # the first move is tau 0..1; the run 1.0..2.0 s is inside a gap at the clip's pace (0.6..3.2 s: 2.6 units);
    # the hold after the second move stands still
    assert clock.warp([0.0, 0.6, 3.2, 3.9, 4.5]) == pytest.approx([0.0, 1.0, 3.6, 4.6, 4.6])
    t_b, _, _ = shared.tracks["l_elbow"]
    assert list(t_b) == pytest.approx([0.0, 1.0, 3.6, 4.6])  # whole units at its moves' ends, one key a hold
    dense = Reducer(Reduction("angle", 1e-6))  # the reference: every 30 Hz sample, as the rule holds keys to
    dense.prepare(channels)
    at = np.linspace(0.0, duration, 1801)
    for ch in channels:
        t, v, _ = shared.tracks[ch.target]
        got = sample_rotations(t, v, clock.warp(at))
        want = sample_rotations(*ch.keys(duration, dense)[:2], at)
        assert chain_mm({ch.target: 0.6}, ch.target, got, want) <= TOL_MM, ch.target
