"""`step2vrml sign --lexicon`: glosses of a notation lexicon (the Dicta-Sign GSL one, read from ../shared) win over the built-in lexicon, are realised from their HamNoSys, say their source in the metadata only, and co-articulate."""

from __future__ import annotations

import numpy as np
import pytest

from animkit import state_at
from conftest import MODELS, SHARED
from step2vrml.avatar.loader import load_avatar
from step2vrml.cli import main
from step2vrml.motion import quat
from step2vrml.motion.kinematics import world_positions
from step2vrml.sign import Lexicon, sign_text

GSL = SHARED / "sign-notation" / "gsl-dicta-sign-hamnosys.json"


@pytest.fixture(scope="module")
def lexicon():
    if not GSL.is_file():
        pytest.fail(f"the GSL lexicon is missing: expected {GSL}")
    return Lexicon.load().with_notation(GSL)


@pytest.fixture(scope="module")
def humanoid():
    return load_avatar(str(MODELS / "default.wrl"))[1][0]


def test_lexicon_glosses_win_and_say_their_source_only_in_metadata(lexicon, humanoid):
    result = sign_text("Καλημέρα, ευχαριστώ", humanoid, lexicon=lexicon)
    assert [(i.kind, i.value) for i in result.items] == [("notation", "gsl_380"), ("notation", "gsl_905")]
    assert "ham_place(h, right" in result.program and "hamextfingerul" in result.program
    assert [c.text for c in result.animation.captions] == ["Καλημέρα", "ευχαριστώ"]
    info = result.info(lexicon)
    assert info == ("καλημερα: sign ΚΑΛΗΜΕΡΑ (source: Dicta-Sign lexicon (GSL), gsl_380)",
                    "ευχαριστω: sign ΕΥΧΑΡΙΣΤΩ (source: Dicta-Sign lexicon (GSL), gsl_905)")
    built_in = sign_text("ευχαριστώ", humanoid)
    assert [i.kind for i in built_in.items] == ["sign"] and "ham_place" not in built_in.program


def test_a_word_the_lexicon_lacks_is_still_fingerspelled(lexicon, humanoid):
    result = sign_text("ευχαριστώ Ξβζ", humanoid, lexicon=lexicon)  # no such gloss
    assert [i.kind for i in result.items] == ["notation", "spell"]


def test_the_unused_hand_rests_and_the_phrase_does_not_return_to_rest_between_signs(lexicon, humanoid):
    result = sign_text("φίλος ευχαριστώ", humanoid, lexicon=lexicon)  # two-handed, then one-handed
    assert [i.value for i in result.items] == ["gsl_356", "gsl_905"]
    anim = result.animation
    thanks = anim.captions[1].start
    lw, rw = humanoid.joint("l_wrist"), humanoid.joint("r_wrist")

    def wrists(t):
        pose, _, _ = state_at(anim, t)
        pts = world_positions(humanoid, pose, np.zeros(3), quat.identity(), np.zeros(3))
        return np.linalg.norm(pts[lw.name] - lw.center), np.linalg.norm(pts[rw.name] - rw.center)

    left_in_filos, _ = wrists(thanks - 0.1)
    assert left_in_filos > 0.2  # ΦΙΛΟΣ uses both hands
    left_later, right_later = wrists(thanks + 0.9)
    assert left_later < 0.01  # the left hand went back to rest during ΕΥΧΑΡΙΣΤΩ's transition
    right = [wrists(t)[1] for t in np.linspace(thanks - 0.3, thanks + 0.3, 13)]
    assert min(right) > 0.15  # the right hand goes straight from one sign to the next


def test_cli_lexicon_option_writes_the_source_into_the_file(tmp_path, capsys):
    out = tmp_path / "t.x3d"
    assert main(["sign", "ευχαριστώ", "-a", "default", "--lexicon", str(GSL), "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "Dicta-Sign lexicon (GSL), gsl_905" in text
    assert "gsl_905" in capsys.readouterr().err
    assert main(["sign", "ευχαριστώ", "--lexicon", str(tmp_path / "missing.json")]) == 2
