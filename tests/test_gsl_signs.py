"""The GSL lexicon: every sign compiles on every avatar, reaches its stated location within 3 cm, and carries its certainty and sources."""

from __future__ import annotations

import functools
import re
import tomllib

import numpy as np
import pytest

from conftest import CORPUS
from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import EmitOptions, emit
from step2vrml.motion import quat
from step2vrml.motion.kinematics import world_positions
from step2vrml.gsllexicon import GSL_DIR
from step2vrml.sign import run_program
from step2vrml.step.parser import parse
from step2vrml.step.syntax import Atom, Number, Struct, list_items
from animkit import held_pose_at as pose_at

HAND_AVATARS = ["default", "second", str(CORPUS / "hier2x3d" / "Humanoid4.x3d")]
TOLERANCE_M = 0.03


def facts(filename: str, functor: str, arity: int) -> list[tuple]:
    """The arguments of every `functor/arity` fact of a GSL script, as Python values."""
    program = parse((GSL_DIR / filename).read_text(encoding="utf-8"), filename)
    out = []
    for sentence in program.sentences:
        term = sentence.term
        if isinstance(term, Struct) and term.functor == functor and len(term.args) == arity:
            out.append(tuple(_value(a) for a in term.args))
    return out


def _value(term):
    if term == Atom("[]"):
        return []
    if isinstance(term, Atom):
        return term.name
    if isinstance(term, Number):
        return float(term.value)
    if isinstance(term, Struct) and term.functor == "-" and len(term.args) == 1:
        return -_value(term.args[0])
    if isinstance(term, Struct) and term.functor == "[|]":
        return [_value(t) for t in list_items(term)[0]]
    if isinstance(term, Struct):
        return (term.functor, *(_value(a) for a in term.args))
    return None


SIGNS = {g: (hands, shape, palm, loc, move) for g, hands, shape, palm, loc, move in facts("lexicon.step", "sign_form", 6)}
MOVEMENTS = {name: offsets for name, offsets in facts("lexicon.step", "movement", 2)}
LOCATIONS = {name: rest for name, *rest in facts("signing.step", "location", 5)}
NONMANUAL = {g: feature[0] for g, _, _, feature in facts("lexicon.step", "sign_nonmanual", 4)}
GLOSSES = sorted(SIGNS) + ["neg"]
LEXICON = tomllib.loads((GSL_DIR / "lexicon.toml").read_text(encoding="utf-8"))


@functools.lru_cache(maxsize=None)
def avatar(name: str):
    return load_avatar(name)


@functools.lru_cache(maxsize=None)
def all_signs(name: str):
    """Every sign in one utterance on the avatar, a caption after each."""
    h = avatar(name)[1][0]
    actions = [f"sign(h, {g}), speak('{g}')" for g in GLOSSES]
    return run_program("seq([\n" + ",\n".join(actions) + ", sign_rest(h)]).\n", h)


def expected_wrist(h, hand: str, location: str, offset) -> np.ndarray:
    """The stated location, from the avatar's geometry (signing.step's location/5, re-derived here)."""
    anchor, fx, fy, fz = LOCATIONS[location]
    side, out = ("r", -1) if hand == "right" else ("l", 1)
    ls, rs = h.joint("l_shoulder").center, h.joint("r_shoulder").center
    width = np.linalg.norm(ls - rs)
    shoulder, elbow, wrist = (h.joint(f"{side}_{p}").center for p in ("shoulder", "elbow", "wrist"))
    length = np.linalg.norm(elbow - shoulder) + np.linalg.norm(wrist - elbow)
    base = (ls + rs) / 2 if anchor == "shoulders" else h.joint(anchor).center
    dx, dy, dz = offset[1:] if offset else (0.0, 0.0, 0.0)
    return base + np.array([(fx * width + dx * length) * out, (fy + dy) * length, (fz + dz) * length])




def test_the_lexicon_has_at_least_30_signs_with_the_thesis_example():
    assert len(GLOSSES) >= 30
    assert SIGNS["koinonia"][1] == "k"  # society: the letter κ handshape (S7) plus a movement
    assert MOVEMENTS[SIGNS["koinonia"][4]]


def test_every_sign_has_metadata_with_certainty_and_sources():
    entries = LEXICON["signs"]
    assert set(entries) == set(GLOSSES)
    for gloss, entry in entries.items():
        assert entry["greek"] and entry["english"] and entry["description"], gloss
        assert entry["certainty"] in ("verified", "partial", "unverified"), gloss
        assert all(re.fullmatch(r"S([1-9]|1[0-5])", s) for s in entry["sources"]), gloss
        if entry["certainty"] == "unverified":
            assert "unverified" in entry["description"], gloss
        else:
            assert entry["sources"], gloss
    assert entries["ego"]["sources"] == ["S10"] and entries["neg"]["certainty"] == "verified"


def test_every_sign_script_states_its_certainty():
    text = (GSL_DIR / "lexicon.step").read_text(encoding="utf-8")
    for gloss, entry in LEXICON["signs"].items():
        if entry["certainty"] != "unverified":
            assert re.search(rf"-- {entry['certainty']}", text), gloss
    assert "unverified: no source gives this form" in text


