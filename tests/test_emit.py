"""The emitters: hand-built Animations onto a tiny avatar, the shipped avatars and the corpus; golden files, round trips, XSD, determinism.

The round trip reads each output back with our own readers, follows its
ROUTEs from the TimeSensor through the interpolators to the joints, and
compares keys and values with the Animation within the written precision.
Set STEP2VRML_UPDATE_GOLDEN=1 to rewrite tests/golden/emit/.
"""

from __future__ import annotations

import difflib
import json
import os
import re
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from conftest import CORPUS, ROOT, SCHEMAS
from step2vrml.avatar.humanoid import find_humanoids
from step2vrml.avatar.loader import load_avatar, shipped_avatars
from step2vrml.avatar.scene import NodeList, Scene, Use
from step2vrml.avatar.vrml_reader import parse_vrml
from step2vrml.avatar.x3d_reader import parse_x3d
from step2vrml.diagnostics import StepError
from step2vrml.emit import emit, format_for_path
from step2vrml.emit.common import EmitOptions, Names, axis_angles, key_items, number
from step2vrml.emit.hanim11 import PROTO_TEXT
from step2vrml.emit.strip import strip_animation
from step2vrml.emit.x3dom import x3dom_scene_fragment
from step2vrml.motion.tracks import Animation, Caption, PositionTrack, RotationTrack

GOLDEN = ROOT / "tests" / "golden" / "emit"
FORMATS = ("wrl", "x3d", "x3dv", "html", "json")
ROTATION_TOL = 5e-4  # radians: 4-decimal axis and angle (see emit/common.py)
KEY_TOL = 1e-5 + 1e-9
POSITION_TOL = 5e-5 + 1e-9

TINY = PROTO_TEXT + """
DEF hanim_Tiny Humanoid {
  name "tiny"
  version "1.1"
  info [ "authorName=step2vrml tests" ]
  humanoidBody [
    DEF hanim_HumanoidRoot Joint {
      name "HumanoidRoot"
      center 0 0.9 0
      children [
        DEF hanim_pelvis Segment { name "pelvis" children Shape { geometry Box { size 0.3 0.2 0.2 } } }
        DEF hanim_r_shoulder Joint {
          name "r_shoulder"
          center -0.2 1.4 0
          children [
            Segment { name "r_upperarm" children Transform { translation -0.2 1.25 0
              children Shape { geometry Box { size 0.08 0.3 0.08 } } } }
            Joint {
              name "r_elbow"
              center -0.2 1.1 0
              children Segment { name "r_forearm" children Transform { translation -0.2 0.95 0
                children Shape { geometry Box { size 0.07 0.3 0.07 } } } }
            }
          ]
        }
      ]
    }
  ]
  joints [ USE hanim_HumanoidRoot USE hanim_r_shoulder ]
  viewpoints [ DEF Front_view Viewpoint { position 0 1 3 description "Front_view" } ]
}
NavigationInfo { type [ "EXAMINE" "ANY" ] }
"""


def quat(axis, angle) -> list[float]:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return [float(np.cos(angle / 2)), *(np.sin(angle / 2) * axis)]


def wave(joint_names: dict[str, str], *, body: bool = True, name: str = "wave") -> Animation:
    """A fixed two-second clip: shoulder up, elbow bends, body travels and turns, one caption."""
    shoulder, elbow = joint_names["r_shoulder"], joint_names["r_elbow"]
    t5 = np.linspace(0.0, 2.0, 5)
    tracks = {
        shoulder: RotationTrack(shoulder, t5, [quat([0, 0, -1], a) for a in np.linspace(0, 2.5, 5)]),
        elbow: RotationTrack(elbow, [0.25, 0.75, 1.5], [quat([1, 0.2, 0], -a) for a in (0, 0.6, 1.2)]),
    }
    extra = {}
    if body:
        extra = dict(
            translation=PositionTrack("body", [0, 1, 2], [[0, 0, 0], [0, 0, 0.35], [0, 0, 0.7]]),
            root_translation=PositionTrack("root", [0, 1, 2], [[0, 0, 0], [0, -0.02, 0], [0, 0, 0]]),
            body_rotation=RotationTrack("body", [0, 2], [quat([0, 1, 0], 0), quat([0, 1, 0], 0.5)]),
        )
    objects = {"ball": PositionTrack("ball", [0, 1, 1, 2], [[0.6, 0.11, 0.8]] * 2 + [[-0.5, 0.11, 0.9]] * 2),
               "cup": PositionTrack("cup", [0], [[0.3, 0.9, 0.4]])}  # the ball jumps at 1 s, the cup stays
    return Animation(2.0, tracks, captions=[Caption(0.5, 1.25, "hello, world")], name=name,
                     keys_before_reduction=42, objects=objects, **extra)


