"""Text to sign: normalisation, lookup (multi-word first), fingerspelling, co-articulation, --speed, SRT fitting and the `sign` command."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from conftest import ROOT
from step2vrml.avatar.loader import load_avatar
from step2vrml.cli import main
from step2vrml.diagnostics import StepError
from step2vrml.motion import quat
from step2vrml.sign import Item, Lexicon, fit_cue, normalize, plan_text, sign_text
from step2vrml.srt import Cue, parse_srt, read_srt

SRT = ROOT / "tests" / "cases" / "srt"


@functools.lru_cache(maxsize=None)
def lexicon():
    return Lexicon.load()


@functools.lru_cache(maxsize=None)
def humanoid():
    return load_avatar("default")[1][0]


@pytest.mark.parametrize("text, expected", [
    ("Καλημέρα!", "καλημερα"),
    ("ΚΟΙΝΩΝΊΑ, εγώ.", "κοινωνια εγω"),
    ("Νίκος", "νικοσ"),
    ("προϊόν; «ναι»", "προιον ναι"),
    ("  ΑΎΡΙΟ   θα  ", "αυριο θα"),
])
def test_greek_normalisation(text, expected):
    assert normalize(text) == expected


def test_a_known_phrase_gives_the_expected_signs_and_letters():
    items = plan_text("Καλή μέρα! Εγώ, η κοινωνία και ο Νίκος δεν...", lexicon())
    assert [(i.kind, i.value) for i in items] == [
        ("sign", "kalimera"),  # the two-word entry before the single words
        ("sign", "ego"), ("spell", "η"), ("sign", "koinonia"), ("spell", "και"),
        ("spell", "ο"), ("spell", "νικοσ"), ("sign", "den")]
    assert [i.priority for i in items if i.kind == "spell"] == [0, 0, 0, 1]  # function words lowest


def test_signing_captions_the_words_as_written_and_keeps_certainty_in_the_metadata():
    result = sign_text("κοινωνία Νίκος", humanoid())
    texts = [c.text for c in result.animation.captions]
    assert texts == ["κοινωνία", "Νίκος"]  # the words as written: the certainty is in the metadata
    assert "fingerspell(h, right, 'νικοσ')" in result.program
    assert result.info(lexicon()) == ("κοινωνια: sign ΚΟΙΝΩΝΙΑ (partial; sources: S7)",
                                      "νικοσ: fingerspelled ν-ι-κ-ο-σ")


@functools.lru_cache(maxsize=None)
def three_signs(speed: float = 1.0):
    return sign_text("εγώ κοινωνία εσύ", humanoid(), speed=speed)


def test_no_return_to_rest_between_consecutive_signs():
    from step2vrml.motion.kinematics import world_positions

    h = humanoid()
    anim = three_signs().animation
    wrist = h.joint("r_wrist")
    first, last = anim.captions[0].start + 0.8, anim.duration - 0.6  # the last 0.6 s: back to rest
    times = sorted({float(t) for tr in anim.tracks.values() for t in tr.times if first < t < last})
    assert len(times) > 10
    away = []
    for t in times:
        pose = {}
        for name, tr in anim.tracks.items():
            i = int(np.searchsorted(tr.times, t + 1e-9, side="right")) - 1
            pose[name] = tr.rotations[max(0, i)]
        pts = world_positions(h, pose, np.zeros(3), quat.identity(), np.zeros(3))
        away.append(np.linalg.norm(pts[wrist.name] - wrist.center))
    assert min(away) > 0.2  # the wrist never comes back near its rest place between signs
    track = anim.tracks[h.joint("r_shoulder").name]
    assert quat.to_axis_angle(track.rotations[0])[1] < 1e-6  # rest at the start
    assert quat.to_axis_angle(track.rotations[-1])[1] < 1e-6  # and at the end


def test_a_hand_the_next_sign_does_not_use_goes_back_to_rest_and_the_used_hand_goes_straight_on():
    from step2vrml.motion.kinematics import world_positions
    from animkit import held_pose_at, state_at

    h = humanoid()
    anim = sign_text("καλημέρα φίλος ευχαριστώ", h).animation  # one-handed, two-handed, one-handed
    filos, thanks = anim.captions[1].start, anim.captions[2].start
    lw, rw = h.joint("l_wrist"), h.joint("r_wrist")
    left_fingers = [j.name for j in h.joints.values() if j.name.startswith("l_") and j.name[2:-1] in
                    ("thumb", "index", "middle", "ring", "pinky")]

    def away(pose, joint):
        return np.linalg.norm(world_positions(h, pose)[joint.name] - joint.center)

    assert away(held_pose_at(anim, thanks - 0.05), lw) > 0.2  # ΦΙΛΟΣ holds the left hand up, shaped
    assert max(quat.angle_between(held_pose_at(anim, thanks - 0.05)[n], quat.identity())
               for n in left_fingers if n in anim.tracks) > 1.0
    settled = held_pose_at(anim, thanks + 0.8)  # a transition takes at most 0.8 beats (signing.step)
    assert away(settled, lw) < 0.005
    assert all(quat.angle_between(settled.get(n, quat.identity()), quat.identity()) < 1e-3 for n in left_fingers)
    steps = np.linspace(filos + 0.5, anim.duration - 0.7, 60)  # the right hand never drops toward rest
    assert min(away(state_at(anim, float(t))[0], rw) for t in steps) > 0.2


def test_speed_retimes_the_whole_utterance():
    slow, fast = three_signs(1.0).animation.duration, three_signs(2.0).animation.duration
    assert fast == pytest.approx(slow / 2, rel=0.02)


def _item(value, duration, priority):
    return Item("spell", value, (value,), priority, "fingerspelled", duration)


def test_fitting_compresses_before_it_drops():
    cue = Cue(1, 0.0, 2.0, "", None)
    mild = fit_cue(cue, [_item("α", 1.2, 3), _item("β", 1.2, 1)], speed=1.0, max_compression=1.5)
    assert mild.compression == pytest.approx(1.2) and not mild.dropped
    items = [_item("α", 1.5, 3), _item("το", 1.0, 0), _item("β", 1.5, 1), _item("γ", 1.0, 1)]
    hard = fit_cue(cue, items, speed=1.0, max_compression=1.5)
    assert [d.value for d in hard.dropped] == ["το", "γ"]  # function word first, then lowest priority, latest
    assert [i.value for i in hard.items] == ["α", "β"] and hard.compression == pytest.approx(1.5)


def test_srt_parsing_and_its_errors():
    cues = read_srt(SRT / "too_short.srt")
    assert [(c.start, c.end, c.text) for c in cues] == [(0.5, 4.5, "Καλημέρα!"), (5.0, 6.5, "Η κοινωνία και εγώ.")]
    with pytest.raises(StepError) as err:
        read_srt(SRT / "bad_timing.srt")
    assert err.value.diagnostics[0].span.line == 6
    with pytest.raises(StepError, match="before it starts"):
        read_srt(SRT / "backwards.srt")
    with pytest.raises(StepError, match="no cues"):
        parse_srt("\n\n")


def test_the_sign_command_writes_a_compiled_file(tmp_path, capsys):
    out, script = tmp_path / "phrase.x3d", tmp_path / "phrase.step"
    assert main(["sign", "Εγώ, κοινωνία!", "-a", "default", "-o", str(out), "--script", str(script)]) == 0
    assert "<HAnimHumanoid" in out.read_text(encoding="utf-8") and "sign(h, koinonia)" in script.read_text()
    err = capsys.readouterr().err
    assert "κοινωνια -> ΚΟΙΝΩΝΙΑ (partial)" in err and "not verified" in err


def test_the_sign_command_reports_compression_and_dropping(tmp_path, capsys):
    out = tmp_path / "cues.wrl"
    assert main(["sign", "--srt", str(SRT / "too_short.srt"), "-a", "default", "-o", str(out)]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("step2vrml sign: cue")]
    assert len(lines) == 2
    assert "fits" in lines[0]
    assert "compressed x" in lines[1] and "dropped" in lines[1] and "και" in lines[1]
    assert out.read_text(encoding="utf-8").startswith("#VRML V2.0")


@pytest.mark.parametrize("argv, message", [
    (["sign", "-a", "default"], "either a TEXT"),
    (["sign", "εγώ", "--speed", "0"], "--speed"),
    (["sign", "123 !!", "-a", "default"], "nothing to sign"),
    (["sign", "--srt", str(SRT / "bad_timing.srt")], "bad_timing.srt:6:1: error"),
])
def test_bad_sign_arguments_exit_2_with_a_diagnostic(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


# ---------------------------------------------------------------- grammar markers (gsl-reference §4.1-4.4)


def _rotation_at(anim, joint: str, t: float):
    """(axis, angle) of a joint's local rotation at time t (its last key at or before t)."""
    track = anim.tracks.get(humanoid().joint(joint).name)
    if track is None:
        return np.array([0.0, 0.0, 1.0]), 0.0
    i = int(np.searchsorted(track.times, t + 1e-9, side="right")) - 1
    return quat.to_axis_angle(track.rotations[max(0, i)])


