"""Shared clocks outside the command line: a clocked Animation in; the gallery's angle plot, the author page's through-the-body check and every front end's `clocks` option read it in the clip's seconds.

A track on a shared clock keys warped seconds (`Animation.baked()` gives the
clip's own), so anything that reads key times as seconds must read the baked
clip. The clip here is one eased move of three joints (one clock): its
right arm swings through the torso early in the move, which the plain clip
shows at 0.33 s.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from step2vrml import resident
from step2vrml.author import api
from step2vrml.author.avatars import AvatarCache
from step2vrml.author.collide import body_passes
from step2vrml.avatar.loader import load_avatar
from step2vrml.diagnostics import StepError
from step2vrml.evaluate import evaluate
from step2vrml.gallery.compiler import Workshop
from step2vrml.gallery.manifest import load_manifest
from step2vrml.gallery.plots import angle_plot, joint_angles
from step2vrml.motion.clockmodes import DEFAULT_CLOCKS
from step2vrml.motion.reduce import Reduction
from step2vrml.step.library import stdlib_programs
from step2vrml.step.parser import parse

SWING = ("par([turn(h, r_shoulder, left, 1.5), turn(h, r_elbow, front, 1.5), "
         "turn(h, l_shoulder, front_up2, 1.5)]).\n")


@lru_cache(maxsize=None)
def humanoid():
    return load_avatar("default")[1][0]


@lru_cache(maxsize=None)
def swing(clocks: str):
    return evaluate(parse(SWING, "swing.step"), humanoid(), library=stdlib_programs(),
                    reduction=Reduction(clocks=clocks))


def test_the_swing_is_on_one_clock():
    shared = swing("shared")
    assert list(shared.clocks) == ["Clock1"] and all(t.clock == "Clock1" for t in shared.tracks.values())
    assert not swing("none").clocks


def test_the_angle_plot_reads_clocked_tracks_in_the_clips_seconds():
    plain, shared = joint_angles(swing("none")), joint_angles(swing("shared"))
    assert set(plain) == set(shared)
    for name, (times, angles) in plain.items():
        got = np.interp(times, *shared[name])  # the clocked curve at the plain keys' seconds
        assert np.max(np.abs(got - angles)) < 3.0, name  # both within the 2 mm rule of one motion
    assert angle_plot(swing("shared"), "swing") == angle_plot(swing("shared").baked(), "swing")


def test_the_through_the_body_check_reads_clocked_tracks_in_the_clips_seconds():
    messages = lambda a: [d.message for d in body_passes(humanoid(), a)]
    plain = messages(swing("none"))
    assert plain and all(m.startswith("at 0.33 s ") for m in plain)
    assert messages(swing("shared")) == plain


# ------------------------------------------------------------ the front ends' `clocks` option

def _manifest(tmp_path, extra: str, kind: str = "step") -> Path:
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "swing.step").write_text(SWING, encoding="utf-8")
    (tmp_path / "word.txt").write_text("Ζαχαρίας\n", encoding="utf-8")
    script = "swing.step" if kind == "step" else "word.txt"
    (tmp_path / "manifest.toml").write_text(
        f'[[entry]]\ntitle="s"\ncategory="signs"\nscript="{script}"\nkind="{kind}"\ndescription="d"\n{extra}\n',
        encoding="utf-8")
    return tmp_path / "manifest.toml"


@pytest.mark.parametrize("kind", ["step", "sign"])
def test_a_gallery_entry_takes_its_commands_clocks_or_its_own(tmp_path, kind):
    (default,) = load_manifest(_manifest(tmp_path, "", kind))
    (shared,) = load_manifest(_manifest(tmp_path, 'clocks = "shared"', kind))
    (plain,) = load_manifest(_manifest(tmp_path, 'clocks = "none"', kind))
    assert default.problem is shared.problem is plain.problem is None and default.clocks is None
    shop = Workshop()
    routed = lambda e: "ScalarInterpolator" in shop.compile(e, "default").files["wrl"]
    assert routed(shared) and not routed(plain)
    assert routed(default) == (DEFAULT_CLOCKS["compile" if kind == "step" else "sign"] == "shared")
    compiled = shop.compile(shared, "default")
    assert "ScalarInterpolator" in compiled.fragment and compiled.animation.clocks
    assert angle_plot(compiled.animation, "s") == angle_plot(compiled.animation.baked(), "s")


def test_a_bad_gallery_clocks_value_is_the_entrys_problem(tmp_path):
    (entry,) = load_manifest(_manifest(tmp_path, 'clocks = "yes"'))
    assert "unknown clocks 'yes'" in entry.problem.message and entry.problem.span.line == 1


def test_the_resident_request_takes_clocks_and_checks_it():
    plain = resident.request_from_json({"text": "Ζαχαρίας"}, "sign")
    shared = resident.request_from_json({"text": "Ζαχαρίας", "clocks": "shared"}, "sign")
    assert plain.clocks is None and "--clocks=shared" in resident.argv_of(shared)
    assert not any(a.startswith("--clocks") for a in resident.argv_of(plain))  # the command's default
    assert "--clocks=none" in resident.argv_of(resident.request_from_json(
        {"script": SWING, "clocks": "none"}, "compile"))
    for bad in ("shard", 1):
        with pytest.raises(StepError, match="unknown clocks"):
            resident.request_from_json({"script": SWING, "clocks": bad}, "compile")
    reply = resident.serve_request(resident.Request("compile", SWING, format="x3d", clocks="shared"))
    assert reply.ok and b"ScalarInterpolator" in reply.output
    assert b"ScalarInterpolator" not in resident.serve_request(
        resident.Request("compile", SWING, format="x3d", clocks="none")).output


def test_the_author_api_takes_clocks_and_checks_it():
    cache = AvatarCache()
    out = {c: api.compile_request(cache, {"script": SWING, "avatar": "default", "format": f, "clocks": c})
           for c, f in (("shared", "x3dom"), ("none", "x3dom"))}
    assert all(o["ok"] for o in out.values())
    assert "ScalarInterpolator" in out["shared"]["fragment"] and "ScalarInterpolator" not in out["none"]["fragment"]
    wrl = api.compile_request(cache, {"script": SWING, "avatar": "default", "format": "wrl", "clocks": "shared"})
    assert "ScalarInterpolator" in wrl["file"]
    passes = lambda o: [w["message"] for w in o["warnings"] if "passes through" in w["message"]]
    assert passes(out["shared"]) == passes(out["none"]) and passes(out["none"])
    default = api.compile_request(cache, {"script": SWING, "avatar": "default"})
    assert ("ScalarInterpolator" in default["fragment"]) == (DEFAULT_CLOCKS["compile"] == "shared")
    bad = api.compile_request(cache, {"script": SWING, "avatar": "default", "clocks": "shard"})
    assert not bad["ok"] and "unknown clocks 'shard'" in bad["diagnostics"][0]["message"]


def test_a_manifest_files_clocks_is_each_entrys_unless_it_has_its_own(tmp_path):
    path = _manifest(tmp_path, "")
    text = path.read_text(encoding="utf-8")
    path.write_text('clocks = "shared"\n' + text + text.replace('title="s"', 'title="t"\nclocks = "none"'),
                    encoding="utf-8")
    first, second = load_manifest(path)
    assert first.problem is second.problem is None and (first.clocks, second.clocks) == ("shared", "none")
    path.write_text('clocks = "sometimes"\n' + text, encoding="utf-8")
    assert "unknown clocks 'sometimes'" in load_manifest(path)[0].problem.message


def test_a_rebuild_sees_a_manifest_files_clocks(tmp_path):
    from step2vrml.gallery.build import build_site

    path = _manifest(tmp_path / "src", "")
    site = tmp_path / "site"
    assert build_site(path.parent, site, thumbnails_on=False, progress=False).built == ["swing"]
    path.write_text('clocks = "shared"\n' + path.read_text(encoding="utf-8"), encoding="utf-8")
    again = build_site(path.parent, site, thumbnails_on=False, progress=False)
    assert again.built == ["swing"] and "ScalarInterpolator" in (site / "entries" / "swing" / "swing-default.wrl").read_text("utf-8")


# ------------------------------------------------------------ the defaults

def test_sign_and_notation_default_to_shared_clocks_and_compile_to_none(tmp_path, capsys):
    from step2vrml.cli import main

    script = tmp_path / "swing.step"
    script.write_text(SWING, encoding="utf-8")
    runs = {"sign": ["sign", "Ζαχαρίας"], "notation": ["notation", "hamflathand hamchest hammover"],
            "compile": [str(script), "default"]}
    for command, argv in runs.items():
        routed = {}
        for clocks in (None, "none", "shared"):
            out = tmp_path / f"{command}-{clocks}.wrl"
            assert main(argv + ["-o", str(out)] + ([] if clocks is None else ["--clocks", clocks])) == 0
            routed[clocks] = out.read_bytes()
        assert routed[None] == routed[DEFAULT_CLOCKS[command]] != routed["none" if DEFAULT_CLOCKS[command] ==
                                                                         "shared" else "shared"]
        assert b"ScalarInterpolator" in routed["shared"] and b"ScalarInterpolator" not in routed["none"]
    assert DEFAULT_CLOCKS == {"compile": "none", "sign": "shared", "notation": "shared"}


def test_the_walk_is_the_same_file_on_shared_clocks(tmp_path, capsys):
    from conftest import ROOT
    from step2vrml.cli import main

    walk = ROOT / "gallery" / "body" / "walk.step"
    files = [tmp_path / "plain.wrl", tmp_path / "shared.wrl"]
    for out, clocks in zip(files, ("none", "shared")):
        assert main([str(walk), "default", "--clocks", clocks, "-o", str(out)]) == 0
    assert files[0].read_bytes() == files[1].read_bytes()
