"""The gallery without a browser: manifests, the site build (pages, downloads, plots), broken entries and incremental rebuilds."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from lxml import etree, html

from conftest import GALLERY, ROOT
from step2vrml.diagnostics import StepError
from step2vrml.gallery.build import STATE_FILE, build_site
from step2vrml.gallery.manifest import CATEGORIES, load_manifest, load_manifests, manifest_files
from step2vrml.gallery.plots import SizeFigures, angle_plot, bitrate_figure

BODY = ["walk", "run", "jump", "greet", "bow", "nod", "shake_head", "shrug"]
THESIS = ["walk_forward", "run", "run_e", "look_at_ball", "run_to_ball", "touch_relative", "touch_absolute"]

GOOD = """
[[entry]]
title = "Nod"
category = "body"
script = "nod.step"
repeat = 2
description = "The head nods."

[[entry]]
id = "walk"
title = "Walk <two avatars>"
category = "body"
script = "walk.step"
avatars = ["default", "second"]
description = "Walks & swings."
"""
BROKEN = """
[[entry]]
title = "Broken"
category = "thesis"
script = "broken.step"
description = "Does not parse."
"""


def write_gallery(folder: Path, manifest: str = GOOD + BROKEN) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "manifest.toml").write_text(textwrap.dedent(manifest), encoding="utf-8")
    for name in ("nod", "walk"):
        (folder / f"{name}.step").write_text((GALLERY / "body" / f"{name}.step").read_text("utf-8"), "utf-8")
    (folder / "broken.step").write_text("% broken\nturn(humanoid, l_elbow, front fast).\n", "utf-8")
    return folder


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    src = write_gallery(tmp_path_factory.mktemp("src"))
    site = tmp_path_factory.mktemp("site")
    report = build_site(src, site, thumbnails_on=False, progress=False)
    return src, site, report


# ---------------------------------------------------------------- manifests

def test_shipped_manifest_has_body_and_thesis_examples():
    entries = load_manifest(GALLERY / "manifest.toml")
    scripts = {(e.category, e.script.stem) for e in entries}
    assert {("body", n) for n in BODY} <= scripts
    assert {("thesis", n) for n in THESIS} <= scripts
    assert all(e.problem is None for e in entries), [e.problem for e in entries if e.problem]
    by_stem = {e.script.stem: e for e in entries if e.category == "body"}
    assert len(by_stem["walk"].avatars) == 2 and len(by_stem["greet"].avatars) == 2


def test_every_gallery_toml_loads_with_unique_ids():
    files = manifest_files(GALLERY)
    assert files[0].name == "manifest.toml"
    entries = load_manifests(files)
    ids = [e.id for e in entries]
    assert len(ids) == len(set(ids))
    assert all(e.category in CATEGORIES for e in entries if e.problem is None)


@pytest.mark.parametrize("table, message", [
    ('title="a"\ncategory="bodyy"\nscript="nod.step"\ndescription="d"', "did you mean 'body'"),
    ('title="a"\ncategory="body"\nscript="nod.step"\ndescription="d"\nrepeet=2', "did you mean 'repeat'"),
    ('title="a"\ncategory="body"\nscript="missing.step"\ndescription="d"', "script 'missing.step' not found"),
    ('title="a"\ncategory="body"\nscript="nod.step"', "no 'description'"),
    ('title="a"\ncategory="body"\nscript="nod.step"\ndescription="d"\nrepeat=0', "'repeat' must be"),
    ('title="a"\ncategory="body"\nscript="nod.step"\ndescription="d"\nkind="video"', "unknown kind"),
    ('title="a"\ncategory="body"\nscript="nod.step"\ndescription="d"\navatars="default"\nid="Bad Id"',
     "entry id 'Bad Id'"),
])
def test_bad_entries_become_problems_at_their_line(tmp_path, table, message):
    write_gallery(tmp_path, GOOD + "\n[[entry]]\n" + table + "\n")
    entries = load_manifest(tmp_path / "manifest.toml")
    assert [e.problem is None for e in entries] == [True, True, False]
    problem = entries[2].problem
    assert message in problem.message
    text = (tmp_path / "manifest.toml").read_text("utf-8")
    headers = [i for i, line in enumerate(text.splitlines(), 1) if line.startswith("[[entry]]")]
    assert problem.span.line == headers[2]


def test_invalid_toml_is_an_error_with_its_position(tmp_path):
    (tmp_path / "manifest.toml").write_text('[[entry]]\ntitle = "a\n', encoding="utf-8")
    with pytest.raises(StepError) as info:
        load_manifest(tmp_path / "manifest.toml")
    span = info.value.diagnostics[0].span
    assert (span.file, span.line) == (str(tmp_path / "manifest.toml"), 2)


@pytest.mark.parametrize("category, given, expected", [
    ("signs", None, "Best_view"), ("phrases", None, "Best_view"), ("handshapes", None, "Best_view"),
    ("alphabet", None, "Best_view"), ("body", None, None), ("body", "Side_view", "Side_view"),
    ("signs", "hanim_Front_view", "hanim_Front_view"),
])
def test_viewpoint_defaults_by_category(tmp_path, category, given, expected):
    extra = f'\nviewpoint = "{given}"' if given else ""
    write_gallery(tmp_path, f'[[entry]]\ntitle="a"\ncategory="{category}"\nscript="nod.step"\ndescription="d"{extra}\n')
    (entry,) = load_manifest(tmp_path / "manifest.toml")
    assert entry.problem is None and entry.viewpoint == expected


def test_a_bad_viewpoint_value_is_a_problem(tmp_path):
    write_gallery(tmp_path, '[[entry]]\ntitle="a"\ncategory="signs"\nscript="nod.step"\ndescription="d"\nviewpoint=3\n')
    assert "'viewpoint' must be" in load_manifest(tmp_path / "manifest.toml")[0].problem.message


FRAGMENT = """<Scene>
  <Transform DEF='hanim_Humanoid'>
    <Group>
      <Viewpoint DEF='hanim_Front_view' description='Front_view' position='0 0.9 2.3'></Viewpoint>
      <Viewpoint DEF='hanim_Side_view' description='Side_view' position='2.3 0.9 0'></Viewpoint>
      <Viewpoint DEF='hanim_Best_view' description='Best_view' position='0 1.38 1.25'/>
    </Group>
    <Transform DEF='hanim_body'><Viewpoint DEF='inner' description='Inner_view'></Viewpoint></Transform>
  </Transform>
