"""World objects from script to file: their tracks from the evaluator, their markers in every format, and X_ITE/X3DOM showing the ball.

An object is declared by an `object(Name, position(X, Y, Z))` fact or
`--object`, and moved by `setPosition` (an instant step at the action's
start). Every compiled file draws it as `step2vrml_object_<name>` beside the
humanoid, driven by a PositionInterpolator from the clip's timer when it
moves. Round trips read the files back with our readers; the browser tests
read the marker's translation in the real players.
"""

from __future__ import annotations

import json
from functools import lru_cache

import numpy as np
import pytest

import browserkit
from conftest import GALLERY, MODELS
from step2vrml import compile_script
from step2vrml.avatar.humanoid import find_humanoids
from step2vrml.avatar.loader import load_avatar
from step2vrml.avatar.scene import NodeList
from step2vrml.avatar.vrml_reader import parse_vrml
from step2vrml.cli import main
from step2vrml.diagnostics import StepError
from step2vrml.emit import emit
from step2vrml.emit.animation_nodes import BALL_COLOR, OBJECT_COLOR, marker_style
from step2vrml.emit.common import EmitOptions
from step2vrml.evaluate import evaluate
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse
from test_emit import (
    FORMATS, POSITION_TOL, TINY, assert_position_chain, assert_valid_x3d, driven, names_of, read_back,
    tiny, validation_errors, wave,
)

LOOK_AT_BALL = GALLERY / "thesis" / "look_at_ball.step"
BALL_AT = (1.5, 0.1, 2.0)  # look_at_ball.step's object fact
MOVES = ("object(ball, position(1, 0.1, 1)).\n"
         "wait(fast),\n"
         "do(setPosition(ball, -1, 0.2, 2)),\n"
         "look_at(h, ball).\n")  # the ball jumps at 1 s, then the humanoid turns to it


@lru_cache(maxsize=None)
def default_avatar():
    return load_avatar(str(MODELS / "default.wrl"))


def run(text: str, **kw):
    scene, humanoids = default_avatar()
    return evaluate(parse(text, "objects.step"), humanoids[0], library=stdlib_programs(), **kw)


def compiled(script, fmt: str, **kw) -> str:
    return compile_script(script, default_avatar(), format=fmt, **kw)


def marker(scene, name: str = "ball"):
    return scene.defs()[f"step2vrml_object_{name}"]


def translation(node) -> list[float]:
    return node.fields["translation"].floats()


def siblings(scene, node) -> list:
    """The statement list or `children` list `node` stands in."""
    lists = [scene.statements] + [n.fields["children"].nodes for n in scene.nodes()
                                  if isinstance(n.fields.get("children"), NodeList)]
    return next(items for items in lists if any(i is node for i in items))


# ---------------------------------------------------------------- the evaluator's tracks

# (script, --object, object name, expected (times, positions))
TRACK_CASES = {
    "fact": ("object(ball, position(1.5, 0.1, 2)).\nwait(fast).", None, "ball",
             ([0], [(1.5, 0.1, 2)])),
    "option": ("wait(fast).", {"cup": (0.3, 0.9, 0.4)}, "cup", ([0], [(0.3, 0.9, 0.4)])),
    "option_wins": ("object(ball, position(1, 1, 1)).\nwait(fast).", {"ball": (2, 0, 2)}, "ball",
                    ([0], [(2, 0, 2)])),
    "set_position": (MOVES, None, "ball",
                     ([0, 1, 1, 2], [(1, 0.1, 1), (1, 0.1, 1), (-1, 0.2, 2), (-1, 0.2, 2)])),
    "set_at_start": ("object(ball, position(1, 0, 1)).\ndo(setPosition(ball, 0, 0, 2)),\nwait(fast).", None,
                     "ball", ([0, 0, 1], [(1, 0, 1), (0, 0, 2), (0, 0, 2)])),
    "copied_from_another": ("object(a, position(1, 0, 0)).\nobject(b, position(0, 0, 3)).\nwait(fast),\n"
                            "do((getPosition(b, X, Y, Z), setPosition(a, X, Y, Z))).", None, "a",
                            ([0, 1, 1], [(1, 0, 0), (1, 0, 0), (0, 0, 3)])),
    "failed_branch_taken_back": ("object(ball, position(1, 0, 1)).\nwait(fast),\n"
                                 "disjunct([seq([do(setPosition(ball, 5, 0, 5)), test(1 > 2)]), wait(fast)]).",
                                 None, "ball", ([0], [(1, 0, 1)])),
}