def _during_each_caption(anim, joint: str):
    """The joint's (axis, angle) 0.4 s into each caption, by caption text."""
    return {c.text: _rotation_at(anim, joint, c.start + 0.4) for c in anim.captions}


@functools.lru_cache(maxsize=None)
def marked(text: str):
    return sign_text(text, humanoid())


@pytest.mark.parametrize("text, kind, axis", [
    ("Εσύ κωφός;", "question_yn", 0),   # brows raised: turned about X
    ("Εσύ κωφός?", "question_yn", 0),
    ("Τι θέλεις;", "question_wh", 2),   # furrowed: turned about Z (inner ends down)
    ("Πού είναι το σπίτι;", "question_wh", 2),
])
def test_question_brows_span_the_whole_sentence(text, kind, axis):
    result = marked(text)
    assert [m.kind for m in result.markers] == [kind]
    assert result.markers[0].words == tuple(w for i in result.items for w in i.words)
    for caption, (ax, angle) in _during_each_caption(result.animation, "l_eyebrow_joint").items():
        assert angle > 0.25 and abs(ax[axis]) > 0.99, (caption, ax, angle)
    assert _rotation_at(result.animation, "l_eyebrow_joint", result.animation.duration)[1] < 1e-6


def test_a_statement_has_no_question_brows():
    result = marked("Εσύ κωφός.")
    assert not result.markers
    assert "l_eyebrow_joint" not in result.animation.tracks