</Scene>"""


@pytest.mark.parametrize("name, first, note", [
    ("Best_view", "hanim_Best_view", None),
    ("hanim_Side_view", "hanim_Side_view", None),
    ("Front_view", "hanim_Front_view", None),
    ("Inner_view", "hanim_Front_view", "not beside"),  # another frame: not moved
    ("Nope_view", "hanim_Front_view", "no viewpoint 'Nope_view'"),
])
def test_the_start_viewpoint_moves_first_among_its_siblings(name, first, note):
    from step2vrml.gallery.compiler import _viewpoints, start_at_viewpoint

    text, why = start_at_viewpoint(FRAGMENT, name)
    assert _viewpoints(text)[0][0] == first
    assert sorted(_viewpoints(text)) == sorted(_viewpoints(FRAGMENT))  # moved, none lost or doubled
    assert (why is None) if note is None else (note in why)
    etree.fromstring(text)  # still well-formed


def test_sign_pages_start_at_the_signing_view(tmp_path):
    src = write_gallery(tmp_path / "src", '[[entry]]\ntitle="a"\ncategory="handshapes"\nscript="nod.step"\n'
                                          'description="d"\n')
    build_site(src, tmp_path / "site", thumbnails_on=False, progress=False)
    text = (tmp_path / "site" / "entries" / "nod" / "default.html").read_text("utf-8")
    assert re.findall(r"<Viewpoint DEF='([^']+)'", text)[0] == "hanim_Best_view"


# ---------------------------------------------------------------- the built site

def test_index_lists_every_entry_and_the_failed_one(built):
    _, site, report = built
    doc = html.parse(str(site / "index.html")).getroot()
    cards = {li.get("data-entry"): li for li in doc.iter("li")}
    assert set(cards) == {"nod", "walk", "broken"}
    assert "failed" in cards["broken"].get("class")
    assert re.search(r"broken\.step:2:\d+: error:", cards["broken"].text_content())
    assert set(report.built) == {"nod", "walk"} and set(report.failed) == {"broken"}
    assert cards["nod"].find_class("no-thumb") and not list(cards["nod"].iter("img"))
    assert "Walk <two avatars>" in cards["walk"].text_content()  # escaped, not markup


def test_every_local_link_of_every_page_resolves(built):
    _, site, _ = built
    pages = [site / "index.html", *sorted((site / "entries").rglob("*.html"))]
    assert len(pages) == 1 + 3  # nod/default, walk/default, walk/second
    for page in pages:
        doc = html.parse(str(page)).getroot()
        for el in doc.iter("a", "img", "link", "script"):
            ref = el.get("href") or el.get("src")
            if not ref or ref.startswith(("data:", "#", "http")):
                continue
            target = (page.parent / ref.split("#")[0].split("?")[0]).resolve()
            assert target.is_file(), f"{page.relative_to(site)} links to missing {ref}"


def test_entry_page_has_player_controls_source_and_figures(built):
    _, site, _ = built
    page = site / "entries" / "walk" / "default.html"
    text = page.read_text("utf-8")
    doc = html.fromstring(text)
    x3d = doc.get_element_by_id("step2vrml-player")
    timer = x3d.get("data-timer")
    assert re.search(rf"<TimeSensor DEF='{timer}'", text)
    assert float(x3d.get("data-duration")) > 0 and x3d.get("data-joints")
    for control in ("play", "restart", "loop", "speed", "no-webgl"):
        assert doc.get_element_by_id(control) is not None
    speed = doc.get_element_by_id("speed")
    assert (speed.get("min"), speed.get("max")) == ("0.25", "2")
    views = [b.get("data-viewpoint") for b in doc.find_class("viewpoint")]
    # the avatar's five, and first the world-fixed view of the walk's whole path (emit/world.py)
    assert len(views) == 6 and views[0] == "step2vrml_Path_view"
    assert all(f"<Viewpoint DEF='{v}'" in text for v in views)
    assert [a.text for a in doc.get_element_by_id("avatars").iter("a")] == ["second"]
    assert len(doc.find_class("highlight")) == 1 and doc.find_class("linenos")
    assert {a.get("href").rsplit(".", 1)[1] for a in doc.iter("a") if a.get("download") is not None} \
        == {"wrl", "x3d", "x3dv", "glb", "bvh"}
    assert "kbit/s" in text and "assumption" in text.lower()
    assert 'id="avatars"' not in (site / "entries" / "nod" / "default.html").read_text("utf-8")


def test_downloads_are_the_compiled_files(built):
    _, site, _ = built
    folder = site / "entries" / "walk"
    assert (folder / "walk-default.wrl").read_text("utf-8").startswith("#VRML V2.0 utf8")
    assert (folder / "walk-second.x3dv").read_text("utf-8").startswith("#X3D")
    etree.parse(str(folder / "walk-default.x3d"))
    assert (folder / "walk-default.glb").read_bytes()[:4] == b"glTF"
    assert (folder / "walk-default.bvh").read_text("utf-8").startswith("HIERARCHY\n")


def test_plot_is_svg_with_one_line_per_driven_joint(built):
    _, site, _ = built
    svg = etree.parse(str(site / "entries" / "walk" / "angles-default.svg")).getroot()
    lines = svg.findall("{http://www.w3.org/2000/svg}polyline")
    titles = sorted(line.findtext("{http://www.w3.org/2000/svg}title") for line in lines)
    # the solved walk drives more than plots.MAX_LINES joints: the ten that move most, the legs' among them
    assert len(titles) == 10 == len(set(titles))
    assert {"l_hip", "r_hip", "l_knee", "r_knee", "l_elbow", "r_elbow"} <= set(titles)


def test_rebuild_without_changes_rewrites_nothing(built, tmp_path):
    src, site, _ = built
    before = {p: p.stat().st_mtime_ns for p in site.rglob("*") if p.is_file()}
    report = build_site(src, site, thumbnails_on=False, progress=False)
    assert report.written == [] and report.built == [] and set(report.skipped) == {"nod", "walk", "broken"}
    assert set(report.failed) == {"broken"}  # still reported, though not recompiled
    assert {p: p.stat().st_mtime_ns for p in site.rglob("*") if p.is_file()} == before


def test_changing_one_script_rebuilds_that_entry_only(tmp_path):
    src, site = write_gallery(tmp_path / "src", GOOD), tmp_path / "site"
    build_site(src, site, thumbnails_on=False, progress=False)
    walk_mtime = (site / "entries" / "walk" / "default.html").stat().st_mtime_ns
    script = src / "nod.step"
    script.write_text(script.read_text("utf-8").replace("nod(", "nod(", 1) + "\n% edited\n", "utf-8")
    report = build_site(src, site, thumbnails_on=False, progress=False)
    assert report.built == ["nod"] and report.skipped == ["walk"]
    assert (site / "entries" / "walk" / "default.html").stat().st_mtime_ns == walk_mtime
    assert "% edited" in (site / "entries" / "nod" / "default.html").read_text("utf-8")


_UNCHANGED_REBUILD = r"""
import sys
from pathlib import Path
from step2vrml.gallery.build import build_site
report = build_site(Path(sys.argv[1]), Path(sys.argv[2]), thumbnails_on=False, progress=False)
assert report.built == [] and report.written == [], report
heavy = ("numpy", "jinja2", "pygments", "lark", "step2vrml.emit", "step2vrml.gallery.compiler",
         "step2vrml.avatar.loader", "tqdm")
