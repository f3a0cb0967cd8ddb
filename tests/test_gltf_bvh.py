"""glTF 2.0 and BVH export: Khronos's validator on every avatar x clip, the glTF read back with pygltflib, the BVH read back by the PyPI `bvh` parser, both against our tracks."""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pygltflib
import pytest

from step2vrml.avatar.loader import load_avatar
from step2vrml.cli import main
from step2vrml.emit import emit
from step2vrml.emit.common import EmitOptions
from step2vrml.evaluate import evaluate
from step2vrml.motion import quat
from step2vrml.motion.sample import sample_rotations
from step2vrml.sign import sign_text
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

from conftest import CORPUS, GALLERY, ROOT

AVATARS = {"default": "default", "second": "second", "nancy": str(CORPUS / "nancy" / "nancy.wrl"),
           "Humanoid4": str(CORPUS / "hier2x3d" / "Humanoid4.x3d")}
CLIPS = ("walk", "sign", "fingerspell")
VALIDATOR = ROOT / "tools" / "gltf-validate.js"


def _clip(kind: str, humanoid):
    if kind == "walk":
        text = (GALLERY / "body" / "walk.step").read_text(encoding="utf-8")
        return evaluate(parse(text, "walk.step"), humanoid, library=stdlib_programs(), name="walk")
    return sign_text("καλημέρα" if kind == "sign" else "Ζωή", humanoid).animation


@pytest.fixture(scope="module")
def compiled():
    """(avatar, clip) -> (humanoid, animation, glb bytes, warnings)."""
    out = {}
    for name, avatar in AVATARS.items():
        scene, humanoids = load_avatar(avatar)
        for kind in CLIPS:
            animation = _clip(kind, humanoids[0])
            warnings: list = []
            data = emit("glb", scene, humanoids[0], [animation], EmitOptions(), warnings)
            out[name, kind] = (scene, humanoids[0], animation, data, warnings)
    return out


def test_khronos_validator_reports_no_errors(compiled, tmp_path):
    if shutil.which("node") is None or not (ROOT / "node_modules" / "gltf-validator").is_dir():
        pytest.fail("node and node_modules/gltf-validator are needed (make test installs them)")
    files = []
    for (name, kind), (_, _, _, data, _) in compiled.items():
        path = tmp_path / f"{kind}-{name}.glb"
        path.write_bytes(data)
        files.append(path)
    run = subprocess.run(["node", str(VALIDATOR), *map(str, files)], capture_output=True, text=True,
                         check=True)
    reports = [json.loads(line) for line in run.stdout.splitlines()]
    assert len(reports) == len(files)
    bad = {r["file"]: r["messages"] for r in reports if r["errors"]}
    assert not bad
    assert all(r["warnings"] == 0 for r in reports), [r for r in reports if r["warnings"]]


@pytest.mark.parametrize("avatar", list(AVATARS))
def test_glb_keeps_the_hierarchy_names_and_tracks(compiled, avatar):
    _, humanoid, animation, data, _ = compiled[avatar, "walk"]
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    nodes = {n.name: i for i, n in enumerate(gltf.nodes) if n.extras and "hanim" in n.extras}
    assert list(nodes) == list(humanoid.joints)
    for name, joint in humanoid.joints.items():
        node = gltf.nodes[nodes[name]]
        assert node.extras["hanim"] == joint.canonical
        kids = [gltf.nodes[c].name for c in node.children if c in nodes.values()]
        assert kids == [c for c in joint.children if c in humanoid.joints]
        parent = humanoid.joints[joint.parent].center if joint.parent else np.zeros(3)
        assert np.allclose(node.translation, np.asarray(joint.center) - parent, atol=1e-6)
    blob = gltf.binary_blob()
    (clip,) = gltf.animations
    assert clip.name == animation.name and clip.extras["duration"] == pytest.approx(animation.duration)
    by_node = {(c.target.node, c.target.path): clip.samplers[c.sampler] for c in clip.channels}
    for name, track in animation.tracks.items():
        sampler = by_node[nodes[name], "rotation"]
        times = _read(gltf, blob, sampler.input)
        values = _read(gltf, blob, sampler.output)
        assert np.all(np.diff(times) > 0)
        assert np.allclose(times, track.times, atol=1e-5)
        assert np.allclose(values, track.rotations[:, [1, 2, 3, 0]], atol=1e-6)
    if animation.translation is not None:
        sampler = by_node[0, "translation"]
        assert np.allclose(_read(gltf, blob, sampler.output), animation.translation.positions, atol=1e-6)


