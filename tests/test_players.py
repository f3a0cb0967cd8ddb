"""Compiled files in real players: X_ITE plays the .wrl and .x3d, X3DOM the .html, in headless Chromium over http://127.0.0.1.

For a walk and a hand movement compiled onto the default avatar, the test
reads a driven joint's rotation and its clip TimeSensor's fraction at two
moments of playback (both in one script call, so they belong to the same
frame), and checks that the rotation changed between the moments and
matches our track at that fraction within 2 degrees. The page must log no
error (console errors, page errors and failed requests all count).
"""

from __future__ import annotations

import os
from functools import lru_cache
import numpy as np
import pytest

import browserkit
from step2vrml.avatar.loader import load_avatar
from step2vrml.emit import emit
from step2vrml.emit.common import EmitOptions
from step2vrml.evaluate import evaluate
from step2vrml.motion.tracks import Animation, RotationTrack
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse
from test_emit import rotation_error

pytestmark = pytest.mark.browser

SCRIPTS = {
    "walk": "walk_forward(h, 0.7, 2).\n",
    "hand": "par([turn(h, r_shoulder, front_up2, 0.6), turn(h, r_elbow, front, 0.6)]),\n"
            "turn(h, r_shoulder, right_up, 0.6).\n",
}
JOINT = "r_shoulder"
TOLERANCE = np.radians(2.0)
GAP_FRACTION = 0.1  # the two readings are at least this much of the clip apart (the clips last 2-5 s)

_XITE_READ = """([joint, timer]) => {
  const scene = document.getElementById("canvas").browser.currentScene;
  const r = scene.getNamedNode(joint).rotation, t = scene.getNamedNode(timer);
  return {rotation: [r.x, r.y, r.z, r.angle], fraction: t.fraction_changed, active: t.isActive};
}"""
_X3DOM_READ = """([joint, timer]) => {
  const j = document.getElementById(joint), t = document.getElementById(timer);
  if (!j || !t || !j.getFieldValue || !t.getFieldValue) return null;
  const aa = j.getFieldValue("rotation").toAxisAngle();
  return {rotation: [aa[0].x, aa[0].y, aa[0].z, aa[1]], fraction: t.getFieldValue("fraction_changed"),
          active: t.getFieldValue("isActive")};
}"""


@pytest.fixture(scope="module", autouse=True)
def _requirements():
    missing = browserkit.missing_requirements()
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"browser tests cannot run: {missing}")
        pytest.skip(missing)


@lru_cache(maxsize=None)
def compiled(clip: str) -> tuple[Animation, object, object]:
    scene, humanoids = load_avatar("default")
    humanoid = humanoids[0]
    program = parse(SCRIPTS[clip], f"{clip}.step")
    animation = evaluate(program, humanoid, library=stdlib_programs(), name=clip)
    return animation, scene, humanoid


def expected_rotation(track: RotationTrack, t: float) -> np.ndarray:
    """Our track at time t, interpolated the way OrientationInterpolator does (shortest-arc slerp)."""
    times, rots = np.asarray(track.times), np.asarray(track.rotations)
    if t <= times[0]:
        return rots[0]
    if t >= times[-1]:
        return rots[-1]
    i = int(np.searchsorted(times, t, side="right")) - 1
    span = times[i + 1] - times[i]
    u = 0.0 if span <= 0 else (t - times[i]) / span
    a, b = rots[i], rots[i + 1]
    if np.dot(a, b) < 0:
        b = -b
    angle = np.arccos(np.clip(np.dot(a, b), -1, 1))
    if angle < 1e-9:
        return a
    return (np.sin((1 - u) * angle) * a + np.sin(u * angle) * b) / np.sin(angle)


def as_quat(axis_angle) -> np.ndarray:
    x, y, z, angle = axis_angle
    axis = np.array([x, y, z], float)
    norm = np.linalg.norm(axis)
    if norm < 1e-12 or abs(angle) < 1e-12:
        return np.array([1.0, 0, 0, 0])
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis / norm])


