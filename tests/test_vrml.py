"""VRML97 / ClassicVRML reader and writer, PROTO expansion and Inline resolution, on the corpus and small cases."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import CORPUS, CORPUS_FILES, ROOT
from step2vrml.avatar.inline import load_inlined, resolve_inlines
from step2vrml.avatar.protos import expand_protos
from step2vrml.avatar.scene import (
    IS, ExternProto, Import, Node, NodeList, Proto, Route, Scene, Use, Values,
)
from step2vrml.avatar import vrml_reader
from step2vrml.avatar.vrml_reader import load_vrml, parse_vrml, read_text
from step2vrml.avatar.vrml_writer import format_scalar, format_values, write_node, write_vrml
from step2vrml.diagnostics import StepError, format_diagnostic

VRML_CORPUS = [p for p in CORPUS_FILES if p.suffix in (".wrl", ".x3dv")]
CASES = ROOT / "tests" / "cases" / "vrml"
CASE_FILES = sorted(p for p in CASES.rglob("*") if p.suffix in (".wrl", ".x3dv"))
NANCY = CORPUS / "nancy" / "nancy.wrl"
HANIM_TYPES = {"Humanoid", "Joint", "Segment", "Site", "Displacer"}


def _id(path: Path) -> str:
    return path.name


def parse(body: str, header: str = "#VRML V2.0 utf8") -> Scene:
    return parse_vrml(f"{header}\n{body}\n", "case.wrl")


def error_of(text: str, filename: str = "case.wrl") -> StepError:
    with pytest.raises(StepError) as info:
        parse_vrml(text, filename)
    return info.value


# ------------------------------------------------------------------ corpus

def test_the_corpus_has_vrml_and_classic_files(corpus):
    assert {p.suffix for p in VRML_CORPUS} == {".wrl", ".x3dv"}


@pytest.mark.parametrize("path", VRML_CORPUS, ids=_id)
def test_corpus_file_parses_with_one_humanoid_and_spans(path):
    scene = load_vrml(path)
    assert scene.encoding == ("vrml97" if path.suffix == ".wrl" else "x3dv")
    nodes = list(scene.nodes())
    assert len(nodes) > 50
    assert all(n.span is not None and n.span.file == str(path) and n.span.line >= 1 for n in nodes)
    humanoids = [n for n in nodes if n.type in ("Humanoid", "HAnimHumanoid")]
    assert len(humanoids) == 1
    assert isinstance(humanoids[0].get("name"), Values)


@pytest.mark.parametrize("path", VRML_CORPUS + CASE_FILES, ids=_id)
def test_parse_write_parse_gives_an_equal_tree(path):
    scene = load_vrml(path)
    text = write_vrml(scene)
    again = parse_vrml(text, "round-trip" + path.suffix)
    assert again == scene
    assert write_vrml(again) == text  # and the writer is deterministic


def test_tree_equality_sees_a_changed_value():
    scene, other = load_vrml(NANCY), load_vrml(NANCY)
    joint = other.defs()["hanim_l_elbow"]
    joint.fields["center"] = Values([9, 9, 9])
    assert scene != other


def test_classic_vrml_header_statements():
    scene = load_vrml(CORPUS / "hier2x3d" / "Humanoid2NoSegSite.x3dv")
    assert (scene.header, scene.version, scene.profile) == ("#X3D V4.0 utf8", "4.0", "Immersive")
    assert scene.components == [("HAnim", 1)]
    assert ("creator", "John Carlson") in scene.meta


def test_nancy_header_and_protos():
    scene = load_vrml(NANCY)
    assert (scene.header, scene.version, scene.profile) == ("#VRML V2.0 utf8", None, None)
    protos = scene.protos()
    assert {"Joint", "Segment", "Humanoid"} <= set(protos)
    children = next(d for d in protos["Joint"].interface if d.name == "children")
    assert (children.access, children.type, children.default) == ("exposedField", "MFNode", NodeList([]))
    assert protos["Joint"].body[0].fields["rotation"] == IS("rotation")


# ------------------------------------------------------------------ field forms

FIELD_FORMS = [
    ("translation 1 2 3", "translation", Values([1, 2, 3])),
    ("scale 1.5 -2e-3 +.5", "scale", Values([1.5, -0.002, 0.5])),
    ("on TRUE", "on", Values([True])),
    ("on FALSE", "on", Values([False])),
    ("whichChoice 0x1F", "whichChoice", Values([31])),
    ("image 2 1 3 0xFF0000 0X00ff00", "image", Values([2, 1, 3, 0xFF0000, 0x00FF00])),
    ('title "a \\"b\\" \\\\ c"', "title", Values(['a "b" \\ c'])),
    ('info [ "x", "y#not a comment" ]', "info", Values(["x", "y#not a comment"], True)),
    ('title "two\nlines"', "title", Values(["two\nlines"])),
    ("key [ ]", "key", Values([], True)),
    ("point [ 0 0 0, 1 1 1, ]", "point", Values([0, 0, 0, 1, 1, 1], True)),
    ("point [ 0 0 0 # a comment\n 1 1 1 ]", "point", Values([0, 0, 0, 1, 1, 1], True)),
    ('mixed 1 "two" TRUE', "mixed", Values([1, "two", True])),
    ("geometry NULL", "geometry", None),
    ("geometry Box { size 1 1 1 }", "geometry", Node("Box", {"size": Values([1, 1, 1])})),
    ("children Box { }", "children", NodeList([Node("Box")], bracketed=False)),
    ("children [ ]", "children", NodeList([], bracketed=True)),
    ("level [ Box { } Sphere { } ]", "level", NodeList([Node("Box"), Node("Sphere")])),
    ("x,1,y,2", "y", Values([2])),
]


@pytest.mark.parametrize("body, name, expected", FIELD_FORMS, ids=[f[0] for f in FIELD_FORMS])
def test_field_value_forms(body, name, expected):
    node = parse(f"Thing {{ {body} }}").statements[0]
    assert node.fields[name] == expected


def test_ints_stay_ints_and_floats_floats():
    values = parse("Thing { v 1 -2 3.0 4e1 0x10 }").statements[0].fields["v"].items
    assert [type(v) for v in values] == [int, int, float, float, int]


def test_def_use_links_to_the_defd_node():
    scene = parse("DEF A Group { }\nDEF A Transform { }\nGroup { children [ USE A ] }")
    use = scene.statements[2].fields["children"].nodes[0]
    assert isinstance(use, Use) and use.node is scene.statements[1]  # the most recent DEF


@pytest.fixture(scope="module")
def every_form() -> Scene:
    return load_vrml(CASES / "every_form.wrl")


def test_proto_externproto_and_is(every_form):
    protos = every_form.protos()
    knob, blink = protos["Knob"], protos["Blink"]
    assert isinstance(knob, Proto) and isinstance(blink, ExternProto)
    assert [(d.access, d.type, d.name) for d in knob.interface] == [
        ("exposedField", "SFVec3f", "where"), ("field", "SFNode", "look"),
        ("eventIn", "SFFloat", "set_turn"), ("eventOut", "SFTime", "touched")]
    assert knob.interface[0].default == Values([0, 0, 0]) and knob.interface[1].default is None
    assert knob.body == [Node("Transform", {"translation": IS("where")})]
    assert blink.urls == ["blink.wrl#Blink", "http://example.com/blink.wrl#Blink"]
    assert blink.interface[1].default is None


def test_route_and_proto_inside_a_node_body(every_form):
    root = every_form.defs()["Root"]
    assert [type(st) for st in root.inner] == [Proto, Route]
    assert root.inner[1] == Route("Touch", "hitPoint_changed", "Root", "set_translation")
    assert (root.inner[1].span.line, root.inner[1].span.column) == (50, 3)


def test_script_interface(every_form):
    script = every_form.defs()["Logic"]
    assert [(d.access, d.name) for d in script.interface] == [
        ("eventIn", "set_fraction"), ("eventOut", "value_changed"),
        ("field", "target"), ("field", "weights")]
    target = script.interface[2].default
    assert isinstance(target, Use) and target.node is every_form.defs()["Root"]
    assert script.fields["url"].items[0].startswith("javascript:")


def test_lod_levels_unknown_nodes_and_unbracketed_choice(every_form):
    nodes = {n.type: n for n in every_form.nodes()}
    level = nodes["LOD"].fields["level"]
    assert [type(n) for n in level.nodes] == [Node, Use]
    unknown = nodes["FancyUnknownNode"]
    assert unknown.fields == {"someField": Values([1, 2, 3]), "otherField": Values(["x"], True),
                              "child": Node("Box")}
    assert nodes["Switch"].fields["choice"] == NodeList(
        [Node("Shape", {"geometry": Node("Sphere", {"radius": Values([2])})})], bracketed=False)


def test_classic_vrml_statements_are_kept():
    scene = load_vrml(CASES / "classic.x3dv")
    assert (scene.header, scene.version) == ("#X3D V4.0 utf8", "4.0")  # trailing text dropped
    assert scene.components == [("HAnim", 1), ("Scripting", 1)]
    assert scene.meta == [("title", "classic.x3dv"), ("creator", 'a "test"')]
    imports = [st for st in scene.statements if isinstance(st, Import)]
    assert [(i.keyword, i.text) for i in imports] == [
        ("UNIT", "length centimeters 0.01"), ("IMPORT", "Anchor.Thing AS LocalThing"),
        ("EXPORT", "hanim_root AS Root")]
    bone = scene.protos()["Bone"]
    assert [d.access for d in bone.interface] == [
        "inputOutput", "inputOutput", "initializeOnly", "inputOnly", "outputOnly"]


# ------------------------------------------------------------------ writer

SCALARS = [
    (0.5, "0.5"), (1.0, "1"), (-0.0, "0"), (3, "3"), (1e-7, "1e-7"), (2.5e20, "2.5e20"),
    (0.1 + 0.2, "0.30000000000000004"), (True, "TRUE"), (False, "FALSE"),
    ('a"b\\c', '"a\\"b\\\\c"'), (np.float32(0.5), "0.5"), (np.int64(-4), "-4"),
    (np.bool_(True), "TRUE"),
]


@pytest.mark.parametrize("value, text", SCALARS, ids=[t for _, t in SCALARS])
def test_scalar_formatting(value, text):
    assert format_scalar(value) == text


@pytest.mark.parametrize("value", [float("nan"), float("inf"), object()])
def test_unwritable_scalars_are_refused(value):
    with pytest.raises((ValueError, TypeError)):
        format_scalar(value)


def test_format_values_short_long_and_index_lists():
    assert format_values(Values([0, 1, 0])) == "0 1 0"
    assert format_values(Values([0.25], bracketed=True)) == "[ 0.25 ]"
    assert format_values(Values([], bracketed=True)) == "[]"
    long = format_values(Values([0.125] * 30, bracketed=True), indent=1).split("\n")
    assert long[0] == "[" and long[-1] == "  ]" and long[1] == "    " + " ".join(["0.125"] * 12)
    image = format_values(Values([8, 4, 1] + [255] * 32), indent=2).split("\n")
    assert image == ["8 4 1 " + " ".join(["255"] * 9), "      " + " ".join(["255"] * 12),
                     "      " + " ".join(["255"] * 11)]
    faces = format_values(Values([0, 1, 2, -1] * 40, bracketed=True)).split("\n")[1:-1]
    assert all(row.strip().endswith("-1") and len(row) <= 82 for row in faces)


def test_write_node_indents_two_spaces_per_level():
    node = Node("Transform", {"translation": Values([0, 1, 0]), "children": NodeList([Node("Group")])},
                def_name="hanim_l_knee")
    assert write_node(node, indent=1) == (
        "  DEF hanim_l_knee Transform {\n    translation 0 1 0\n    children [\n"
        "      Group { }\n    ]\n  }")


def test_write_as_the_other_encoding():
    classic = load_vrml(CASES / "classic.x3dv")
    as_vrml = write_vrml(classic, encoding="vrml97")
    assert as_vrml.startswith("#VRML V2.0 utf8\n") and "inputOutput" not in as_vrml
    reread = parse_vrml(as_vrml, "as.wrl")
    assert reread.protos()["Bone"].interface[0].access == "exposedField"
    nancy = load_vrml(NANCY)
    as_classic = parse_vrml(write_vrml(nancy, encoding="x3dv"), "as.x3dv")
    assert as_classic.encoding == "x3dv" and as_classic.profile == "Immersive"
    assert as_classic.statements == nancy.statements


# ------------------------------------------------------------------ PROTO expansion

def test_expand_protos_on_nancy():
    scene = load_vrml(NANCY)
    flat = expand_protos(scene)
    assert not {n.type for n in flat.nodes()} & HANIM_TYPES
    assert not any(isinstance(st, Proto) for st in flat.statements)
    before = {k: v.type for k, v in scene.defs().items() if k.startswith("hanim_")}
    after = {k: v.type for k, v in flat.defs().items() if k.startswith("hanim_")}
    assert before.keys() == after.keys() and len(after) == 33
    assert after["hanim_l_elbow"] == "Transform" and after["hanim_l_forearm"] == "Group"
    assert flat.routes() == scene.routes()  # Joint fields map 1:1 onto the Transform's
    assert after["hanim_l_elbow"] and scene.defs()["hanim_l_elbow"].type == "Joint"  # input untouched
    assert parse_vrml(write_vrml(flat), "flat.wrl") == flat


@pytest.mark.parametrize("path", VRML_CORPUS + CASE_FILES, ids=_id)
def test_expanded_files_have_no_proto_instances_and_round_trip(path):
    scene = load_vrml(path)
    declared = {name for name, p in scene.protos().items() if isinstance(p, Proto)}
    try:
        flat = expand_protos(scene)
    except StepError as err:  # only the two self-instantiating cases may refuse
        assert "instantiates itself" in err.diagnostics[0].message
        return
    assert not declared & {n.type for n in flat.nodes()}
    assert parse_vrml(write_vrml(flat), "flat" + path.suffix) == flat


def test_expanded_instance_takes_values_and_defaults(every_form):
    flat = expand_protos(every_form)
    k2 = flat.defs()["K2"]
    assert k2 == Node("Transform", {"translation": Values([0, 0, 0])}, def_name="K2")
    assert flat.protos() == {"Blink": every_form.protos()["Blink"]}  # EXTERNPROTO kept


def test_routes_are_reaimed_at_inner_fields():
    flat = expand_protos(load_vrml(CASES / "proto_routes.wrl"))
    routes = [(r.from_node, r.from_field, r.to_node, r.to_field) for r in flat.routes()]
    assert routes[:5] == [
        ("Mover", "value_changed", "Lamp", "set_translation"),
        ("Switcher", "toggle_changed", "Lamp_Clock", "enabled"),
        ("Lamp_Clock", "fraction_changed", "Mover", "set_fraction"),
        ("Lamp_Clock", "cycleInterval_changed", "Other_Clock", "set_cycleInterval"),
        ("Mover", "value_changed", "Blinker1_Frame", "set_translation"),
    ]
    assert ("Lamp_Clock", "fraction_changed", "Lamp_Fade", "set_fraction") in routes
    hidden = flat.statements[-5]
    assert hidden.type == "Switch" and hidden.fields["whichChoice"] == Values([-1])
    assert len(hidden.fields["choice"].nodes) == 8  # Clock and Fade of each of the 4 instances
    defs = flat.defs()
    assert all(r[0] in defs and r[2] in defs for r in routes)
    bulb_user = flat.statements[-6]
    assert bulb_user.fields["children"].nodes[0].node is defs["Bulb"]


def test_body_routes_to_the_first_node_and_to_nested_instances():
    flat = expand_protos(load_vrml(CASES / "proto_body_routes.wrl"))
    assert [(r.from_node, r.from_field, r.to_node, r.to_field) for r in flat.routes()] == [
        ("Lamp", "translation_changed", "Lamp", "set_translation"),
        ("Lamp_P", "value_changed", "Lamp", "set_translation"),
        ("Twins_X_P", "value_changed", "Twins_X", "set_translation"),
        ("Twins_Q", "value_changed", "Twins_X", "set_translation"),
    ]


@pytest.mark.parametrize("case, chain, line", [
    ("proto_self.wrl", "Ouroboros -> Ouroboros", 3),
    ("proto_indirect.wrl", "Ping -> Pong -> Ping", 3),
])
def test_a_proto_instantiating_itself_is_an_error(case, chain, line):
    with pytest.raises(StepError) as info:
        expand_protos(load_vrml(CASES / case))
    diag = info.value.diagnostics[0]
    assert chain in diag.message and "declared at line 2" in diag.message
    assert diag.span.line == line and diag.span.file.endswith(case)


def test_unknown_proto_field_is_an_error_with_a_suggestion():
    scene = parse("PROTO Knob [ exposedField SFVec3f where 0 0 0 ] { Transform { translation IS where } }\n"
                  "Knob { wher 1 2 3 }")
    with pytest.raises(StepError, match="no field 'wher'; did you mean 'where'"):
        expand_protos(scene)


def test_undefined_node_types_are_left_alone():
    scene = parse("Gadget { children [ Box { } ] }")
    assert expand_protos(scene) == scene


# ------------------------------------------------------------------ Inline

def test_inline_resolution_renames_colliding_defs_and_nests():
    scene = load_inlined(CASES / "inline_main.wrl")
    assert not [n for n in scene.nodes() if n.type == "Inline"]
    defs = scene.defs()
    assert {"Skin", "l_thigh_Skin", "Thigh", "Knee", "Pulse"} <= set(defs)
    assert defs["Skin"].fields["diffuseColor"] == Values([1, 0.8, 0.6])
    group = defs["hanim_l_thigh"].fields["children"].nodes[0]
    assert group.type == "Group" and [type(st) for st in group.inner] == [Proto, Route]
    users = [n for n in scene.nodes() if n.type == "Appearance"]
    assert [u.fields["material"].node for u in users] == [defs["l_thigh_Skin"], defs["Skin"]]
    flat = expand_protos(scene)
    assert "Dot" not in {n.type for n in flat.nodes()}
    assert Node("Sphere", {"radius": Values([0.02])}) in list(flat.nodes())


def test_inline_is_kept_unless_asked():
    scene = load_vrml(CASES / "inline_main.wrl")
    assert [n.type for n in scene.nodes()].count("Inline") == 1
    assert resolve_inlines(scene, CASES) == load_inlined(CASES / "inline_main.wrl")


def test_the_files_own_warnings_come_once_after_inlining(tmp_path):
    """The reader's warnings about the file itself, then the Inlines' (they were listed twice)."""
    (tmp_path / "part.wrl").write_text("#VRML V2.0 utf8\nShape { geometry Sphere { } }\n")
    (tmp_path / "main.wrl").write_text('#VRML V2.0 utf8\nShape { geometry Box { size 1 1 1 size 2 2 2 } }\n'
                                       'Inline { url "part.wrl" }\nInline { url "gone.wrl" }\n')
    messages = [w.message for w in load_inlined(tmp_path / "main.wrl").warnings]
    assert len(messages) == 2 and "given twice" in messages[0] and "gone.wrl" in messages[1], messages


def test_inline_import_export_become_def_names():
    scene = load_inlined(CASES / "classic.x3dv")
    assert [st.keyword for st in scene.statements if isinstance(st, Import)] == ["UNIT", "EXPORT"]
    assert scene.routes()[-1] == Route("Thing", "children_changed", "hanim_root", "set_children")


def test_inline_cycle_is_an_error_at_the_inline():
    with pytest.raises(StepError) as info:
        load_inlined(CASES / "cycle_a.wrl")
    diag = info.value.diagnostics[0]
    assert "Inline cycle: cycle_a.wrl -> cycle_b.wrl -> cycle_a.wrl" in diag.message and diag.span.line == 2
    assert Path(diag.span.file).name == "cycle_b.wrl"  # the cycle closes at cycle_b's Inline


def test_missing_inline_is_a_located_warning():
    scene = load_inlined(CASES / "inline_missing.wrl")  # X3D browsers skip it and go on
    (note,) = scene.warnings
    assert note.severity == "warning" and note.span.line == 4 and Path(note.span.file).name == "inline_missing.wrl"
    assert "'no_such_file.wrl' (no such file)" in note.message and "remote, not fetched" in note.message
    assert [n.type for n in scene.nodes()] == ["Group", "Group"]


def test_error_inside_an_inlined_file_says_who_inlined_it(tmp_path):
    (tmp_path / "part.wrl").write_text("#VRML V2.0 utf8\nShape { geometry Box { size 1 } \n")
    (tmp_path / "main.wrl").write_text('#VRML V2.0 utf8\nInline { url "part.wrl" }\n')
    with pytest.raises(StepError) as info:
        load_inlined(tmp_path / "main.wrl")
    diag = info.value.diagnostics[0]
    assert diag.span.file == str(tmp_path / "part.wrl") and "truncated" in diag.message
    assert diag.hint == f"read because of the Inline (inlined at {tmp_path / 'main.wrl'}:2:1)"


# ------------------------------------------------------------------ bad input

MALFORMED = [
    ("truncated", b"#VRML V2.0 utf8\nTransform {\n  children [\n    Shape {\n",
     "unexpected end of file (is it truncated?)", 4),
    ("bad field value", b"#VRML V2.0 utf8\nTransform {\n  translation 0 0 ]\n}\n",
     "unexpected ']'; expected a field name or '}' to close the Transform opened at 2:1", 3),
    ("value missing", b"#VRML V2.0 utf8\nTransform { translation }\n", "expected a field value", 2),
    ("unknown USE", b"#VRML V2.0 utf8\nDEF Foot Group {}\nGroup { children USE Fot }\n",
     "unknown node name 'Fot'; did you mean 'Foot'?", 3),
    ("USE before DEF", b"#VRML V2.0 utf8\nGroup { children USE A }\nDEF A Group {}\n",
     "comes before its DEF (line 3)", 2),
    ("USE cycle", b"#VRML V2.0 utf8\nDEF A Group { children USE A }\n", "cycle", 2),
    ("0-byte file", b"", "empty", 1),
    ("binary file", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary file", 3),
    ("bad utf-8", b'#VRML V2.0 utf8\nWorldInfo { title "\xff" }\n', "not valid UTF-8", 2),
    ("damaged gzip", b"\x1f\x8b\x08\x00not really", "damaged gzip", 1),
    ("no header", b"Group { }\n", "missing header", 1),
    ("VRML 1.0", b"#VRML V1.0 ascii\nSeparator { }\n", "VRML V1.0 is not supported", 1),
    ("XML", b"<?xml version='1.0'?>\n<X3D/>\n", "XML file", 1),
    ("unterminated string", b'#VRML V2.0 utf8\nWorldInfo { title "abc }\n', "unterminated string", 2),
    ("mixed list", b"#VRML V2.0 utf8\nGroup { children [ Box { } 1 ] }\n", "mixes nodes and values", 2),
    ("huge number", b"#VRML V2.0 utf8\nTransform { scale 1e999 1 1 }\n", "out of range", 2),
    ("310-digit integer", b"#VRML V2.0 utf8\nTransform {\n scale " + b"1" * 310 + b" 1 1 }\n",
     "out of range", 3),
    ("IS outside a PROTO", b"#VRML V2.0 utf8\nTransform { scale IS s }\n", "outside a PROTO", 2),
    ("bad COMPONENT", b"#X3D V4.0 utf8\nPROFILE Full\nCOMPONENT HAnim\n", "name:level", 3),
    ("unclosed interface", b"#VRML V2.0 utf8\nPROTO A [ field SFFloat x 1\n{ Group { } }\n",
     "']' to close the interface of PROTO 'A' opened at 2:9", 3),
    ("ROUTE without TO", b"#VRML V2.0 utf8\nROUTE A.b C.d\n", "unexpected name 'C'; expected 'TO'", 2),
]


@pytest.mark.parametrize("data, words, line", [m[1:] for m in MALFORMED], ids=[m[0] for m in MALFORMED])
def test_malformed_file_is_a_step_error_with_a_span(tmp_path, data, words, line):
    path = tmp_path / "bad.wrl"
    path.write_bytes(data)
    with pytest.raises(StepError) as info:
        load_vrml(path)
    diag = info.value.diagnostics[0]
    assert words in diag.message
    assert diag.span is not None and diag.span.file == str(path) and diag.span.line == line
    assert format_diagnostic(diag).startswith(f"{path}:{line}:")


def test_a_long_number_run_reads_in_slices_like_a_short_one():
    values = [i * 0.25 - 7 for i in range(60_000)] + [12, -3]
    text = " ".join(map(repr, values[:-2])) + ",\n12 -3"
    assert len(text) > 4 * (1 << 16)  # several slices, cut at separators
    assert vrml_reader.numbers(text) == values
    big = "0 " * 40_000 + "1" * 310
    with pytest.raises(ValueError, match="out of range"):
        vrml_reader.numbers(big)


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(StepError, match="no_such.wrl': no such file"):
        load_vrml(tmp_path / "no_such.wrl")


def test_gzipped_file_reads_like_the_plain_one(tmp_path):
    packed = tmp_path / "nancy.wrl.gz"
    packed.write_bytes(gzip.compress(NANCY.read_bytes()))
    assert load_vrml(packed) == load_vrml(NANCY)


def test_syntax_error_quotes_the_line_with_a_caret():
    err = error_of("#VRML V2.0 utf8\nShape {\n  geometry Box { size 1 1 1 ]\n}\n", "caret.wrl")
    assert format_diagnostic(err.diagnostics[0]).split("\n")[1:] == [
        "      geometry Box { size 1 1 1 ]", "                                ^"]
    assert "close the Box opened at 3:12" in err.diagnostics[0].message


CORPUS_TEXTS = [read_text(p) for p in VRML_CORPUS]
PIECES = ["{", "}", "[", "]", '"', "#", ",", ".", "\\", " ", "\n", "0", "-", "1e999", "0x",
          "TRUE", "DEF", "USE", "IS", "NULL", "PROTO", "ROUTE", "\x00", "é", "Joint"]


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_corpus_text_raises_only_step_errors(data):
    text = data.draw(st.sampled_from(CORPUS_TEXTS))
    edits = data.draw(st.lists(st.tuples(
        st.sampled_from(["delete", "insert", "replace"]),
        st.integers(0, len(text) - 1),
        st.one_of(st.sampled_from(PIECES), st.text(max_size=3))), min_size=1, max_size=4))
    for kind, at, piece in edits:
        at = min(at, len(text))
        cut = at + (0 if kind == "insert" else 1 + len(piece) % 3)
        text = text[:at] + ("" if kind == "delete" else piece) + text[cut:]
    try:
        scene = parse_vrml(text, "mutated.wrl")
        assert parse_vrml(write_vrml(scene), "rewritten.wrl") == scene
        expand_protos(scene)
    except StepError as err:
        assert err.diagnostics and err.diagnostics[0].span is not None
        format_diagnostic(err.diagnostics[0])


def test_long_lists_are_formatted_once_and_by_type():
    from step2vrml.avatar import vrml_writer as W
    from step2vrml.avatar.scene import Values

    floats = Values([0.5 * i for i in range(40)], True)
    first = W.format_values(floats, 2)
    assert W.format_values(Values(list(floats.items), True), 2) is first  # the remembered text
    # equal as keys, written differently: never one entry
    assert W.format_values(Values([True] * 20, True), 0) != W.format_values(Values([1] * 20, True), 0)
    assert W.format_values(Values([1e15] * 20, True), 0) != W.format_values(Values([10**15] * 20, True), 0)