print(" ".join(sorted(m for m in sys.modules if m.split(".")[0] in heavy or m in heavy)))
"""


def test_unchanged_rebuild_imports_no_compiler_and_renders_nothing(built):
    """What keeps a rebuild without changes well under a second: no compiler, emitter, numpy, jinja2."""
    src, site, _ = built
    run = subprocess.run([sys.executable, "-c", _UNCHANGED_REBUILD, str(src), str(site)],
                         capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == ""


def test_a_deleted_or_edited_index_is_rendered_again(built):
    _, site, _ = built
    index = site / "index.html"
    good = index.read_bytes()
    for damage in (lambda: index.unlink(), lambda: index.write_bytes(b"<p>edited by hand</p>")):
        damage()
        report = build_site(*built[:2], thumbnails_on=False, progress=False)
        assert report.written == ["index.html"] and report.built == []
        assert index.read_bytes() == good


def test_an_edited_compiler_changes_the_build_key(tmp_path, monkeypatch):
    """The code stamp: any edit of step2vrml's Python source rebuilds every entry."""
    import shutil

    from step2vrml.gallery import rebuild

    package = tmp_path / "step2vrml"
    shutil.copytree(rebuild.PACKAGE_DIR, package, ignore=shutil.ignore_patterns("__pycache__", "_data"))
    monkeypatch.setattr(rebuild, "PACKAGE_DIR", package)
    before = rebuild.build_key("x3dom/x3dom.js", False)
    assert rebuild.build_key("x3dom/x3dom.js", False) == before
    reduce = package / "motion" / "reduce.py"
    reduce.write_text(reduce.read_text("utf-8") + "\n# edited\n", "utf-8")
    assert rebuild.build_key("x3dom/x3dom.js", False) != before


