"""A shared-clock sign in real players: X_ITE 15 plays the .wrl, X3DOM 1.8.3 the .html, in headless Chromium over http://127.0.0.1.

The GSL sign for "γεια" is compiled with `--clocks shared` (its right elbow
driven through a clock ScalarInterpolator). The test reads the elbow's
rotation and the clip Timer's fraction together (one script call, one frame)
once in the first window of the clip and once in the second: the two must
differ, and each must match the plain (no-clock) compile's track at that
fraction within 2 degrees; in both windows the keys played without the clock
are more than 6 degrees off, so the player really follows the warped time.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

import browserkit
from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import emit
from step2vrml.emit.common import EmitOptions
from step2vrml.motion.reduce import Reduction
from step2vrml.motion.sample import sample_rotations
from step2vrml.sign import sign_text
from test_players import as_quat, expected_rotation
from test_emit import rotation_error

pytestmark = pytest.mark.browser

WORD, JOINT = "γεια", "r_elbow"
# Clip fractions of the two readings: the elbow turns > 20 degrees between them, and inside each the
# clock-driven keys played on the raw fraction (a player ignoring the clock) would be > 6 degrees off.
WINDOWS = ((0.24, 0.37), (0.71, 0.82))
TOLERANCE = np.radians(2.0)
TIMER = "step2vrml_sign_Timer"

_XITE_READ = """([joint, timer, lo, hi]) => {
  const scene = document.getElementById("canvas").browser.currentScene;
  const r = scene.getNamedNode(joint).rotation, f = scene.getNamedNode(timer).fraction_changed;
  return f >= lo && f <= hi ? {rotation: [r.x, r.y, r.z, r.angle], fraction: f} : null;
}"""
_X3DOM_READ = """([joint, timer, lo, hi]) => {
  const j = document.getElementById(joint), t = document.getElementById(timer);
  if (!j || !t || !j.getFieldValue || !t.getFieldValue) return null;
  const f = t.getFieldValue("fraction_changed");
  if (!(f >= lo && f <= hi)) return null;
  const aa = j.getFieldValue("rotation").toAxisAngle();
  return {rotation: [aa[0].x, aa[0].y, aa[0].z, aa[1]], fraction: f};
}"""


@pytest.fixture(scope="module", autouse=True)
def _requirements():
    browserkit.require_browser()


@lru_cache(maxsize=None)
def compiled():
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    shared = sign_text(WORD, humanoid, reduction=Reduction(clocks="shared")).animation
    plain = sign_text(WORD, humanoid).animation
    assert shared.tracks[JOINT].clock, "the elbow should be on a shared clock"
    track = shared.tracks[JOINT]
    for lo, hi in WINDOWS:  # the precondition above: without the clock, these keys would be off
        t = np.linspace(lo, hi, 40) * shared.duration
        raw = rotation_error(sample_rotations(track.times, track.rotations, t),
                             sample_rotations(plain.tracks[JOINT].times, plain.tracks[JOINT].rotations, t))
        assert np.min(raw) > np.radians(6.0)
    return scene, humanoid, shared, plain


def readings(read) -> list[dict]:
    """One reading in each of WINDOWS, each waited for (the clip loops), never slept."""
    return [read(lo, hi) for lo, hi in WINDOWS]


def check(found: list[dict], plain) -> None:
    track = plain.tracks[JOINT]
    seen = []
    for reading in found:
        t = reading["fraction"] * plain.duration
        got = as_quat(reading["rotation"])
        error = rotation_error(got[None], expected_rotation(track, t)[None])[0]
        assert error <= TOLERANCE, (f"at {t:.3f} s the player shows {reading['rotation']}, "
                                    f"{np.degrees(error):.2f} degrees from the plain track")
        seen.append(got)
    assert rotation_error(seen[0][None], seen[1][None])[0] > np.radians(5.0), "the elbow did not turn"


@pytest.fixture(scope="module")
def stage():
    with browserkit.players_stage() as stage:
        yield stage


def test_x_ite_plays_a_shared_clock_sign(stage, tmp_path):
    scene, humanoid, shared, plain = compiled()
    out = tmp_path / "clocked.wrl"
    out.write_text(emit("wrl", scene, humanoid, [shared], EmitOptions(title="clocked")), encoding="utf-8")
    stage.errors.clear()
    page = stage.x_ite_page(stage.add(out))
    joint = humanoid.joint(JOINT).def_name
    try:
        found = readings(lambda lo, hi: page.page.wait_for_function(
            _XITE_READ, arg=[joint, TIMER, lo, hi], polling="raf", timeout=browserkit.LOAD_TIMEOUT_MS).json_value())
        assert not stage.errors, browserkit.page_errors_json(stage.errors)
    finally:
        page.page.close()
    check(found, plain)


def test_x3dom_plays_a_shared_clock_sign(stage):
    scene, humanoid, shared, plain = compiled()
    (stage.folder / "clocked.html").write_text(emit("html", scene, humanoid, [shared], EmitOptions(
        width=400, height=400, title="clocked")), encoding="utf-8")
    stage.errors.clear()
    page = stage.open("clocked.html")
    joint = humanoid.joint(JOINT).def_name
    try:
        found = readings(lambda lo, hi: page.wait_for_function(
            _X3DOM_READ, arg=[joint, TIMER, lo, hi], polling="raf", timeout=browserkit.LOAD_TIMEOUT_MS).json_value())
        assert not stage.errors, browserkit.page_errors_json(stage.errors)
    finally:
        page.close()
    check(found, plain)