@pytest.mark.parametrize("case", list(TRACK_CASES))
def test_object_track(case):
    script, objects, name, (times, positions) = TRACK_CASES[case]
    anim = run(script, objects=objects)
    track = anim.objects[name]
    assert track.target == name
    np.testing.assert_allclose(track.times, times, atol=1e-9)
    np.testing.assert_allclose(track.positions, positions, atol=1e-9)


def test_objects_keep_declaration_order_and_every_clip_has_them():
    anim = run("object(b, position(0, 0, 1)).\nobject(a, position(1, 0, 0)).\nwait(fast).", objects={"c": (0, 1, 0)})
    assert list(anim.objects) == ["b", "a", "c"]
    assert run("wait(fast).").objects == {}


def test_get_position_answers_for_the_time_it_is_asked_at():
    # the first branch moves the ball at 2 s; the second reads it at 1 s and must see where it was then
    script = ("object(ball, position(1, 0, 1)).\n"
              "par([seq([wait(2), do(setPosition(ball, 3, 0, 3))]),\n"
              "     seq([wait(1), do(getPosition(ball, X, _, _)), test(X =:= 1)])]).")
    anim = run(script)
    np.testing.assert_allclose(anim.objects["ball"].times, [0, 2, 2])


def test_object_tracks_check_their_invariants():
    from step2vrml.motion.tracks import Animation, PositionTrack

    with pytest.raises(ValueError, match="keyed under another name"):
        Animation(1.0, {}, objects={"ball": PositionTrack("cup", [0], [[0, 0, 0]])})
    with pytest.raises(ValueError, match="past the clip's end"):
        Animation(1.0, {}, objects={"ball": PositionTrack("ball", [0, 2], [[0, 0, 0], [1, 0, 0]])})


# ---------------------------------------------------------------- markers


@pytest.mark.parametrize("name, color, radius", [
    ("ball", BALL_COLOR, 0.11), ("red_ball", BALL_COLOR, 0.11), ("Football", BALL_COLOR, 0.11),
    ("cup", OBJECT_COLOR, 0.04), ("target", OBJECT_COLOR, 0.04), ("bal", OBJECT_COLOR, 0.04),
])
def test_marker_style(name, color, radius):
    assert marker_style(name) == (color, radius)


@pytest.mark.parametrize("fmt", [f for f in FORMATS if f != "json"])
def test_look_at_ball_draws_the_ball(fmt):
    text = compiled(LOOK_AT_BALL, fmt)
    out = read_back(fmt, text)
    ball = marker(out)
    assert ball.type == "Transform"
    np.testing.assert_allclose(translation(ball), BALL_AT, atol=POSITION_TOL)
    shape = ball.fields["children"].nodes[0]
    assert shape.fields["geometry"].type == "Sphere" and shape.fields["geometry"].fields["radius"].floats() == [0.11]
    assert shape.fields["appearance"].fields["material"].fields["diffuseColor"].floats() == list(BALL_COLOR)
    assert (ball.def_name, "translation") not in driven(out)  # it never moves: no interpolator
    # beside the humanoid, in the same list (the frame the body travels in)
    body = out.defs()[default_avatar()[1][0].def_name]
    assert any(i is ball for i in siblings(out, body))
    if fmt == "x3d":
        assert_valid_x3d(text)
    if fmt in ("wrl", "x3dv", "x3d"):
        assert not validation_errors(out)