@lru_cache(maxsize=None)
def _tiny_cached():
    scene = parse_vrml(TINY, "tiny.wrl")
    return scene, find_humanoids(scene)[0]


def tiny():
    import copy

    return copy.deepcopy(_tiny_cached())


def names_of(humanoid) -> dict[str, str]:
    return {n: humanoid.joint(n).name for n in ("r_shoulder", "r_elbow")}


@lru_cache(maxsize=None)
def schema() -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(SCHEMAS / "x3d-4.0.xsd")))


def assert_valid_x3d(text: str) -> None:
    doc = etree.fromstring(text.encode("utf-8"), etree.XMLParser(no_network=True, resolve_entities=False))
    s = schema()
    if not s.validate(doc):
        errors = "\n".join(f"line {e.line}: {e.message}" for e in list(s.error_log)[:10])
        pytest.fail(f"the X3D output does not validate against x3d-4.0.xsd:\n{errors}")


# ------------------------------------------------------------------ reading outputs back

def read_back(fmt: str, text: str) -> Scene:
    """Our own readers on an emitted file (the X3DOM page: its <Scene> element)."""
    if fmt in ("wrl", "x3dv"):
        return parse_vrml(text, f"out.{fmt}")
    if fmt == "x3d":
        return parse_x3d(text.encode("utf-8"), "out.x3d")
    fragment = re.search(r"<Scene>.*</Scene>", text, re.S)
    assert fragment, "the page has no <Scene> element"
    return parse_x3d(fragment.group(0), "out.html")


def driven(scene: Scene) -> dict[tuple[str, str], dict]:
    """(target DEF, field) -> {"timer", "type", "key", "keyValue"} for every interpolator ROUTE chain."""
    defs = scene.defs()
    fraction_from = {r.to_node: r.from_node for r in scene.routes() if r.from_field == "fraction_changed"}
    out = {}
    for r in scene.routes():
        if r.from_field != "value_changed" or r.from_node not in defs:
            continue
        interp = defs[r.from_node]
        out[(r.to_node, r.to_field.removeprefix("set_"))] = {
            "timer": fraction_from.get(r.from_node), "type": interp.type,
            "key": interp.fields["key"].floats(), "keyValue": interp.fields["keyValue"].floats()}
    return out


def to_quats(flat: list[float]) -> np.ndarray:
    aa = np.asarray(flat, float).reshape(-1, 4)
    axis = aa[:, :3] / np.linalg.norm(aa[:, :3], axis=1, keepdims=True)
    half = aa[:, 3:] / 2
    return np.hstack([np.cos(half), np.sin(half) * axis])