def test_the_future_particle_is_not_signed_and_leans_the_rest_of_its_clause():
    result = marked("Εγώ θα πάω σχολείο.")
    assert [i.value for i in result.items] == ["ego", "παω", "sxoleio"]  # «θα» itself is not spelled
    (future,) = result.markers
    assert future.kind == "future" and future.words == ("παω", "σχολειο")
    lean = _during_each_caption(result.animation, "vl5")
    captions = [c.text for c in result.animation.captions]
    assert lean[captions[0]][1] < 1e-6  # ΕΓΩ: before the particle, upright
    for caption in captions[1:]:
        ax, angle = lean[caption]
        assert angle > 0.1 and ax[0] > 0.99, caption  # forward: +X turns the trunk toward the viewer


def test_negation_tilts_the_head_back_over_the_predicate_and_moves_the_negator_after_it():
    result = marked("Εγώ δεν θέλω νερό.")
    assert [i.value for i in result.items] == ["ego", "θελω", "nero", "den"]  # NOT after the predicate (S9)
    (neg,) = result.markers
    assert neg.kind == "neg" and neg.words == ("θελω", "νερο", "δεν")
    tilt = _during_each_caption(result.animation, "skullbase")
    captions = [c.text for c in result.animation.captions]
    assert tilt[captions[0]][1] < 1e-6
    for caption in captions[1:]:
        ax, angle = tilt[caption]
        assert angle > 0.2 and ax[0] < -0.99, caption  # back: -X
    assert "sign_under(h, den, [head_tilt_back])" in result.program  # ΔΕΝ's own tilt is not doubled
    assert not result.animation.warnings


def test_markers_nest_and_each_sentence_has_its_own():
    result = marked("Όχι, δεν θα έρθω. Εσύ θα έρθεις;")
    assert [(m.kind, m.words) for m in result.markers] == [
        ("neg", ("οχι",)), ("neg", ("ερθω", "δεν")), ("future", ("ερθω",)),
        ("question_yn", ("εσυ", "ερθεισ")), ("future", ("ερθεισ",))]
    assert not result.animation.warnings


def test_the_sign_command_reports_each_marker(tmp_path, capsys):
    assert main(["sign", "Τι θα φας; Δεν ξέρω.", "-a", "default", "-o", str(tmp_path / "q.wrl")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("step2vrml sign: marker:")]
    assert len(lines) == 3
    assert "wh-question -> brows_furrowed over 'τι φασ'" in lines[0] and "unverified for GSL" in lines[0]
    assert "future" in lines[1] and "unverified" in lines[1] and "thesis" in lines[1]
    assert "head_tilt_back over 'ξερω δεν'" in lines[2] and "S9" in lines[2]


def test_subtitle_cues_keep_their_markers_apart():
    from step2vrml.sign import sign_cues

    cues = [Cue(1, 0.0, 4.0, "Εσύ κωφός;", None), Cue(2, 4.5, 8.0, "Εσύ κωφός;", None)]
    result = sign_cues(cues, humanoid())
    assert [m.kind for m in result.markers] == ["question_yn", "question_yn"]
    assert result.program.count("nm_on(h, brows_raised)") == 2