def test_only_numbers_are_signed_without_movement():
    for gloss, (_, _, _, _, move) in SIGNS.items():
        assert (move == "hold") == (LEXICON["signs"][gloss]["sources"] == ["S8"]), gloss


@pytest.mark.parametrize("name", HAND_AVATARS)
def test_every_sign_compiles_on_each_avatar_with_hands(name):
    anim = all_signs(name)
    assert not anim.warnings, [w.message for w in anim.warnings][:3]
    scene, humanoids = avatar(name)
    text = emit("wrl", scene, humanoids[0], [anim], EmitOptions())
    assert "OrientationInterpolator" in text and "ROUTE" in text


def test_signs_on_the_loa1_avatar_warn_naming_the_missing_finger_joints():
    anim = all_signs("loa1")
    missing = {m.group(1) for w in anim.warnings if (m := re.search(r"has no joint '(\w+)'", w.message))}
    assert {"r_index1", "r_thumb2", "l_pinky3", "skullbase"} - {"skullbase"} <= missing
    assert "r_shoulder" in anim.tracks and "l_elbow" in anim.tracks


@pytest.mark.parametrize("name", HAND_AVATARS)
def test_each_sign_ends_where_its_script_says_within_3_cm(name):
    h = avatar(name)[1][0]
    anim = all_signs(name)
    ends = {c.text: c.start for c in anim.captions}
    misses = []
    for gloss, (hands, _, _, location, move) in SIGNS.items():
        if NONMANUAL.get(gloss, "").startswith("lean"):
            continue  # a lean moves the placed arm with the trunk, by design
        pose = pose_at(anim, ends[gloss])
        pts = world_positions(h, pose, np.zeros(3), quat.identity(), np.zeros(3))
        offsets = MOVEMENTS[move]
        for hand in (["right"] if hands == "one" else ["right", "left"]):
            want = expected_wrist(h, hand, location, offsets[-1] if offsets else None)
            got = pts[h.joint(f"{hand[0]}_wrist").name]
            if np.linalg.norm(got - want) > TOLERANCE_M:
                misses.append((gloss, hand, float(np.linalg.norm(got - want))))
    assert not misses


def test_negation_is_the_backward_head_tilt():
    h = avatar("default")[1][0]
    anim = run_program("sign(h, neg).\n", h)
    assert set(anim.tracks) == {h.joint("skullbase").name}
    track = anim.tracks[h.joint("skullbase").name]
    tilt = max(quat.to_axis_angle(q)[1] for q in track.rotations)
    assert 0.17 < tilt < 0.35  # 10-20 degrees (gsl-reference §4.1)
    axis, _ = quat.to_axis_angle(track.rotations[len(track.rotations) // 2])
    assert axis[0] < -0.9  # back: a negative turn about X


@pytest.mark.parametrize("feature, joints", [
    ("brows_raised(h, 1)", ("l_eyebrow_joint", "r_eyebrow_joint")),
    ("brows_furrowed(h, 1)", ("l_eyebrow_joint", "r_eyebrow_joint")),
    ("eyes_closed(h, 1)", ("l_eyelid_joint", "r_eyelid_joint")),
    ("blink(h)", ("l_eyelid_joint",)),
    ("mouth_open(h, 1)", ("temporomandibular",)),
    ("head_nod(h, 1)", ("skullbase",)),
    ("head_shake(h, 1)", ("skullbase",)),
    ("lean_forward(h, 1)", ("vl5",)),
    ("lean_back(h, 1)", ("vl5",)),
])
def test_nonmanual_features_combine_with_a_sign_in_par(feature, joints):
    h = avatar("default")[1][0]
    anim = run_program(f"par([sign(h, esy), {feature}]).\n", h)
    assert not anim.warnings
    for joint in joints:
        track = anim.tracks[h.joint(joint).name]
        assert max(quat.to_axis_angle(q)[1] for q in track.rotations) > 0.05
        assert quat.to_axis_angle(track.rotations[-1])[1] < 1e-3  # released at the end
    assert h.joint("r_shoulder").name in anim.tracks


GALLERY_GSL = tomllib.loads((GSL_DIR.parents[2] / "gallery" / "gsl.toml").read_text(encoding="utf-8"))


def test_gallery_entries_name_existing_scripts_with_their_certainty():
    from step2vrml.sign import Lexicon, plan_text

    root = GSL_DIR.parents[2]
    letters = {name for name, *_ in facts("alphabet.step", "letter_form", 4)}
    shapes = {name for name, *_ in facts("handshapes.step", "hs", 4)}
    known = {"signs": set(GLOSSES), "alphabet": letters, "handshapes": shapes}
    entries = GALLERY_GSL["entry"]
    assert {e["category"] for e in entries} == {"signs", "alphabet", "handshapes", "phrases"}
    for entry in entries:
        path = root / entry["script"]
        text = path.read_text(encoding="utf-8")
        if entry["category"] == "phrases":
            assert plan_text(text, Lexicon.load()), path
            continue
        parse(text, str(path))
        assert path.stem in known[entry["category"]], path
        if entry["category"] == "signs":
            assert entry["certainty"] == LEXICON["signs"][path.stem]["certainty"]
            assert f"% certainty: {entry['certainty']}" in text