def rotation_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (radians) between rotations given as (n, 4) unit quaternions."""
    dots = np.abs(np.einsum("ij,ij->i", a, b))
    return 2 * np.arccos(np.clip(dots, -1, 1))


def assert_rotation_chain(chain: dict, track: RotationTrack, duration: float) -> None:
    assert chain["type"] == "OrientationInterpolator"
    np.testing.assert_allclose(chain["key"], np.asarray(track.times) / duration, atol=KEY_TOL)
    errors = rotation_error(to_quats(chain["keyValue"]), np.asarray(track.rotations))
    assert errors.max() <= ROTATION_TOL, f"rotation off by {errors.max():.2e} rad"


def assert_position_chain(chain: dict, track: PositionTrack, duration: float) -> None:
    assert chain["type"] == "PositionInterpolator"
    np.testing.assert_allclose(chain["key"], np.asarray(track.times) / duration, atol=KEY_TOL)
    np.testing.assert_allclose(np.reshape(chain["keyValue"], (-1, 3)), track.positions, atol=POSITION_TOL)


def assert_plays(fmt: str, text: str, humanoid, animation: Animation, *, humanoid_def=None) -> None:
    """The output, read back, drives every track of `animation` from one TimeSensor."""
    scene = read_back(fmt, text)
    chains = driven(scene)
    timers = set()
    for joint, track in animation.tracks.items():
        def_name = humanoid.joints[joint].def_name or f"hanim_{joint}"
        chain = chains.get((def_name, "rotation"))
        assert chain is not None, f"no ROUTE drives {def_name}.rotation"
        assert_rotation_chain(chain, track, animation.duration)
        timers.add(chain["timer"])
    body = humanoid_def or humanoid.def_name
    if animation.translation is not None:
        assert_position_chain(chains[(body, "translation")], animation.translation, animation.duration)
    if animation.body_rotation is not None:
        assert_rotation_chain(chains[(body, "rotation")], animation.body_rotation, animation.duration)
    if animation.root_translation is not None:
        root_def = humanoid.root.def_name or f"hanim_{humanoid.root.name}"
        assert_position_chain(chains[(root_def, "translation")], animation.root_translation,
                              animation.duration)
    timers |= assert_objects(scene, chains, animation)
    assert len(timers) == 1 and None not in timers
    timer = scene.defs()[timers.pop()]
    assert timer.type == "TimeSensor"
    assert timer.fields["cycleInterval"].floats() == [pytest.approx(animation.duration, abs=1e-5)]


def assert_objects(scene: Scene, chains: dict, animation: Animation) -> set[str]:
    """Each object has its marker Transform where it starts, driven when it moves; the timers driving them."""
    from step2vrml.emit.animation_nodes import marker_style

    timers = set()
    for name, track in animation.objects.items():
        marker = scene.defs()[f"step2vrml_object_{name}"]
        assert marker.type == "Transform"
        np.testing.assert_allclose(marker.fields["translation"].floats(), track.positions[0], atol=POSITION_TOL)
        sphere = next(n for n in marker.walk() if n.type == "Sphere")
        assert sphere.fields["radius"].floats() == [marker_style(name)[1]]
        chain = chains.get((marker.def_name, "translation"))
        if len(track.times) > 1:
            assert_position_chain(chain, track, animation.duration)
            timers.add(chain["timer"])
        else:
            assert chain is None
    return timers


def assert_json_plays(text: str, humanoid, animation: Animation) -> None:
    data = json.loads(text)
    assert data["duration"] == pytest.approx(animation.duration)
    for joint, track in animation.tracks.items():
        entry = data["tracks"][humanoid.joints[joint].def_name or f"hanim_{joint}"]
        assert entry["joint"] == joint
        np.testing.assert_allclose(entry["times"], track.times, atol=1e-5)
        errors = rotation_error(to_quats(np.ravel(entry["rotations"])), np.asarray(track.rotations))
        assert errors.max() <= ROTATION_TOL
    if animation.translation is not None:
        np.testing.assert_allclose(data["translation"]["positions"], animation.translation.positions,
                                   atol=POSITION_TOL)
    assert [c["text"] for c in data["captions"]] == [c.text for c in animation.captions]
    assert list(data["objects"]) == list(animation.objects)
    for name, track in animation.objects.items():
        assert data["objects"][name]["target"] == f"step2vrml_object_{name}"
        np.testing.assert_allclose(data["objects"][name]["positions"], track.positions, atol=POSITION_TOL)
    assert data["keys_before_reduction"] == animation.keys_before_reduction
    assert isinstance(data["warnings"], list)


def check_output(fmt: str, text: str, humanoid, animation: Animation, scene: Scene,
                 conforming: bool = False) -> None:
    """The output plays `animation`; X3D validates; no new H-Anim findings (none at all if `conforming`)."""
    if fmt == "json":
        assert_json_plays(text, humanoid, animation)
        return
    assert_plays(fmt, text, humanoid, animation)
    if fmt == "x3d":
        assert_valid_x3d(text)
    if fmt != "html":  # the X3DOM flavour has no H-Anim nodes left to validate
        assert_no_new_findings(fmt, text, scene, humanoid)
        if conforming:
            assert not validation_errors(read_back(fmt, text))


_BASELINES: dict[tuple[str, str], set[str]] = {}  # (avatar file, format) -> its errors


def validation_errors(scene: Scene) -> set[str]:
    from step2vrml.avatar.validate import validate_scene

    return {d.message for d in validate_scene(scene) if d.severity == "error"}


def assert_no_new_findings(fmt: str, text: str, scene: Scene, humanoid) -> None:
    """`step2vrml validate` finds no error in the output that the avatar itself does not have.

    The baseline is the avatar alone and the avatar written in `fmt` with an
    empty clip (a conversion judges the avatar by the other version's rules,
    which says something about the avatar, not about our animation).
    """
    key = (scene.filename, fmt)
    if key not in _BASELINES:
        empty = Animation(1.0, {}, name="empty")
        _BASELINES[key] = validation_errors(scene) | validation_errors(
            read_back(fmt, emit(fmt, scene, humanoid, [empty])))
    new = validation_errors(read_back(fmt, text)) - _BASELINES[key]
    assert not new, sorted(new)


# ------------------------------------------------------------------ numbers and names

@pytest.mark.parametrize("value, decimals, expected", [
    (0.123449, 4, 0.1234), (-0.00001, 4, 0), (2.0, 4, 2), (-0.0, 4, 0), (1.99999, 4, 2),
    (0.000015, 5, 0.00002), (-1.25, 5, -1.25),
])
def test_numbers_are_compact(value, decimals, expected):
    result = number(value, decimals)
    assert result == expected and type(result) is type(expected)


@pytest.mark.parametrize("q, expected", [
    ([1, 0, 0, 0], [0, 0, 1, 0]),
    ([-1, 0, 0, 0], [0, 0, 1, 0]),
    (quat([0, 1, 0], np.pi / 2), [0, 1, 0, np.pi / 2]),
    (np.negative(quat([0, 1, 0], np.pi / 2)), [0, 1, 0, np.pi / 2]),  # w < 0: same rotation, angle <= pi
    (quat([1, 0, 0], np.pi), [1, 0, 0, np.pi]),
    ([np.cos(2e-5), np.sin(2e-5), 0, 0], [0, 0, 1, 0]),  # rounds to no rotation: written as identity
])
def test_quaternions_become_axis_angle(q, expected):
    np.testing.assert_allclose(axis_angles(np.array([q]))[0], expected, atol=1e-12)


def test_axis_angle_keeps_angle_in_zero_to_pi():
    rng = np.random.default_rng(7)
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    aa = axis_angles(q)
    assert np.all((aa[:, 3] >= 0) & (aa[:, 3] <= np.pi + 1e-12))
    assert rotation_error(to_quats(aa.ravel()), q).max() < 1e-6  # arccos near 1 is coarse


def test_keys_are_fractions_of_the_clip():
    assert key_items(np.array([0, 0.5, 1.999999, 2.0]), 2.0) == [0, 0.25, 1, 1]


def test_fresh_names_never_collide():
    names = Names({"step2vrml_wave_Timer", "step2vrml_wave_Timer_2"})
    assert names.fresh("step2vrml_wave_Timer") == "step2vrml_wave_Timer_3"
    assert names.fresh("a b-c") == "a_b_c" and names.fresh("a b-c") == "a_b_c_2"
    assert names.fresh("9lives") == "_9lives"


@pytest.mark.parametrize("path, fmt", [("x.wrl", "wrl"), ("x.X3D", "x3d"), ("x.x3dv", "x3dv"),
                                       ("x.html", "html"), ("x.json", "json"),
                                       (None, "wrl"), ("-", "wrl")])
def test_format_follows_extension(path, fmt):
    assert format_for_path(path) == fmt


@pytest.mark.parametrize("path, words", [("walk.obj", "'.obj' names no format"), ("walk.foo", "'.foo'"),
                                         ("walk", "no extension")])
def test_an_extension_naming_no_format_is_an_error(path, words):
    with pytest.raises(StepError) as caught:
        format_for_path(path)
    message = caught.value.diagnostics[0].message
    assert words in message and ".wrl, .x3d" in message


# ------------------------------------------------------------------ the tiny avatar: golden + round trip

@pytest.mark.parametrize("fmt", FORMATS)
def test_golden(fmt):
    scene, humanoid = tiny()
    text = emit(fmt, scene, humanoid, [wave(names_of(humanoid))])
    path = GOLDEN / f"tiny_wave.{fmt}"
    if os.environ.get("STEP2VRML_UPDATE_GOLDEN") == "1":
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    expected = path.read_text(encoding="utf-8")
    if text != expected:
        diff = "".join(list(difflib.unified_diff(expected.splitlines(True), text.splitlines(True),
                                                 str(path), "emitted"))[:80])
        pytest.fail(f"{fmt} output differs from {path} (STEP2VRML_UPDATE_GOLDEN=1 rewrites):\n{diff}")


@pytest.mark.parametrize("fmt", FORMATS)
def test_tiny_round_trip(fmt):
    scene, humanoid = tiny()
    animation = wave(names_of(humanoid))
    text = emit(fmt, scene, humanoid, [animation])
    check_output(fmt, text, humanoid, animation, scene)


@pytest.mark.parametrize("fmt", FORMATS)
def test_output_is_deterministic(fmt):
    scene, humanoid = tiny()
    first = emit(fmt, scene, humanoid, [wave(names_of(humanoid))])
    second = emit(fmt, *tiny(), [wave(names_of(humanoid))])
    assert first == second


def test_emitting_leaves_the_avatar_unchanged():
    scene, humanoid = tiny()
    before = parse_vrml(TINY, "tiny.wrl")
    for fmt in FORMATS:
        emit(fmt, scene, humanoid, [wave(names_of(humanoid))], EmitOptions(start="click"))
    assert scene == before


def test_joint_without_def_gets_one():
    scene, humanoid = tiny()
    assert humanoid.joints["r_elbow"].def_name is None
    text = emit("wrl", scene, humanoid, [wave(names_of(humanoid))])
    out = parse_vrml(text, "out.wrl")
    assert out.defs()["hanim_r_elbow"].type == "Joint"
    assert ("hanim_r_elbow", "rotation") in driven(out)


def test_def_names_never_collide_with_the_avatars():
    text = TINY + "DEF step2vrml_wave_Timer Group {}\nDEF step2vrml_wave_r_shoulder_Rot Group {}\n"
    scene = parse_vrml(text, "collide.wrl")
    humanoid = find_humanoids(scene)[0]
    out = parse_vrml(emit("wrl", scene, humanoid, [wave(names_of(humanoid))]), "out.wrl")
    defs = out.defs()
    assert defs["step2vrml_wave_Timer"].type == "Group"
    assert defs["step2vrml_wave_Timer_2"].type == "TimeSensor"
    assert driven(out)[("hanim_r_shoulder", "rotation")]["timer"] == "step2vrml_wave_Timer_2"
    names = [n.def_name for n in out.nodes() if n.def_name]
    assert len(names) == len(set(names))


def test_start_on_load_sets_the_start_time_once():
    scene, humanoid = tiny()
    out = parse_vrml(emit("wrl", scene, humanoid, [wave(names_of(humanoid))]), "out.wrl")
    starts = [r for r in out.routes() if r.to_field == "set_startTime"]
    assert [(r.from_node, r.from_field) for r in starts] == [("step2vrml_Loader", "cycleTime")]
    timer = out.defs()["step2vrml_wave_Timer"]
    assert timer.fields["loop"].items == [True] and timer.fields["stopTime"].items == [1]
    x3d = read_back("x3d", emit("x3d", scene, humanoid, [wave(names_of(humanoid))], EmitOptions(loop=False)))
    chain = [(r.from_node, r.from_field, r.to_node) for r in x3d.routes() if "step2vrml_Start" in
             (r.from_node, r.to_node)]
    assert chain == [("step2vrml_Loader", "isActive", "step2vrml_Start"),
                     ("step2vrml_Start", "triggerTime", "step2vrml_wave_Timer")]
    assert x3d.defs()["step2vrml_wave_Timer"].fields["loop"].items == [False]


@pytest.mark.parametrize("fmt", ["wrl", "x3d", "x3dv", "html"])
def test_start_on_click_puts_a_touch_sensor_beside_the_body(fmt):
    scene, humanoid = tiny()
    text = emit(fmt, scene, humanoid, [wave(names_of(humanoid))], EmitOptions(start="click"))
    if fmt == "x3d":
        assert_valid_x3d(text)
    out = read_back(fmt, text)
    groups = [n for n in out.nodes() if n.type == "Group" and isinstance(n.fields.get("children"), NodeList)
              and any(getattr(c, "type", None) == "TouchSensor" for c in n.fields["children"].nodes)]
    assert len(groups) == 1
    kinds = [getattr(c, "def_name", None) for c in groups[0].fields["children"].nodes]
    assert kinds == ["step2vrml_Touch", "hanim_Tiny"]
    starts = [(r.from_node, r.from_field, r.to_node) for r in out.routes() if r.to_field == "set_startTime"]
    assert starts == [("step2vrml_Touch", "touchTime", "step2vrml_wave_Timer")]
    assert "step2vrml_Loader" not in out.defs()


@pytest.mark.parametrize("fmt", ["wrl", "x3d", "html"])
def test_captions_show_only_in_their_window(fmt):
    scene, humanoid = tiny()
    out = read_back(fmt, emit(fmt, scene, humanoid, [wave(names_of(humanoid))]))
    display = out.defs()["step2vrml_wave_Caption1"]
    assert display.fields["scale"].items == [0, 0, 0]
    texts = [n for n in display.walk() if n.type == "Text"]
    assert texts[0].fields["string"].items == ["hello, world"]
    chain = driven(out)[("step2vrml_wave_Caption1", "scale")]
    assert chain["key"] == [0, 0.25, 0.25, 0.625, 0.625, 1]
    shown = np.reshape(chain["keyValue"], (-1, 3))[:, 0].tolist()
    assert shown == [0, 0, 1, 1, 0, 0]


def test_several_clips_each_get_a_timer():
    scene, humanoid = tiny()
    clips = [wave(names_of(humanoid)), wave(names_of(humanoid), body=False, name="again")]
    out = parse_vrml(emit("wrl", scene, humanoid, clips), "out.wrl")
    timers = sorted(n.def_name for n in out.nodes() if n.type == "TimeSensor")
    assert timers == ["step2vrml_Loader", "step2vrml_again_Timer", "step2vrml_wave_Timer"]
    started = [r.to_node for r in out.routes() if r.to_field == "set_startTime"]
    assert started == ["step2vrml_wave_Timer"]  # the others wait for a page script
    with pytest.raises(StepError, match="two clips are named"):
        emit("wrl", scene, humanoid, [clips[0], clips[0]])


def test_fragment_has_end_tags_and_ids():
    scene, humanoid = tiny()
    fragment = x3dom_scene_fragment(scene, humanoid, [wave(names_of(humanoid))])
    assert fragment.startswith("<Scene>") and "/>" not in fragment
    assert "<Box size='0.3 0.2 0.2'></Box>" in fragment
    assert "<Transform DEF='hanim_r_shoulder'" in fragment and "id='hanim_r_shoulder'" in fragment
    assert "Joint" not in fragment and "PROTO" not in fragment and "ProtoDeclare" not in fragment


def test_page_links_or_expects_the_player():
    scene, humanoid = tiny()
    page = emit("html", scene, humanoid, [wave(names_of(humanoid))], EmitOptions(title="Wave <1>"))
    assert "<title>Wave &lt;1&gt;</title>" in page
    assert '<script src="x3dom.js"></script>' in page and "<noscript>" in page
    page = emit("html", scene, humanoid, [wave(names_of(humanoid))],
                EmitOptions(x3dom="https://example.org/x3dom/1.8.3/"))
    assert '<script src="https://example.org/x3dom/1.8.3/x3dom.js"></script>' in page


# ------------------------------------------------------------------ shipped and corpus avatars

SHIPPED = sorted(shipped_avatars())
CORPUS_AVATARS = ["nancy/nancy.wrl", "hier2x3d/Humanoid1.x3d", "hier2x3d/Humanoid4.x3d",
                  "hier2x3d/Humanoid2NoSegSite.x3dv"]


@lru_cache(maxsize=None)
def loaded(avatar: str):
    scene, humanoids = load_avatar(avatar)
    return scene, humanoids[0]


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("avatar", SHIPPED + [str(CORPUS / a) for a in CORPUS_AVATARS],
                         ids=lambda a: Path(a).name)
def test_avatars_round_trip(avatar, fmt):
    scene, humanoid = loaded(avatar)
    animation = wave(names_of(humanoid))
    warnings: list = []
    text = emit(fmt, scene, humanoid, [animation], EmitOptions(), warnings)
    check_output(fmt, text, humanoid, animation, scene, conforming=avatar in SHIPPED)


def test_nancy_keeps_its_own_animation_unless_stripped():
    scene, humanoid = loaded(str(CORPUS / "nancy" / "nancy.wrl"))
    animation = wave(names_of(humanoid))
    kept = parse_vrml(emit("wrl", scene, humanoid, [animation]), "kept.wrl")
    stripped = parse_vrml(emit("wrl", scene, humanoid, [animation], EmitOptions(strip_animation=True)),
                          "stripped.wrl")
    own = len(scene.routes())
    ours = len(stripped.routes())
    assert own == 146 and len(kept.routes()) == own + ours
    assert {n.def_name for n in stripped.nodes() if n.type == "TimeSensor"} == {
        "step2vrml_wave_Timer", "step2vrml_Loader"}
    assert not [n for n in stripped.nodes() if n.type == "Script"]
    assert {"Walk_Time", "Stand_Time", "nancy_script"} <= set(kept.defs())


def test_strip_counts_what_it_removes():
    scene, _ = loaded(str(CORPUS / "nancy" / "nancy.wrl"))
    import copy

    removed = strip_animation(copy.deepcopy(scene))
    assert removed["ROUTE"] == 146 and removed["TimeSensor"] == 4 and removed["Script"] == 1


def test_x3d_to_vrml97_reports_what_it_drops():
    scene, humanoid = loaded(str(CORPUS / "hier2x3d" / "Humanoid1.x3d"))
    warnings: list = []
    text = emit("wrl", scene, humanoid, [wave(names_of(humanoid))], EmitOptions(), warnings)
    messages = " ".join(w.message for w in warnings)
    assert "skin" in messages and "LineSet" in messages
    out = parse_vrml(text, "out.wrl")
    assert {"Humanoid", "Joint", "Segment", "Site"} <= {p for p in out.protos()}
    assert not [n for n in out.nodes() if n.type.startswith("HAnim") or n.type == "LineSet"]
    assert [n.fields["version"].items for n in out.nodes() if n.type == "Humanoid"] == [["1.1"]]


def test_vrml97_to_x3d_makes_hanim_nodes():
    scene, humanoid = loaded(str(CORPUS / "nancy" / "nancy.wrl"))
    out = read_back("x3d", emit("x3d", scene, humanoid, [wave(names_of(humanoid))]))
    kinds = {n.type for n in out.nodes()}
    assert {"HAnimHumanoid", "HAnimJoint", "HAnimSegment"} <= kinds
    assert not kinds & {"Joint", "Segment", "Humanoid"} and not out.protos()
    body = next(n for n in out.nodes() if n.type == "HAnimHumanoid")
    assert {"skeleton", "joints", "segments"} <= set(body.fields)
    # the viewpoints stand in the world (emit/world.py), not in the humanoid that travels
    assert not body.fields.get("viewpoints") or not body.fields["viewpoints"].nodes
    assert "Viewpoint" in kinds
    assert all(isinstance(u, Use) for u in body.fields["joints"].nodes)


# ---------------------------------------------------------------- the private copy (emit/tree.py clone_scene)

COPY_AVATARS = ["default", str(CORPUS / "nancy" / "nancy.wrl"), str(CORPUS / "hier2x3d" / "Humanoid1.x3d")]


def _all_items(scene: Scene) -> list:
    """Every node and USE of the scene graph and of PROTO bodies, in document order."""
    from step2vrml.avatar.scene import Proto
    from step2vrml.emit.tree import slots

    items = [item for _, _, item in slots(scene)]
    for st in scene.statements:
        if isinstance(st, Proto):
            items += [n for item in st.body if hasattr(item, "walk") for n in item.walk()]
    return items


@pytest.mark.parametrize("avatar", COPY_AVATARS, ids=lambda a: Path(a).name)
def test_clone_scene_is_a_deep_copy(avatar):
    from step2vrml.emit.tree import clone_scene

    scene, _ = loaded(avatar)
    memo: dict = {}
    copied = clone_scene(scene, memo)
    assert copied == scene and copied is not scene
    originals, copies = _all_items(scene), _all_items(copied)
    assert len(originals) == len(copies)
    assert not {id(x) for x in originals} & {id(x) for x in copies}
    for old, new in zip(originals, copies):
        assert memo[id(old)] is new
        if isinstance(old, Use) and old.node is not None:
            assert new.node is memo[id(old.node)]  # a USE leads to the copy of its node
    copied.statements[-1:] = []
    assert copied != scene


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("avatar", COPY_AVATARS, ids=lambda a: Path(a).name)
def test_emit_twice_leaves_the_caller_scene_unchanged(avatar, fmt):
    import copy

    scene, humanoid = loaded(avatar)
    snapshot = copy.deepcopy((scene, humanoid))
    joint_defs = {name: j.node.def_name for name, j in humanoid.joints.items() if j.node is not None}
    animation = wave(names_of(humanoid))
    first = emit(fmt, scene, humanoid, [animation], EmitOptions(start="click"))
    second = emit(fmt, scene, humanoid, [animation], EmitOptions(start="click"))
    assert first == second
    assert scene == snapshot[0]
    assert {n: j.node.def_name for n, j in humanoid.joints.items() if j.node is not None} == joint_defs
    assert humanoid.node.def_name == snapshot[1].node.def_name
    assert any(humanoid.node is n for n in scene.nodes())  # the model still points into the caller's scene


@pytest.mark.parametrize("fmt", ["wrl", "x3d", "x3dv"])
def test_the_animation_part_leaves_the_avatar_and_its_world_out(fmt):
    from step2vrml import compile_script
    from step2vrml.emit import animation_part

    text = compile_script("walk_forward(h, 0.5, 2).", "default", format=fmt)
    part = animation_part(text, fmt)
    assert part and len(part) < len(text) / 4
    assert "step2vrml_Floor" not in part and "step2vrml_Viewpoints" not in part and "hanim_l_hip" in text
    assert "Joint" not in part.split("ROUTE")[0].replace("_Rot", "")  # no avatar node before the ROUTEs