@pytest.mark.parametrize("fmt", [f for f in FORMATS if f != "json"])
def test_a_moved_object_is_driven_by_the_clips_timer(fmt):
    anim = run(MOVES)
    scene, humanoids = default_avatar()
    out = read_back(fmt, emit(fmt, scene, humanoids[0], [anim]))
    ball = marker(out)
    np.testing.assert_allclose(translation(ball), (1, 0.1, 1), atol=POSITION_TOL)
    chain = driven(out)[(ball.def_name, "translation")]
    assert chain["timer"] == "step2vrml_clip_Timer"
    assert_position_chain(chain, anim.objects["ball"], anim.duration)


def test_a_marker_starts_where_a_set_position_at_zero_puts_it():
    out = read_back("wrl", compiled(TRACK_CASES["set_at_start"][0], "wrl"))
    np.testing.assert_allclose(translation(marker(out)), (0, 0, 2), atol=POSITION_TOL)


def test_json_has_the_objects():
    anim = run(MOVES, objects={"cup": (0.3, 0.9, 0.4)})
    data = json.loads(compiled(MOVES, "json", objects={"cup": (0.3, 0.9, 0.4)}))
    assert list(data["objects"]) == ["ball", "cup"]
    ball = data["objects"]["ball"]
    assert ball["target"] == "step2vrml_object_ball"
    assert ball["times"] == [0, 1, 1, 2] and ball["positions"][2] == [-1, 0.2, 2]
    assert data["objects"]["cup"] == {"target": "step2vrml_object_cup", "times": [0],
                                      "positions": [[0.3, 0.9, 0.4]]}
    assert len(anim.objects["ball"].times) == 4


@pytest.mark.parametrize("fmt", FORMATS)
def test_output_with_objects_is_deterministic(fmt):
    assert compiled(MOVES, fmt) == compiled(MOVES, fmt)


def test_an_object_one_clip_moves_is_driven_by_every_clip():
    scene, humanoids = default_avatar()
    moves = run(MOVES, name="moves")
    still = run("object(ball, position(0, 0, 3)).\nwait(fast).", name="still")
    out = parse_vrml(emit("wrl", scene, humanoids[0], [moves, still]), "out.wrl")
    assert [n.def_name for n in out.nodes() if n.def_name and n.def_name.startswith("step2vrml_object_")] == [
        "step2vrml_object_ball"]
    drivers = sorted(r.from_node for r in out.routes() if r.to_node == "step2vrml_object_ball")
    assert drivers == ["step2vrml_moves_object_ball_Pos", "step2vrml_still_object_ball_Pos"]
    np.testing.assert_allclose(out.defs()["step2vrml_still_object_ball_Pos"].fields["keyValue"].floats(), [0, 0, 3])


def test_marker_names_never_collide_with_the_avatars():
    scene = parse_vrml(TINY + "DEF step2vrml_object_ball Group {}\n", "collide.wrl")
    humanoid = find_humanoids(scene)[0]
    out = parse_vrml(emit("wrl", scene, humanoid, [wave(names_of(humanoid))]), "out.wrl")
    assert out.defs()["step2vrml_object_ball"].type == "Group"
    assert out.defs()["step2vrml_object_ball_2"].type == "Transform"
    assert ("step2vrml_object_ball_2", "translation") in driven(out)


def _nested(holder: str) -> str:
    """TINY with its humanoid inside `holder` (a grouping node text with a %s for the humanoid)."""
    start = TINY.index("DEF hanim_Tiny Humanoid")
    end = TINY.index("NavigationInfo")
    return TINY[:start] + holder % TINY[start:end] + TINY[end:]


@pytest.mark.parametrize("fmt", ["wrl", "x3d", "html"])
def test_markers_share_the_frame_of_a_nested_humanoid(fmt):
    scene = parse_vrml(_nested("DEF Stage Transform { translation 2 0 0 children [ %s ] }\n"), "nested.wrl")
    humanoid = find_humanoids(scene)[0]
    out = read_back(fmt, emit(fmt, scene, humanoid, [wave(names_of(humanoid))]))
    kids = [getattr(c, "def_name", None) for c in out.defs()["Stage"].fields["children"].nodes]
    assert kids == ["hanim_Tiny", "step2vrml_object_ball", "step2vrml_object_cup"]


