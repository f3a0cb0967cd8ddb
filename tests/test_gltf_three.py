"""three.js plays our .glb: GLTFLoader loads it, an AnimationMixer drives it, and driven joints' world rotations match our tracks within 2 degrees (headless Chromium over 127.0.0.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from animkit import state_at
from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import emit
from step2vrml.motion import kinematics, quat
from step2vrml.sign import sign_text
from threekit import missing, three_stage

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def signed(tmp_path_factory):
    reason = missing()
    if reason:
        pytest.fail(reason)
    scene, humanoids = load_avatar("default")
    animation = sign_text("καλημέρα", humanoids[0]).animation
    path = tmp_path_factory.mktemp("three") / "kalimera.glb"
    path.write_bytes(emit("glb", scene, humanoids[0], [animation]))
    return humanoids[0], animation, path


def test_three_js_world_rotations_match_our_tracks(signed):
    humanoid, animation, path = signed
    driven = [n for n in ("r_shoulder", "r_elbow", "r_wrist", "r_index2", "r_thumb1") if n in animation.tracks]
    assert len(driven) >= 3  # (the reduction leaves out a finger that never moves 2 mm)
    with three_stage() as stage:
        page = stage.three_page(stage.add(path))
        for t in (0.3 * animation.duration, 0.5 * animation.duration, 0.7 * animation.duration):
            got = page.world_quaternions(t, driven)
            pose, _, body = state_at(animation, t)
            world = kinematics.world_rotations(humanoid, pose)
            for name, q in zip(driven, got):
                want = world[name] if body is None else quat.mul(body, world[name])
                error = math.degrees(quat.angle_between(np.asarray(q), want))
                assert error < 2.0, (name, t, error)
        assert not [e for e in stage.browser.errors if "favicon" not in e]