def _read(gltf, blob: bytes, accessor_index: int) -> np.ndarray:
    acc = gltf.accessors[accessor_index]
    view = gltf.bufferViews[acc.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
    data = np.frombuffer(blob, dtype=np.float32, count=acc.count * width, offset=view.byteOffset)
    return data.reshape(acc.count, width) if width > 1 else data


def test_geometry_materials_and_vrm_bones(compiled):
    _, humanoid, _, data, _ = compiled["default", "sign"]
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    assert len(gltf.meshes) >= 10 and gltf.materials
    for material in gltf.materials:
        assert material.pbrMetallicRoughness.metallicFactor == 0
    bones = gltf.scenes[0].extras["vrm"]["humanBones"]
    expect = {"hips": "HumanoidRoot", "head": "skullbase", "leftUpperArm": "l_shoulder",
              "leftLowerArm": "l_elbow", "leftHand": "l_wrist", "leftIndexProximal": "l_index1",
              "rightLittleDistal": "r_pinky3", "leftUpperLeg": "l_hip", "rightFoot": "r_ankle"}
    for bone, joint in expect.items():
        assert gltf.nodes[bones[bone]["node"]].name == joint
    assert len({b["node"] for b in bones.values()}) == len(bones)


def test_captions_travel_in_extras(compiled):
    _, _, animation, data, _ = compiled["default", "sign"]
    clip = pygltflib.GLTF2.load_from_bytes(data).animations[0]
    assert [c["text"] for c in clip.extras["captions"]] == [c.text for c in animation.captions]


def test_unconvertible_geometry_is_one_warning_per_kind(compiled):
    _, _, _, _, warnings = compiled["Humanoid4", "walk"]
    texts = [w.message for w in warnings]
    assert any(t.startswith("LineSet geometry not converted (") for t in texts)
    assert len(texts) == len(set(texts))
    _, _, _, _, warnings = compiled["nancy", "walk"]
    assert any("ImageTexture 'small_logo.gif'" in w.message for w in warnings)


def test_cli_writes_glb_gltf_and_bvh_by_extension(tmp_path, capsys):
    script = str(GALLERY / "body" / "greet.step")
    for suffix in ("glb", "gltf", "bvh"):
        assert main([script, "default", "-o", str(tmp_path / f"w.{suffix}")]) == 0
    glb = (tmp_path / "w.glb").read_bytes()
    assert glb[:4] == b"glTF"
    text = json.loads((tmp_path / "w.gltf").read_text())
    assert text["buffers"][0]["uri"].startswith("data:application/octet-stream;base64,")
    embedded = pygltflib.GLTF2.load_from_bytes(glb)
    assert len(text["nodes"]) == len(embedded.nodes) and len(text["accessors"]) == len(embedded.accessors)
    assert (tmp_path / "w.bvh").read_text().startswith("HIERARCHY\nROOT HumanoidRoot\n")
    # the same inputs give the same bytes
    assert main([script, "default", "-o", str(tmp_path / "again.glb")]) == 0
    assert (tmp_path / "again.glb").read_bytes() == glb


def test_bvh_read_back_by_an_independent_parser(compiled, tmp_path):
    from bvh import Bvh

    scene, humanoid, animation, _, _ = compiled["default", "walk"]
    text = emit("bvh", scene, humanoid, [animation], EmitOptions(fps=24))
    motion = Bvh(text)
    assert motion.get_joints_names() == list(humanoid.joints)
    assert motion.nframes == math.floor(animation.duration * 24 + 1e-6) + 1
    assert motion.frame_time == pytest.approx(1 / 24, abs=1e-6)
    driven = [n for n in ("l_hip", "r_shoulder", "l_knee") if n in animation.tracks]
    assert driven
    for frame in (10, motion.nframes // 2, motion.nframes - 5):
        t = frame / 24
        for name in driven:
            z, x, y = motion.frame_joint_channels(frame, name, ["Zrotation", "Xrotation", "Yrotation"])
            got = quat.mul(quat.mul(quat.from_axis_angle((0, 0, 1), math.radians(z)),
                                    quat.from_axis_angle((1, 0, 0), math.radians(x))),
                           quat.from_axis_angle((0, 1, 0), math.radians(y)))
            track = animation.tracks[name]
            want = sample_rotations(track.times, track.rotations, [t])[0]
            assert math.degrees(quat.angle_between(got, want)) < 1.0, (name, frame)
    offset = motion.joint_offset("l_knee")
    centre = humanoid.joints["l_knee"].center - humanoid.joints["l_hip"].center
    assert np.allclose(offset, centre * 100, atol=0.01)


def test_bvh_root_carries_the_body_travel(compiled):
    from bvh import Bvh

    scene, humanoid, animation, _, _ = compiled["default", "walk"]
    motion = Bvh(emit("bvh", scene, humanoid, [animation], EmitOptions()))
    first = motion.frame_joint_channels(0, "HumanoidRoot", ["Xposition", "Yposition", "Zposition"])
    last = motion.frame_joint_channels(motion.nframes - 1, "HumanoidRoot", ["Xposition", "Yposition", "Zposition"])
    travel = animation.translation.positions[-1] - animation.translation.positions[0]
    assert np.allclose(np.subtract(last, first) / 100, travel, atol=0.02)


def test_bvh_euler_decomposition_round_trips():
    from step2vrml.emit.bvh import zxy_degrees

    rng = np.random.default_rng(7)
    qs = rng.normal(size=(200, 4))
    qs /= np.linalg.norm(qs, axis=1, keepdims=True)
    for q, (z, x, y) in zip(qs, zxy_degrees(qs)):
        back = quat.mul(quat.mul(quat.from_axis_angle((0, 0, 1), math.radians(z)),
                                 quat.from_axis_angle((1, 0, 0), math.radians(x))),
                        quat.from_axis_angle((0, 1, 0), math.radians(y)))
        assert quat.angle_between(back, q) < 1e-6


def test_notation_writes_glb_and_bvh(tmp_path):
    sign = "hamflathand,hamextfingeru,hampalml,hamchest,hammoveo"
    assert main(["notation", sign, "-a", "default", "-o", str(tmp_path / "n.glb")]) == 0
    gltf = pygltflib.GLTF2.load_from_bytes((tmp_path / "n.glb").read_bytes())
    assert gltf.animations and any(c.target.path == "rotation" for c in gltf.animations[0].channels)
    assert main(["notation", sign, "-a", "default", "-o", str(tmp_path / "n.bvh"), "--fps", "24"]) == 0
    assert "Frame Time: 0.041667" in (tmp_path / "n.bvh").read_text()


def test_a_cast_gives_one_subtree_per_humanoid(tmp_path):
    out = tmp_path / "cast.glb"
    assert main([str(GALLERY / "dialogue" / "greeting.step"), "--scene", str(GALLERY / "dialogue" / "greeting.toml"),
                 "-o", str(out)]) == 0
    gltf = pygltflib.GLTF2.load_from_bytes(out.read_bytes())
    bodies = gltf.scenes[0].nodes
    assert len(bodies) == 2 == len(gltf.scenes[0].extras["hanim"]["cast"])
    driven = {c.target.node for c in gltf.animations[0].channels}
    for body in bodies:  # each member's own joints are animated
        stack, mine = [body], set()
        while stack:
            n = stack.pop()
            mine.add(n)
            stack += gltf.nodes[n].children
        assert driven & mine