def test_a_humanoid_in_a_switch_is_grouped_with_its_markers():
    scene = parse_vrml(_nested("DEF Pick Switch { whichChoice 0 choice [ %s ] }\n"), "switch.wrl")
    humanoid = find_humanoids(scene)[0]
    out = parse_vrml(emit("wrl", scene, humanoid, [wave(names_of(humanoid))]), "out.wrl")
    choices = out.defs()["Pick"].fields["choice"].nodes
    assert len(choices) == 1 and choices[0].type == "Group"  # whichChoice 0 still shows the humanoid
    assert [getattr(c, "def_name", None) for c in choices[0].fields["children"].nodes] == [
        "hanim_Tiny", "step2vrml_object_ball", "step2vrml_object_cup"]


def test_start_on_click_keeps_the_markers_outside_the_touch_group():
    scene, humanoid = tiny()
    out = parse_vrml(emit("wrl", scene, humanoid, [wave(names_of(humanoid))], EmitOptions(start="click")),
                     "out.wrl")
    group = next(st for st in out.statements if getattr(st, "type", None) == "Group"
                 and any(getattr(c, "type", None) == "TouchSensor" for c in st.fields["children"].nodes))
    i = out.statements.index(group)
    assert [out.statements[i + 1].def_name, out.statements[i + 2].def_name] == [
        "step2vrml_object_ball", "step2vrml_object_cup"]


def test_cli_object_places_the_ball_and_the_file_validates(tmp_path, capsys):
    out = tmp_path / "look.x3d"
    assert main([str(LOOK_AT_BALL), "default", "-o", str(out), "--object", "ball=-1,0.1,1"]) == 0
    scene = read_back("x3d", out.read_text(encoding="utf-8"))
    np.testing.assert_allclose(translation(marker(scene)), (-1, 0.1, 1), atol=POSITION_TOL)
    assert main(["validate", str(out)]) == 0
    capsys.readouterr()


def test_unknown_object_in_set_position_is_a_step_error():
    with pytest.raises(StepError, match="unknown object 'bal'.*did you mean 'ball'"):
        run("object(ball, position(1, 0, 1)).\ndo(setPosition(bal, 0, 0, 0)).")


# ---------------------------------------------------------------- in the players

_XITE_TRANSLATION = """(name) => {
  const t = document.getElementById("canvas").browser.currentScene.getNamedNode(name).translation;
  return [t.x, t.y, t.z];
}"""
_ORANGE_PIXELS = """async (png) => {
  const img = new Image();
  img.src = "data:image/png;base64," + png;
  await img.decode();
  const c = document.createElement("canvas");
  c.width = img.width; c.height = img.height;
  const g = c.getContext("2d");
  g.drawImage(img, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4)
    if (d[i] > 150 && d[i + 1] > 0.2 * d[i] && d[i + 1] < 0.75 * d[i] && d[i + 2] < 0.3 * d[i]) n++;
  return n;
}"""
_XITE_MOVE = """([name, x]) => {
  const scene = document.getElementById("canvas").browser.currentScene;
  scene.getNamedNode(name).translation = new X3D.SFVec3f(x, -100, 0);
}"""
_XITE_READ_MOVING = """([name, timer]) => {
  const scene = document.getElementById("canvas").browser.currentScene;
  const t = scene.getNamedNode(name).translation;
  return {at: [t.x, t.y, t.z], fraction: scene.getNamedNode(timer).fraction_changed};
}"""
_X3DOM_TRANSLATION = """(name) => {
  const e = document.getElementById(name);
  if (!e || !e.getFieldValue) return null;
  const t = e.getFieldValue("translation");
  return [t.x, t.y, t.z];
}"""