def test_state_file_records_each_entry(built):
    _, site, _ = built
    import json

    state = json.loads((site / STATE_FILE).read_text("utf-8"))["entries"]
    assert set(state) == {"nod", "walk", "broken"}
    assert state["walk"]["avatars"] == ["default", "second"] and not state["broken"]["ok"]


def test_shipped_manifest_builds_every_entry(tmp_path):
    report = build_site(GALLERY, tmp_path, manifests=[GALLERY / "manifest.toml"], thumbnails_on=False,
                        progress=False)
    assert report.failed == {}
    assert len(report.built) == len(load_manifest(GALLERY / "manifest.toml"))


# ---------------------------------------------------------------- figures and command

def test_size_figures_and_bitrate_svg():
    fig = SizeFigures(duration=4.0, bytes=40_000, gzip_bytes=5_000)
    assert fig.kbps == pytest.approx(10.0)
    assert fig.video_bytes()["sign video, 480p H.264 (assumed)"] == 250_000
    svg = etree.fromstring(bitrate_figure(fig, ".wrl").encode())
    assert len(svg.findall("{http://www.w3.org/2000/svg}rect")) == 4


def test_angle_plot_of_a_still_clip():
    from step2vrml.motion.tracks import Animation

    svg = etree.fromstring(angle_plot(Animation(duration=1.0, tracks={}), "still").encode())
    assert "no joint rotates" in "".join(svg.itertext())


@pytest.mark.parametrize("extra, status, needle", [
    ([], 1, "broken.step:2:"),
    (["--x3dom", "/nonexistent"], 2, "no x3dom.js or x3dom.css"),
])
def test_command_line(tmp_path, extra, status, needle):
    src = write_gallery(tmp_path / "src")
    proc = subprocess.run([sys.executable, "-m", "step2vrml", "gallery", str(src), "-o", str(tmp_path / "site"),
                           "--no-thumbnails", "-q", *extra], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == status, proc.stderr
    assert needle in proc.stderr and "Traceback" not in proc.stderr


def test_x3dom_url_is_linked_not_copied(tmp_path):
    src, site = write_gallery(tmp_path / "src", GOOD), tmp_path / "site"
    build_site(src, site, x3dom="https://example.org/x3dom/1.8.3/", thumbnails_on=False, progress=False)
    text = (site / "entries" / "nod" / "default.html").read_text("utf-8")
    assert 'src="https://example.org/x3dom/1.8.3/x3dom.js"' in text and not (site / "x3dom").exists()