def check_readings(readings: list[dict], animation: Animation, joint_name: str) -> None:
    track = animation.tracks[joint_name]
    seen = []
    for reading in readings:
        assert reading is not None and reading["active"], f"the clip is not playing: {reading}"
        t = reading["fraction"] * animation.duration
        got = as_quat(reading["rotation"])
        error = rotation_error(got[None], expected_rotation(track, t)[None])[0]
        assert error <= TOLERANCE, (f"at {t:.3f} s the player shows {reading['rotation']}, "
                                    f"{np.degrees(error):.2f} degrees from our track")
        seen.append(got)
    moved = rotation_error(seen[0][None], seen[1][None])[0]
    assert moved > np.radians(0.5), "the joint did not move between the two readings"


@pytest.fixture(scope="module")
def xite():
    with browserkit.x_ite_stage() as stage:
        yield stage


@pytest.fixture(scope="module")
def site(xite):
    """The same served folder and browser, with X3DOM beside the pages (one Playwright per process)."""
    for name in ("x3dom.js", "x3dom.css"):
        xite.add(browserkit.X3DOM_DIST / name)
    return xite.folder, xite.base_url, xite.browser


def two_readings(read, limit: int = 10_000) -> list[dict]:
    """A reading, then the first later one at least GAP_FRACTION of the clip away: polled, never slept."""
    first = read()
    for _ in range(limit):
        second = read()
        if first is None or second is None:
            return [first, second]
        if abs(second["fraction"] - first["fraction"]) >= GAP_FRACTION:
            return [first, second]
    return [first, read()]


@pytest.mark.parametrize("fmt", ["wrl", "x3d"])
@pytest.mark.parametrize("clip", list(SCRIPTS))
def test_x_ite_plays(xite, tmp_path, clip, fmt):
    animation, scene, humanoid = compiled(clip)
    out = tmp_path / f"{clip}.{fmt}"
    out.write_text(emit(fmt, scene, humanoid, [animation]), encoding="utf-8")
    joint = humanoid.joint(JOINT)
    xite.errors.clear()
    page = xite.x_ite_page(xite.add(out))
    try:
        timer = f"step2vrml_{clip}_Timer"
        page.page.wait_for_function(
            "([t]) => document.getElementById('canvas').browser.currentScene.getNamedNode(t)"
            ".fraction_changed > 0", arg=[timer], timeout=browserkit.LOAD_TIMEOUT_MS)
        readings = two_readings(lambda: page.page.evaluate(_XITE_READ, [joint.def_name, timer]))
        assert not xite.errors, browserkit.page_errors_json(xite.errors)
    finally:
        page.page.close()
    check_readings(readings, animation, joint.name)


@pytest.mark.parametrize("clip", list(SCRIPTS))
def test_x3dom_plays(site, clip):
    folder, base, browser = site
    animation, scene, humanoid = compiled(clip)
    (folder / f"{clip}.html").write_text(emit("html", scene, humanoid, [animation],
                                              EmitOptions(width=400, height=400)), encoding="utf-8")
    joint = humanoid.joint(JOINT)
    timer = f"step2vrml_{clip}_Timer"
    browser.errors.clear()
    page = browser.new_page()
    try:
        page.goto(f"{base}{clip}.html")
        page.wait_for_function(
            "([t]) => { const e = document.getElementById(t);"
            " return e && e.getFieldValue && e.getFieldValue('fraction_changed') > 0; }",
            arg=[timer], timeout=browserkit.LOAD_TIMEOUT_MS)
        readings = two_readings(lambda: page.evaluate(_X3DOM_READ, [joint.def_name, timer]))
        assert not browser.errors, browserkit.page_errors_json(browser.errors)
    finally:
        page.close()
    check_readings(readings, animation, joint.name)