@pytest.fixture(scope="module")
def stage():
    browserkit.require_browser()
    with browserkit.players_stage() as s:
        yield s


@pytest.mark.browser
@pytest.mark.parametrize("fmt", ["wrl", "x3d"])
def test_x_ite_shows_the_ball(stage, tmp_path, fmt):
    out = tmp_path / f"look_at_ball.{fmt}"
    out.write_text(compiled(LOOK_AT_BALL, fmt), encoding="utf-8")
    stage.errors.clear()
    page = stage.x_ite_page(stage.add(out, f"look_at_ball_{fmt}.{fmt}"))
    try:
        at = page.page.evaluate(_XITE_TRANSLATION, "step2vrml_object_ball")
        page.look((0.7, 1.0, 8.0))  # far enough back to see the humanoid and the ball
        shown = orange_pixels(page)
        page.page.evaluate(_XITE_MOVE, ["step2vrml_object_ball", 0])  # the ball out of sight: no orange left
        hidden = orange_pixels(page)
        assert not stage.errors, browserkit.page_errors_json(stage.errors)
    finally:
        page.page.close()
    np.testing.assert_allclose(at, BALL_AT, atol=1e-4)
    assert shown > 100 and hidden < 5, (shown, hidden)


def orange_pixels(page) -> int:
    """Orange pixels in a screenshot of the X_ITE canvas, taken with the player paused (a playing
    canvas takes Chromium some 18 s to capture on a shared machine, a paused one 2 s)."""
    import base64

    browser = "document.getElementById('canvas').browser"
    page.page.evaluate(f"() => {browser}.beginUpdate()")
    page.frames(4)
    page.page.evaluate(f"() => {browser}.endUpdate()")
    png = page.screenshot()
    return page.page.evaluate(_ORANGE_PIXELS, base64.b64encode(png).decode("ascii"))


@pytest.mark.browser
def test_x_ite_moves_the_ball_with_the_clip(stage, tmp_path):
    anim = run(MOVES)
    out = tmp_path / "moves.wrl"
    out.write_text(compiled(MOVES, "wrl"), encoding="utf-8")
    stage.errors.clear()
    page = stage.x_ite_page(stage.add(out))
    readings = []
    try:
        for low, high in ((0.1, 0.4), (0.6, 0.9)):  # before and after the step at half the clip
            handle = page.page.wait_for_function(  # read in the same call as the test: one frame
                f"([name, timer, lo, hi]) => {{ const r = ({_XITE_READ_MOVING})([name, timer]);"
                " return r.fraction > lo && r.fraction < hi ? r : null; }",
                arg=["step2vrml_object_ball", "step2vrml_clip_Timer", low, high],
                timeout=browserkit.LOAD_TIMEOUT_MS)
            readings.append(handle.json_value())
        assert not stage.errors, browserkit.page_errors_json(stage.errors)
    finally:
        page.page.close()
    track = anim.objects["ball"]
    for reading in readings:
        expected = track.positions[-1] if reading["fraction"] * anim.duration > 1 else track.positions[0]
        np.testing.assert_allclose(reading["at"], expected, atol=1e-4, err_msg=str(reading))
    assert readings[0]["at"] != readings[1]["at"]


@pytest.mark.browser
def test_x3dom_shows_the_ball(stage):
    (stage.folder / "look_at_ball.html").write_text(compiled(LOOK_AT_BALL, "html", width=320, height=320),
                                                    encoding="utf-8")
    stage.errors.clear()
    page = stage.browser.new_page()
    try:
        page.goto(f"{stage.base_url}look_at_ball.html")
        page.wait_for_function(f"() => ({_X3DOM_TRANSLATION})('step2vrml_object_ball') !== null",
                               timeout=browserkit.LOAD_TIMEOUT_MS)
        at = page.evaluate(_X3DOM_TRANSLATION, "step2vrml_object_ball")
        assert not stage.errors, browserkit.page_errors_json(stage.errors)
    finally:
        page.close()
    np.testing.assert_allclose(at, BALL_AT, atol=1e-4)
