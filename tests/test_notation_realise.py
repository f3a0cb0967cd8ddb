"""The notation realiser: hand-written HamNoSys strings performed on three avatars and measured by forward kinematics; the two real sets' report numbers."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from animkit import deg, held_pose_at
from conftest import CORPUS, SHARED

from step2vrml.avatar.loader import load_avatar
from step2vrml.motion import quat
from step2vrml.motion.kinematics import site_position, world_positions, world_rotations
from step2vrml.notation import paths, space
from step2vrml.notation.hamnosys import read_hamnosys
from step2vrml.notation.lexicon import load_lexicon
from step2vrml.notation.realise import realise
from step2vrml.notation.report import evaluate_script, report

AVATARS = ["default", "second", str(CORPUS / "hier2x3d" / "Humanoid4.x3d")]
FINGERS = ("index", "middle", "ring", "pinky")
ORIENT = "hamextfingero hampalmd"  # fingers out, palm down: every finger's bend shows

# name -> (HamNoSys, what each of index..pinky does: s straight, S straight but spread, f flexed, c curved,
# h hooked, H hooked hard with the knuckle bent too, b bent at the knuckle only)
SHAPES = {
    "fist": ("hamfist", "ffff"), "flat": ("hamflathand", "ssss"), "finger2": ("hamfinger2", "sfff"),
    "finger23": ("hamfinger23", "ssff"), "finger23spread": ("hamfinger23spread", "ssff"),
    "finger2345": ("hamfinger2345", "SSSS"), "pinch12": ("hampinch12", "csss"), "pinchall": ("hampinchall", "cccc"),
    "pinch12open": ("hampinch12open", "csss"), "cee12": ("hamcee12", "cfff"), "ceeall": ("hamceeall", "cccc"),
    "cee12open": ("hamceeopen", "cfff"),
    "hooked": ("hamflathand hamfingerhookmod", "hhhh"), "bent": ("hamflathand hamfingerstraightmod", "bbbb"),
    "round": ("hamflathand hamfingerbendmod", "cccc"), "dblhooked": ("hamflathand hamdoublehooked", "HHHH"),
}
# (extfidir, palmor) -> expected finger direction and palm normal
ORIENTATIONS = [("o", "d", "o", "d"), ("u", "l", "u", "l"), ("l", "d", "l", "d"), ("uo", "d", "uo", "do"),
                ("o", "l", "o", "l"), ("u", "d", "u", "o"), ("ol", "u", "ol", "u")]
LOCATIONS = [("chin", "hamtouch", "touch"), ("forehead", "hamclose", "close"), ("chest", "hamtouch", "touch"),
             ("nose", "", None), ("stomach", "hamtouch", "touch"), ("shoulders", "", None),
             ("ear", "hamtouch", "touch"), ("cheek", "hamclose", "close"), ("neutralspace", "", None)]
STRINGS = {
    **{f"shape_{k}": f"{v[0]} {ORIENT} hamchest" for k, v in SHAPES.items()},
    **{f"orient_{e}_{p}": f"hamflathand hamextfinger{e} hampalm{p} hamneutralspace" for e, p, _, _ in ORIENTATIONS},
    **{f"loc_{n}": f"hamfinger2 hamextfingeru hampalml ham{n} {c}" for n, c, _ in LOCATIONS},
    "tip_chin": "hamfinger2 hamextfingeru hampalml hamindexfinger hamfingertip hamchin hamtouch",
    "tip_cheek_curled": "hamfist hamextfingeru hampalml hamindexfinger hamfingertip hamcheek hamtouch",
    "mirror": "hamsymmlr hamflathand hamextfingerol hampalml hamchest hammover",
    "repeat": "hamfinger2 hamextfingeru hampalmd hamchest hammoveo hamrepeatfromstart",
    "reverse": "hamfinger2 hamextfingeru hampalmd hamchest hammoveu hamrepeatreverse",
    "seq": "hamfinger2 hamextfingeru hampalmd hamchest hamseqbegin hammoveu hammover hamseqend",
    "par": "hamfinger2 hamextfingeru hampalmd hamchest hamparbegin hammoveu hammover hamparend",
}


@functools.cache
def humanoid(name: str):
    return load_avatar(name)[1][0]


@functools.cache
def performed(avatar: str):
    """Every string realised and evaluated in one program: (realisations, caption start times, animation)."""
    h = humanoid(avatar)
    results = {k: realise(read_hamnosys(s, k), h) for k, s in STRINGS.items()}
    body = ",\n".join(f"speak('{k}'), {r.action}" for k, r in results.items())
    program = "seq([\n" + body + "]).\n"
    anim = evaluate_script(program, h, "test")
    starts = {c.text: c.start for c in anim.captions}
    return results, starts, anim


def held(avatar: str, key: str, at: float | None = None) -> dict:
    """World joint positions (by canonical name) at `at` beats into sign `key`, else in its final hold."""
    results, starts, anim = performed(avatar)
    r = results[key]
    t = r.duration - paths.DEFAULTS["rest"] - paths.DEFAULTS["hold"] / 2 if at is None else at
    h = humanoid(avatar)
    pose = held_pose_at(anim, starts[key] + t)
    pts = world_positions(h, pose, np.zeros(3), quat.identity(), np.zeros(3))
    rots = world_rotations(h, pose)
    canon = {j.name: j.canonical for j in h.joints.values()}
    return {canon[n]: p for n, p in pts.items()}, {canon[n]: q for n, q in rots.items()}


def bend(h, pts, a, b, c) -> float:
    """Degrees the chain a->b->c bends at b, beyond its bend at rest."""
    def angle(p):
        u, v = p[b] - p[a], p[c] - p[b]
        return math.degrees(math.acos(np.clip(np.dot(u, v) / np.linalg.norm(u) / np.linalg.norm(v), -1, 1)))
    rest = {n: h.joint(n).center for n in (a, b, c)}
    return angle(pts) - angle(rest)


def hand_measures(pts, side="r"):
    """(finger axis, palm normal, reference point) of a hand from its world joint positions."""
    wrist, knuckle = pts[f"{side}_wrist"], pts[f"{side}_middle1"]
    axis = (knuckle - wrist) / np.linalg.norm(knuckle - wrist)
    thumbward = pts[f"{side}_index1"] - pts[f"{side}_pinky1"]
    thumbward = thumbward - np.dot(thumbward, axis) * axis
    normal = np.cross(thumbward, axis) * (1 if side == "r" else -1)
    return axis, normal / np.linalg.norm(normal), wrist + 0.55 * (knuckle - wrist)


def test_every_string_reads_and_realises_without_dropping_a_symbol():
    h = humanoid("default")
    for key, text in STRINGS.items():
        sign = read_hamnosys(text, key)
        r = realise(sign, h)
        assert not sign.warnings and not r.problems, (key, sign.warnings, r.problems)
        assert "% " in r.script and r.script.endswith(").\n")


@pytest.mark.parametrize("avatar", AVATARS)
def test_each_base_handshape_gives_the_flexions_it_names(avatar):
    h = humanoid(avatar)
    # Humanoid4's r_pinky3 center lies above its r_pinky2 (a slip in the corpus file), so its little
    # finger's bends cannot be measured from joint centers; its other fingers are.
    fingers = FINGERS[:3] if "Humanoid4" in avatar else FINGERS
    wrong = []
    for name, (_, pattern) in SHAPES.items():
        pts, _ = held(avatar, f"shape_{name}")
        for finger, want in zip(fingers, pattern):
            j = [f"r_{finger}{k}" for k in range(4)]
            mcp, pip = bend(h, pts, "r_wrist", j[1], j[2]), bend(h, pts, j[1], j[2], j[3])
            # "s" allows 10.5: finger23spread's index spreads exactly 10 degrees, which this bend includes,
            # and a bound of 10 flipped on the last bits of the arm's rotations
            ok = {"f": mcp > 60 and pip > 60, "s": abs(mcp) < 10.5 and abs(pip) < 10,
                  "S": abs(mcp) < 15 and abs(pip) < 10,
                  "c": 20 < mcp + pip < 150 and mcp < 70, "h": mcp < 30 and pip > 60,
                  "b": mcp > 60 and pip < 20, "H": 20 < mcp < 60 and pip > 80}[want]
            if not ok:
                wrong.append((name, finger, want, round(mcp), round(pip)))
    assert not wrong


@pytest.mark.parametrize("avatar", AVATARS)
def test_extended_finger_direction_and_palm_within_15_degrees(avatar):
    misses = []
    for ext, pal, want_f, want_p in ORIENTATIONS:
        pts, _ = held(avatar, f"orient_{ext}_{pal}")
        axis, normal, _ = hand_measures(pts)
        fa, pa = deg(axis, space.direction(want_f)), deg(normal, space.direction(want_p))
        if fa > 15 or pa > 15:
            misses.append((ext, pal, round(fa, 1), round(pa, 1)))
    assert not misses


@pytest.mark.parametrize("avatar", AVATARS)
def test_located_signs_reach_the_avatars_target_within_3_cm_and_contact_within_1_cm(avatar):
    h = humanoid(avatar)
    b = space.body(h)
    misses = []
    for name, _, contact in LOCATIONS:
        pts, _ = held(avatar, f"loc_{name}")
        _, _, ref = hand_measures(pts)
        loc = None if name == "neutralspace" else name
        want = space.target_point(b, loc, -1.0, None, contact)
        miss = float(np.linalg.norm(ref - want))
        surface, _, _ = space.surface_point(b, loc, -1.0)
        if miss > 0.03 or (contact == "touch" and float(np.linalg.norm(ref - surface)) > 0.01):
            misses.append((name, round(miss * 100, 1)))
    assert not misses


@pytest.mark.parametrize("avatar", AVATARS)
def test_face_targets_sit_on_the_face_and_body_targets_on_the_body(avatar):
    b = space.body(humanoid(avatar))
    pt = {n: space.surface_point(b, n, -1.0)[0] for n in ("forehead", "eyes", "nose", "lips", "chin", "chest",
                                                              "stomach")}
    heights = [pt[n][1] for n in ("forehead", "eyes", "nose", "lips", "chin")]
    assert heights == sorted(heights, reverse=True)
    for n in ("forehead", "nose", "chin"):
        assert 0.04 < pt[n][2] - b.skullbase[2] < 0.14, n  # in front of the skull's base, on the face
        assert abs(pt[n][1] - b.skullbase[1]) < 0.15, n
    assert pt["chin"][1] > b.shoulders[1] > pt["chest"][1] > pt["stomach"][1]


@pytest.mark.parametrize("avatar", AVATARS)
def test_mirrored_two_handed_signs_are_mirror_images_within_2_degrees(avatar):
    results, _, _ = performed(avatar)
    for at in (None, results["mirror"].movements[0].end):
        _, rots = held(avatar, "mirror", at)
        for joint in ("shoulder", "elbow", "wrist", "index1", "thumb2"):
            left, right = rots[f"l_{joint}"], space.mirror_quat(rots[f"r_{joint}"])
            assert math.degrees(quat.angle_between(left, right)) < 2.0, (joint, at)
    assert [m.hand for m in results["mirror"].movements] == ["right", "left"]


@pytest.mark.parametrize("avatar", AVATARS)
def test_a_named_hand_part_touches_the_place_and_a_curled_one_falls_back_to_the_palm(avatar):
    h = humanoid(avatar)
    b = space.body(h)
    _, starts, anim = performed(avatar)
    results, _, _ = performed(avatar)
    r = results["tip_chin"]
    pose = held_pose_at(anim, starts["tip_chin"] + r.duration - paths.DEFAULTS["rest"] - paths.DEFAULTS["hold"] / 2)
    if "r_index_distal_tip" in h.sites:
        tip = site_position(h, pose, "r_index_distal_tip")
    else:
        pts = world_positions(h, pose, np.zeros(3), quat.identity(), np.zeros(3))
        c2, c3 = pts[h.joint("r_index2").name], pts[h.joint("r_index3").name]
        tip = c3 + 0.8 * (c3 - c2)
    surface, _, _ = space.surface_point(b, "chin", -1.0)
    assert np.linalg.norm(tip - surface) < 0.01
    pts, _ = held(avatar, "tip_cheek_curled")  # a fist's index tip is not where the rest pose has it
    _, _, ref = hand_measures(pts)
    assert np.linalg.norm(ref - space.surface_point(b, "cheek", -1.0)[0]) < 0.01
    assert "tip2 at hamchin" in r.script


def _moves(avatar: str, key: str):
    """[(label, displacement of the reference point over that movement)] of the right hand."""
    results, _, _ = performed(avatar)
    out = []
    for mv in results[key].movements:
        a, _ = held(avatar, key, mv.start)
        b, _ = held(avatar, key, mv.end)
        out.append((mv.label, hand_measures(b)[2] - hand_measures(a)[2]))
    return out


@pytest.mark.parametrize("avatar", AVATARS[:2])
def test_repetitions_and_brackets_give_the_movements_in_order(avatar):
    def dirs(key):
        return [(label, "".join(c for c, axis, sign in (("u", 1, 1), ("d", 1, -1), ("l", 0, 1), ("r", 0, -1),
                                                        ("o", 2, 1), ("i", 2, -1)) if d[axis] * sign > 0.02))
                for label, d in _moves(avatar, key)]

    assert dirs("repeat") == [("hammoveo", "o"), ("(return)", "i"), ("hammoveo", "o")]
    assert dirs("reverse") == [("hammoveu", "u"), ("hammoveu_back", "d")]
    assert dirs("seq") == [("hammoveu", "u"), ("hammover", "r")]
    assert dirs("par") == [("hammoveu+hammover", "ur")]


def test_the_generated_script_names_the_symbols_and_compiles_alone():
    h = humanoid("default")
    r = realise(read_hamnosys(STRINGS["mirror"], "mirror"), h)
    assert "hamflathand" in r.script and "hammover" in r.script and "hamextfingerol" in r.script
    anim = evaluate_script(r.script, h)
    assert not anim.warnings
    # The flat hand's fingers stay within 2 mm of rest, so (mm reduction) only its thumb gets a track.
    assert {"r_shoulder", "l_shoulder", "r_thumb1"} <= {h.joints[n].canonical for n in anim.tracks}


def test_a_symbol_the_realiser_cannot_perform_is_a_warning_with_its_position():
    h = humanoid("default")
    sign = read_hamnosys("hamflathand hamextfingero hampalmd hamchest hammoveo hamrepeatfromstart", "x")
    from dataclasses import replace

    from step2vrml.notation import model as m

    rpt = sign.manual.items[-1]
    odd = replace(rpt, items=(m.CircularMotion(axis="q", pos=4),), repetition="fromstart")
    r = realise(replace(sign, manual=replace(sign.manual, items=sign.manual.items[:-1] + (odd,))), h)
    assert [(p.symbol, p.pos) for p in r.problems] == [("hamcircleq", 4)]
    assert "symbol 4" in r.problems[0].message


SETS = {"gsl": SHARED / "sign-notation" / "gsl-dicta-sign-hamnosys.json", "ngt": SHARED / "sign-notation" / "ngt-sigml"}


@functools.cache
def set_report(name: str):
    lexicon = load_lexicon(SETS[name])
    return lexicon, report(lexicon, humanoid("default"))


@pytest.mark.parametrize("name, size", [("gsl", 889), ("ngt", 1102)])
def test_at_least_95_percent_of_each_set_is_realised_with_at_most_one_dropped_symbol(name, size):
    _, rep = set_report(name)
    assert rep.entries == size and rep.full + rep.partial + rep.failed == size
    good = sum(1 for n in rep.per_entry.values() if 0 <= n <= 1)
    assert good >= 0.95 * size, (good, rep.dropped.most_common(10))
    assert sum(rep.dropped.values()) == sum(n for n in rep.per_entry.values() if n > 0)


@pytest.mark.parametrize("name", ["gsl", "ngt"])
def test_a_sample_of_each_set_evaluates_without_warnings(name):
    lexicon, _ = set_report(name)
    h = humanoid("default")
    entries = [e for e in lexicon.entries if e.sign is not None]
    for entry in entries[:: len(entries) // 4][:4]:
        anim = evaluate_script(realise(entry.sign, h).script, h)
        assert not [w for w in anim.warnings if "overlap" in w.message.lower()], entry.id
        assert anim.tracks
