"""The emit memo (emit/avatar_text.py): clips compiled through it give the fresh emit's bytes in every text format; a changed avatar or option misses; no later emit changes an entry."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from step2vrml.avatar.loader import load_avatar
from step2vrml.avatar.prewritten import Prewritten
from step2vrml.avatar.scene import Values
from step2vrml.avatar.vrml_writer import write_node
from step2vrml.emit import avatar_text, emit, gltf_body
from step2vrml.emit.common import EmitOptions
from step2vrml.motion.tracks import Animation, Caption, PositionTrack, RotationTrack
from test_emit import names_of, quat, tiny, wave

FORMATS = ("wrl", "x3d", "x3dv", "html")
AVATARS = ("default", "hanim_models/default.x3d")


@pytest.fixture(autouse=True)
def empty_memo(monkeypatch):
    monkeypatch.setattr(avatar_text, "EAGER", True)
    monkeypatch.setenv("STEP2VRML_CACHE", "off")  # entries in memory only (test_the_user_cache_... sets one)
    avatar_text.clear()
    gltf_body.clear()
    yield
    avatar_text.clear()
    gltf_body.clear()


def fresh(fmt, scene, humanoid, clips, options=EmitOptions()):
    """(text, warnings) of the emit with the memo off."""
    warnings: list = []
    avatar_text.ENABLED = False
    try:
        return emit(fmt, scene, humanoid, clips, options, warnings), warnings
    finally:
        avatar_text.ENABLED = True


def memo(fmt, scene, humanoid, clips, options=EmitOptions()):
    warnings: list = []
    return emit(fmt, scene, humanoid, clips, options, warnings), warnings


def clip(humanoid, name: str, joints=("r_shoulder", "l_elbow"), travel: float = 0.0, caption: str | None = None,
         ball: bool = False) -> Animation:
    """A hand-built clip: the joints bend, the body travels `travel` metres, maybe a caption and a ball."""
    t = np.linspace(0.0, 1.5, 4)
    tracks = {humanoid.joint(j).name: RotationTrack(j, t, [quat([1, 0.3, 0], a) for a in np.linspace(0, 1, 4)])
              for j in joints}
    extra = {}
    if travel:
        extra["translation"] = PositionTrack("body", [0, 1.5], [[0, 0, 0], [0, 0, travel]])
    if ball:
        extra["objects"] = {"ball": PositionTrack("ball", [0, 1], [[0.5, 0.11, 0.6], [0.2, 0.11, 0.9]])}
    captions = [Caption(0.2, 1.0, caption)] if caption else []
    return Animation(1.5, tracks, captions=captions, name=name, **extra)


def loaded(avatar: str):
    scene, humanoids = load_avatar(avatar)
    return scene, humanoids[0]


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("avatar", AVATARS)
def test_clips_through_the_memo_give_the_fresh_bytes(avatar, fmt):
    scene, humanoid = loaded(avatar)
    memo(fmt, scene, humanoid, [clip(humanoid, "first")])
    others = [[clip(humanoid, "second", ("l_shoulder", "skullbase"), caption="καλημέρα <&>")],
              [clip(humanoid, "third", ball=True), clip(humanoid, "fourth", ("r_hip",))]]
    for clips in others:
        assert memo(fmt, scene, humanoid, clips) == fresh(fmt, scene, humanoid, clips)
    assert avatar_text.counts == {"miss": 1, "hit": 2}
    walks = [[clip(humanoid, "walk", travel=2.0)], [clip(humanoid, "walk_far", travel=3.5, ball=True)]]
    for clips in walks:  # a path view: one more entry, then a hit
        assert memo(fmt, scene, humanoid, clips) == fresh(fmt, scene, humanoid, clips)
    for options in (EmitOptions(start="click", loop=False), EmitOptions(floor=False, info=("a", "b"), title="T")):
        for clips in others:
            assert memo(fmt, scene, humanoid, clips, options) == fresh(fmt, scene, humanoid, clips, options)
    assert avatar_text.counts == {"miss": 4, "hit": 5}
    assert all(entry is not None for entry in avatar_text._MEMO.values())


def test_the_memo_serves_every_avatar_object_with_the_same_content():
    scene, humanoid = loaded("default")
    other_scene, other_humanoid = copy.deepcopy((scene, humanoid))
    memo("wrl", scene, humanoid, [clip(humanoid, "first")])
    clips = [clip(other_humanoid, "second", caption="x")]
    assert memo("wrl", other_scene, other_humanoid, clips) == fresh("wrl", other_scene, other_humanoid, clips)
    assert avatar_text.counts == {"miss": 1, "hit": 1}


@pytest.mark.parametrize("fmt", ["wrl", "x3d"])
def test_a_changed_avatar_or_option_misses(fmt):
    scene, humanoid = loaded("default")
    first = [clip(humanoid, "first")]
    memo(fmt, scene, humanoid, first)
    for options in (EmitOptions(strip_animation=True), EmitOptions(floor=False), EmitOptions(start="click")):
        assert memo(fmt, scene, humanoid, first, options) == fresh(fmt, scene, humanoid, first, options)
    assert avatar_text.counts == {"miss": 4}
    # the caller changes its own avatar in place: one number, then a type (1.0 -> True), then a DEF
    center = humanoid.joint("l_elbow").node.fields["center"]
    before = memo(fmt, scene, humanoid, first)[0]
    center.items[1] += 0.25
    changed = memo(fmt, scene, humanoid, first)
    assert changed == fresh(fmt, scene, humanoid, first) and changed[0] != before
    material = next(n for n in scene.nodes() if n.type == "Material")
    material.fields["shininess"] = Values([1])
    one = memo(fmt, scene, humanoid, first)
    material.fields["shininess"] = Values([True])
    assert memo(fmt, scene, humanoid, first) == fresh(fmt, scene, humanoid, first) != one
    humanoid.joint("l_elbow").node.def_name = "hanim_elbow_renamed"
    renamed = memo(fmt, scene, humanoid, first)
    assert renamed == fresh(fmt, scene, humanoid, first) and "hanim_elbow_renamed" in renamed[0]
    assert avatar_text.counts["miss"] == 8 and avatar_text.counts["hit"] == 1


def _state(entry) -> tuple:
    """What an entry holds, as plain values (the Prewritten stand-ins by their lines)."""
    lines = [value.lines if kind == "text" else value for kind, value in entry.items]
    return (copy.deepcopy(lines), list(entry.body.lines), [list(v.lines) for v in entry.views],
            entry.names_at_start, entry.convert_names, list(entry.convert_warnings))


def test_no_later_emit_changes_an_entry_or_the_callers_avatar():
    scene, humanoid = loaded("default")
    pristine = copy.deepcopy((scene, humanoid))
    memo("x3d", scene, humanoid, [clip(humanoid, "first")])
    memo("wrl", scene, humanoid, [clip(humanoid, "first")])
    kept = {key: _state(entry) for key, entry in avatar_text._MEMO.items()}
    for fmt in ("wrl", "x3d"):
        for options in (EmitOptions(start="click"), EmitOptions(info=("x",))):
            for _ in range(2):
                memo(fmt, scene, humanoid, [clip(humanoid, "walk", travel=2.5, ball=True, caption="c")], options)
                memo(fmt, scene, humanoid, [clip(humanoid, "wave", ("r_elbow", "l_wrist"), ball=True)], options)
    assert avatar_text.counts["hit"] >= 8
    assert {key: _state(avatar_text._MEMO[key]) for key in kept} == kept
    assert (scene, humanoid.node) == (pristine[0], pristine[1].node)


def test_a_joint_without_a_def_name_is_compiled_fresh():
    scene, humanoid = tiny()  # its r_elbow Joint has no DEF: assemble's copy gets one
    shoulder_only = wave(names_of(humanoid), body=False)
    shoulder_only.tracks.pop(names_of(humanoid)["r_elbow"])
    memo("wrl", scene, humanoid, [shoulder_only])
    clips = [wave(names_of(humanoid), name="elbow")]
    assert memo("wrl", scene, humanoid, clips) == fresh("wrl", scene, humanoid, clips)
    assert avatar_text.counts == {"miss": 1, "fresh": 1}
    assert humanoid.joint("r_elbow").node.def_name is None


def test_prewritten_text_is_written_only_where_it_was_written():
    pre = Prewritten(["Group { }"], 2, "vrml97")
    with pytest.raises(ValueError):
        write_node(pre, 1)
    assert write_node(pre, 2) == "    Group { }"


@pytest.mark.parametrize("avatar", AVATARS)
def test_gltf_through_the_memo_gives_the_fresh_bytes_and_keeps_its_body(avatar):
    import pygltflib as g

    scene, humanoid = loaded(avatar)
    memo("glb", scene, humanoid, [clip(humanoid, "first")])
    (body,) = gltf_body._MEMO.values()
    before = copy.deepcopy([g.gltf_asdict(x) for x in (*body.nodes, *body.meshes, *body.materials,
                                                        *body.accessors)])
    for fmt in ("glb", "gltf", "glb"):
        for clips in ([clip(humanoid, "walk", ("l_hip", "r_knee"), travel=2.0)],
                      [clip(humanoid, "second", caption="x"), clip(humanoid, "third")]):
            assert memo(fmt, scene, humanoid, clips) == fresh(fmt, scene, humanoid, clips)
    assert avatar_text.counts == {"glb miss": 1, "glb hit": 6}
    assert [g.gltf_asdict(x) for x in (*body.nodes, *body.meshes, *body.materials, *body.accessors)] == before
    humanoid.joint("l_elbow").center[1] += 0.1  # the model changes: a miss
    changed = [clip(humanoid, "second")]
    assert memo("glb", scene, humanoid, changed) == fresh("glb", scene, humanoid, changed)
    assert avatar_text.counts["glb miss"] == 2


def test_a_filled_documents_json_is_pygltflibs_own():
    import pygltflib as g

    from step2vrml.emit.gltf import build

    scene, humanoid = loaded("default")
    build(humanoid, [clip(humanoid, "first")], [], scene)  # kept
    for name in ("second", "third"):  # the second hit writes the dicts the first one made
        doc = build(humanoid, [clip(humanoid, name, ("l_hip",), travel=1.0, caption="x")], [], scene)
        assert doc.body is not None and doc.body.written or name == "second"
        for separators, indent in (((",", ":"), None), (None, "  ")):
            assert doc.gltf_to_json(separators, indent) == g.GLTF2.gltf_to_json(doc, separators, indent)
    assert len(doc.body.written) == sum(len(getattr(doc.body, n)) for n in gltf_body.SHARED_LISTS)


def test_an_unchanged_scene_is_walked_once_for_all_formats(monkeypatch):
    scene, humanoid = loaded("default")
    clips = [clip(humanoid, "first", caption="x")]
    want = {fmt: fresh(fmt, scene, humanoid, clips) for fmt in ("wrl", "x3d", "x3dv", "glb")}
    taken = []
    real = avatar_text._take_snapshot
    monkeypatch.setattr(avatar_text, "_take_snapshot", lambda s: taken.append(s) or real(s))
    with avatar_text.unchanged(scene):
        got = {fmt: memo(fmt, scene, humanoid, clips) for fmt in want}
    assert got == want
    assert len(taken) == 1
    memo("wrl", scene, humanoid, clips)  # outside: taken afresh
    assert len(taken) == 2


def test_gzip_sizes_over_a_shared_start_are_the_one_shot_sizes():
    import gzip
    import random

    from step2vrml.gallery.gzip_size import CHECKPOINT, GzipSizes

    scene, humanoid = loaded("default")
    texts = [memo("wrl", scene, humanoid, [clip(humanoid, name, joints, travel, caption)])[0].encode()
             for name, joints, travel, caption in (("a", ("r_shoulder",), 0, None), ("b", ("l_hip",), 0, "x"),
                                                   ("c", ("r_knee",), 2.5, None))]
    rng = random.Random(1)
    noise = bytes(rng.randrange(256) for _ in range(3 * CHECKPOINT))
    texts += [texts[0][:CHECKPOINT * 2], texts[0][:CHECKPOINT * 2] + noise, noise[:100], b"", texts[1]]
    sizes = GzipSizes()
    for data in texts:
        assert sizes.size("wrl", data) == len(gzip.compress(data, 9, mtime=0))


def test_a_one_shot_emit_makes_no_entry():
    avatar_text.EAGER = False  # the fixture puts it back
    scene, humanoid = loaded("default")
    clips = [clip(humanoid, "first")]
    assert memo("wrl", scene, humanoid, clips) == fresh("wrl", scene, humanoid, clips)
    assert not avatar_text._MEMO
    second = [clip(humanoid, "second")]
    assert memo("wrl", scene, humanoid, second) == fresh("wrl", scene, humanoid, second)
    third = [clip(humanoid, "third")]
    assert memo("wrl", scene, humanoid, third) == fresh("wrl", scene, humanoid, third)
    assert avatar_text.counts == {"miss": 2, "hit": 1}


def test_the_user_cache_holds_entries_for_the_next_process(monkeypatch, tmp_path):
    monkeypatch.setenv("STEP2VRML_CACHE", str(tmp_path))
    avatar_text.EAGER = False
    scene, humanoid = loaded("default")
    for fmt in ("wrl", "x3d"):
        memo(fmt, scene, humanoid, [clip(humanoid, "first")])  # made and stored at once
        avatar_text.clear()  # a new process
        clips = [clip(humanoid, "second", caption="y")]
        assert memo(fmt, scene, humanoid, clips) == fresh(fmt, scene, humanoid, clips)
        assert avatar_text.counts == {"miss": 1, "disk": 1, "hit": 1}
        avatar_text.clear()
    for entry in tmp_path.glob("emit-avatar-*.pickle"):
        entry.write_bytes(entry.read_bytes()[:100])  # truncated: a miss, made again
    clips = [clip(humanoid, "third")]
    assert memo("wrl", scene, humanoid, clips) == fresh("wrl", scene, humanoid, clips)
    assert avatar_text.counts == {"miss": 1}
