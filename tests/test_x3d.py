"""X3D XML reader and writer, value codecs and field tables: corpus parses, round trips, XSD validity, errors."""

from __future__ import annotations

import gzip
import re
from functools import lru_cache
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lxml import etree

from conftest import CORPUS_FILES, SCHEMAS
from step2vrml.avatar import fieldtypes as ft
from step2vrml.avatar.scene import IS, FieldDecl, Import, Node, NodeList, Proto, Route, Scene, Use, Values
from step2vrml.avatar.x3d_reader import load_x3d, parse_mfstring, parse_value, parse_x3d
from step2vrml.avatar.x3d_writer import format_number, format_value, serialize, write_x3d, write_x3d_node
from step2vrml.diagnostics import StepError, format_diagnostic

CASES = Path(__file__).parent / "cases" / "x3d"
X3D_FILES = [p for p in CORPUS_FILES if p.suffix == ".x3d"]
VRML_FILES = [p for p in CORPUS_FILES if p.suffix in (".wrl", ".x3dv")]


@pytest.fixture(scope="session")
def schema() -> etree.XMLSchema:
    xsd = SCHEMAS / "x3d-4.0.xsd"
    if not xsd.is_file():
        pytest.fail(f"the X3D schema is missing: expected {xsd}")
    return etree.XMLSchema(etree.parse(str(xsd)))


@lru_cache(maxsize=None)
def corpus_scene(path: Path) -> Scene:
    return load_x3d(path)


def assert_valid(schema: etree.XMLSchema, text: str) -> None:
    doc = etree.fromstring(text.encode("utf-8"))
    if not schema.validate(doc):
        errors = "\n".join(f"line {e.line}: {e.message}" for e in list(schema.error_log)[:10])
        pytest.fail(f"X3D output does not validate:\n{errors}")


def test_corpus_has_x3d_files():
    assert {p.name for p in X3D_FILES} >= {"Humanoid1.x3d", "Humanoid4.x3d", "HAnimModelHandLeft.x3d"}


# ------------------------------------------------------------------ reading the corpus


@pytest.mark.parametrize("path", X3D_FILES, ids=lambda p: p.name)
def test_corpus_file_parses(path: Path):
    scene = corpus_scene(path)
    assert scene.encoding == "x3d"
    assert scene.version == "4.0" and scene.profile == "Immersive"
    assert ("HAnim", 1) in scene.components
    assert scene.meta and all(isinstance(k, str) for k, _ in scene.meta)
    humanoids = [n for n in scene.nodes() if n.type == "HAnimHumanoid"]
    assert len(humanoids) == 1
    # every USE is linked to its DEF'd node, and every node knows its line
    for node in scene.nodes():
        assert node.span is not None and node.span.line >= 1
        for child in node.child_nodes():
            if isinstance(child, Use):
                assert child.node is not None and child.node.def_name == child.name


def test_reader_details_on_humanoid1():
    scene = corpus_scene(next(p for p in X3D_FILES if p.name == "Humanoid1.x3d"))
    humanoid = next(n for n in scene.nodes() if n.type == "HAnimHumanoid")
    assert humanoid.def_name == "hanim_HAnim"
    assert humanoid.fields["info"] == Values(["humanoidVersion=2.0"], bracketed=True)
    assert humanoid.fields["version"] == Values(["2.0"])
    skeleton = humanoid.fields["skeleton"]
    assert isinstance(skeleton, NodeList) and skeleton.nodes[0].fields["name"] == Values(["humanoid_root"])
    root = skeleton.nodes[0]
    assert root.container_field == "skeleton"
    assert root.fields["center"] == Values([0.0, 0.824, 0.0277])
    joints = humanoid.fields["joints"].nodes
    assert len(joints) == 18 and all(isinstance(j, Use) for j in joints)
    assert joints[0].node is root
    # SFNode fields hold one node; Shape's geometry is a Node, not a list
    shape = next(n for n in scene.nodes() if n.type == "Shape" and "geometry" in n.fields)
    assert isinstance(shape.fields["geometry"], (Node, Use))
    nav = next(n for n in scene.nodes() if n.type == "NavigationInfo")
    assert nav.fields["type"] == Values(["EXAMINE", "ANY"], bracketed=True)
    assert nav.fields["speed"] == Values([1.5])


def test_metadata_goes_to_metadata_outside_a_metadata_set():
    scene = corpus_scene(next(p for p in X3D_FILES if p.name == "HAnimModelHandLeft.x3d"))
    humanoid = next(n for n in scene.nodes() if n.type == "HAnimHumanoid")
    meta = humanoid.fields["metadata"]
    assert isinstance(meta, Node) and meta.type == "MetadataSet"
    (entry,) = meta.fields["value"].nodes
    assert entry.type == "MetadataString" and entry.fields["name"] == Values(["authorName"])


def test_column_of_second_element_on_a_line():
    scene = parse_x3d("<X3D><Scene><Group/><Group DEF='b'/></Scene></X3D>", "line.x3d")
    first, second = scene.statements
    assert (first.span.line, first.span.column) == (1, 13)
    assert (second.span.line, second.span.column) == (1, 21)


# ------------------------------------------------------------------ writing and round trips


@pytest.mark.parametrize("path", X3D_FILES, ids=lambda p: p.name)
def test_round_trip_gives_an_equal_tree(path: Path):
    scene = corpus_scene(path)
    text = write_x3d(scene)
    again = parse_x3d(text, f"{path.name}-written")
    assert again == scene
    assert write_x3d(again) == text  # deterministic, and a fixed point


@pytest.mark.parametrize("path", X3D_FILES, ids=lambda p: p.name)
def test_written_corpus_validates(path: Path, schema):
    assert_valid(schema, write_x3d(corpus_scene(path)))


@pytest.mark.parametrize("path", VRML_FILES, ids=lambda p: p.name)
def test_vrml_corpus_written_as_x3d_validates(path: Path, schema):
    from step2vrml.avatar.vrml_reader import load_vrml

    scene = load_vrml(path)
    text = write_x3d(scene)
    assert_valid(schema, text)
    again = parse_x3d(text, "converted.x3d")
    assert write_x3d(again) == text


def test_document_header():
    text = write_x3d(Scene("x3d", profile="Interchange"))
    lines = text.splitlines()
    assert lines[0] == '<?xml version="1.0" encoding="UTF-8"?>'
    assert lines[1] == ('<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D 4.0//EN" '
                        '"https://www.web3d.org/specifications/x3d-4.0.dtd">')
    assert lines[2] == ("<X3D profile='Interchange' version='4.0' "
                        "xmlns:xsd='http://www.w3.org/2001/XMLSchema-instance' "
                        "xsd:noNamespaceSchemaLocation='https://www.web3d.org/specifications/x3d-4.0.xsd'>")


def test_container_field_only_where_not_default():
    text = write_x3d(corpus_scene(next(p for p in X3D_FILES if p.name == "Humanoid1.x3d")))
    assert "<HAnimJoint USE='hanim_l_hip' containerField='joints'/>" in text
    assert re.search(r"<HAnimJoint DEF='hanim_humanoid_root'[^>]*containerField='skeleton'", text)
    assert not re.search(r"<Coordinate [^>]*containerField='coord'", text)
    assert not re.search(r"<HAnimJoint DEF='hanim_sacroiliac'[^>]*containerField", text)


def _built_scene() -> Scene:
    """A scene using every statement kind the writer knows, as an emitter would build it."""
    marker = Proto("Marker", [
        FieldDecl("inputOutput", "SFVec3f", "position", Values([0, 0, 0])),
        FieldDecl("inputOutput", "MFString", "label", Values(["a"], True)),
        FieldDecl("initializeOnly", "SFNode", "look", None),
        FieldDecl("inputOnly", "SFTime", "touch"),
    ], [Node("Transform", {"translation": IS("position"), "children": NodeList([
        Node("Shape", {"geometry": Node("Sphere", {"radius": Values([0.05])})})])})])
    box = Node("Shape", {"appearance": Node("Appearance", {"material": Node(
        "Material", {"diffuseColor": Values([1, 0.5, 0.25])}, def_name="Red")}),
        "geometry": Node("Box", {"size": Values([0.1, 0.2, 0.3])})}, def_name="Crate")
    joint = Node("HAnimJoint", {"name": Values(["l_shoulder"]), "center": Values([0.2, 1.4, 0.0])},
                 def_name="hanim_l_shoulder")
    humanoid = Node("HAnimHumanoid", {
        "name": Values(["built"]), "version": Values(["2.0"]),
        "info": Values(['authorName=Someone "quoted"', "gender=female"], True),
        "skeleton": NodeList([joint]), "joints": NodeList([Use("hanim_l_shoulder", node=joint)]),
    }, def_name="hanim_built")
    clock = Node("TimeSensor", {"cycleInterval": Values([2.5]), "loop": Values([True])}, def_name="Clock")
    turn = Node("OrientationInterpolator", {"key": Values([0, 0.5, 1], True),
                                            "keyValue": Values([0, 0, 1, 0, 1, 0, 0, 1.5708, 0, 0, 1, 0], True)},
                def_name="Turn")
    script = Node("Script", {"url": Values(["ecmascript: function go(v) { out = v > 0.5 && v < 1; }"], True)},
                  def_name="Logic", interface=[FieldDecl("inputOnly", "SFFloat", "go"),
                                               FieldDecl("outputOnly", "SFBool", "out")])
    group = Node("Transform", {"translation": Values([0, 1, 0]), "children": NodeList([
        box, Node("Transform", {"children": NodeList([Use("Crate", node=box)])}),
        Node("Shape", {"appearance": Node("Appearance", {"material": Use(
            "Red", node=box.fields["appearance"].fields["material"])}), "geometry": Node("Cone")}),
        Node("Marker", {"position": Values([1, 2, 3]), "label": Values(["x", 'y "z"'], True),
                        "look": Node("Appearance")}),
    ])}, inner=[Route("Clock", "fraction_changed", "Turn", "set_fraction")])
    return Scene("x3d", statements=[
        Import("UNIT", "length centimetre 0.01"), marker, group, humanoid, clock, turn, script,
        Route("Turn", "value_changed", "hanim_l_shoulder", "rotation"),
        Route("Clock", "fraction_changed", "Logic", "go"),
    ], profile="Immersive", meta=[("title", "built & <checked>")])


def test_built_scene_validates_and_round_trips(schema):
    scene = _built_scene()
    text = write_x3d(scene)
    assert_valid(schema, text)
    assert "<component name='HAnim' level='1'/>" in text  # added for the HAnim nodes
    assert "<unit category='length' name='centimetre' conversionFactor='0.01'/>" in text
    assert "<![CDATA[ecmascript: function go(v) { out = v > 0.5 && v < 1; }]]>" in text
    assert "<fieldValue name='label' value='\"x\" \"y \\\"z\\\"\"'/>" in text
    again = parse_x3d(text, "built.x3d")
    scene.components.append(("HAnim", 1))
    assert again == scene


def test_routes_inside_non_grouping_nodes_move_up(schema):
    shape = Node("Shape", {"geometry": Node("Box")}, inner=[Route("A", "b", "C", "d")])
    joint = Node("HAnimJoint", {"name": Values(["HumanoidRoot"])}, inner=[Route("E", "f", "G", "h")])
    scene = Scene("x3d", statements=[Node("Group", {"children": NodeList([shape])}),
                                     Node("HAnimHumanoid", {"skeleton": NodeList([joint])})])
    text = write_x3d(scene)
    tree = etree.fromstring(text.encode())
    group = tree.find("Scene/Group")
    assert group.find("ROUTE").get("fromNode") == "A"  # a Group may hold a ROUTE
    top_routes = [r.get("fromNode") for r in tree.findall("Scene/ROUTE")]
    assert top_routes == ["E"]  # a Joint may not: it goes to the Scene


def test_self_closing_false_writes_end_tags():
    scene = corpus_scene(next(p for p in X3D_FILES if p.name == "HAnimModelHandLeft.x3d"))
    text = write_x3d(scene, self_closing=False)
    assert "/>" not in text
    assert "></Sphere>" in text or "></Coordinate>" in text
    assert parse_x3d(text, "open.x3d") == scene


def test_fragments():
    scene = _built_scene()
    x3d = write_x3d(scene, fragment=True)
    assert x3d.startswith("<X3D profile='Immersive'") and x3d.rstrip().endswith("</X3D>")
    body = write_x3d(scene, fragment="Scene", self_closing=False)
    assert body.startswith("<Scene>") and body.rstrip().endswith("</Scene>")
    whole = parse_x3d(x3d, "x.x3d").statements
    assert parse_x3d(body, "fragment.x3d").statements == whole[1:]  # the UNIT lives in <head>
    assert isinstance(whole[0], Import) and whole[0].keyword == "UNIT"


def test_write_x3d_node_gives_an_element():
    el = write_x3d_node(Node("Transform", {"translation": Values([0, 1.5, 0]),
                                           "children": NodeList([Node("Shape")])}, def_name="T"))
    assert el.tag == "Transform" and el.get("DEF") == "T" and el.get("translation") == "0 1.5 0"
    assert serialize(el) == "<Transform DEF='T' translation='0 1.5 0'>\n  <Shape/>\n</Transform>\n"
    use = write_x3d_node(Use("T", node=Node("Transform")), field="proxy")
    assert (use.tag, use.get("USE"), use.get("containerField")) == ("Transform", "T", "proxy")


def test_precision_rounds_floats():
    node = Node("Transform", {"rotation": Values([0, 1, 0, 1.5707963267948966])})
    assert write_x3d_node(node, precision=4).get("rotation") == "0 1 0 1.571"
    assert write_x3d_node(node).get("rotation") == "0 1 0 1.5707963267948966"


# ------------------------------------------------------------------ values


@pytest.mark.parametrize("ftype, text, items", [
    ("SFVec3f", "0 1.5 -2", [0, 1.5, -2]),
    ("MFVec3f", "0 0 0, 1 1 1,2 2 2", [0, 0, 0, 1, 1, 1, 2, 2, 2]),
    ("SFRotation", "0 0 1 3.14159", [0, 0, 1, 3.14159]),
    ("SFFloat", " 1e-3 ", [0.001]),
    ("MFFloat", "", []),
    ("MFInt32", "0 1 -1, 3", [0, 1, -1, 3]),
    ("SFInt32", "1e3", [1000]),
    ("SFImage", "1 2 3 0xFF0000 0x00ff00", [1, 2, 3, 0xFF0000, 0x00FF00]),
    ("SFBool", "true", [True]),
    ("MFBool", "true false, TRUE", [True, False, True]),
    ("SFString", ' keep "as is" ', [' keep "as is" ']),
    ("MFString", '"EXAMINE" "ANY"', ["EXAMINE", "ANY"]),
    ("MFString", r'"say \"hi\"" "back\\slash"', ['say "hi"', "back\\slash"]),
    ("MFString", "EXAMINE", ["EXAMINE"]),
    ("MFString", "", []),
    (None, "anything 1 2", ["anything 1 2"]),
])
def test_parse_value(ftype, text, items):
    assert parse_value(ftype, text).items == items


@pytest.mark.parametrize("ftype, text", [("SFVec3f", "0 x 0"), ("SFBool", "yes"), ("MFInt32", "1 2.5"),
                                         ("SFFloat", "1.2.3"), ("SFVec3f", "0 inf 0"), ("MFFloat", "NaN"),
                                         ("SFFloat", "-Infinity"), ("SFFloat", "1e999"),
                                         ("SFFloat", "1" * 310), ("SFInt32", "inf")])
def test_parse_value_rejects_bad_tokens(ftype, text):
    with pytest.raises(StepError) as info:
        parse_value(ftype, text)
    assert ftype in str(info.value)


@pytest.mark.parametrize("value, text", [
    (1.0, "1"), (0.1, "0.1"), (-0.0, "0"), (1e-05, "1e-05"), (2.5e20, "2.5e+20"), (7, "7"),
    (True, "true"), (-1.25, "-1.25"), (0.30000000000000004, "0.30000000000000004"),
])
def test_format_number(value, text):
    assert format_number(value) == text


def test_format_number_with_precision():
    assert format_number(0.123456, 3) == "0.123"
    assert format_number(1.0000001, 4) == "1"
    assert format_number(123456789.0, 3) == "1.23e+08"


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=32), max_size=12))
def test_numbers_round_trip_exactly(numbers):
    text = format_value("MFFloat", Values(numbers, True))
    assert parse_value("MFFloat", text).items == numbers
    assert re.fullmatch(r"[-+0-9.e ]*", text)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=10), max_size=5))
def test_strings_round_trip(strings):
    assert parse_mfstring(format_value("MFString", Values(strings, True))) == strings


@settings(max_examples=100, deadline=None)
@given(st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc")), max_size=30))
def test_attribute_text_survives_xml(text):
    scene = Scene("x3d", statements=[Node("WorldInfo", {"title": Values([text]),
                                                        "info": Values([text, "x"], True)})])
    again = parse_x3d(write_x3d(scene), "text.x3d")
    assert again.statements[0].fields["title"].items == [text]
    assert again.statements[0].fields["info"].items == [text, "x"]


# ------------------------------------------------------------------ bad input


ERROR_CASES = {
    "unclosed_tag.x3d": ("Opening and ending tag mismatch", 6, None),
    "bad_attribute_quote.x3d": ("malformed X3D XML", 5, None),
    "bad_number.x3d": ("invalid SFVec3f value of 'translation': 'one' is not a number", 5, 26),
    "bad_nan.x3d": ("invalid SFVec3f value of 'center': 'NaN' is not a finite number in the double range", 5, 66),
    "bad_bool.x3d": ("invalid SFBool value of 'loop'", 4, 29),
    "unknown_use.x3d": ("USE of unknown node name 'BalShape'; did you mean 'BallShape'?", 6, 7),
    "not_x3d_root.x3d": ("the root element is <html>", 2, 1),
    "bad_field_type.x3d": ("unknown field type 'SFVec3' for field 'where'; did you mean 'SFVec3f'?", 6, 29),
    "unknown_proto_field.x3d": ("prototype 'Marker' has no field 'positon'; did you mean 'position'?", 11, 19),
    "route_missing_field.x3d": ("<ROUTE> needs a 'fromField' attribute", 5, 5),
    "empty.x3d": ("empty file", 1, 1),
    "blank.x3d": ("empty file", 1, 1),
}


def test_every_case_file_has_an_expectation():
    assert {p.name for p in CASES.glob("*.x3d")} == set(ERROR_CASES)


@pytest.mark.parametrize("name", sorted(ERROR_CASES))
def test_bad_input_is_a_step_error_with_a_position(name):
    message, line, column = ERROR_CASES[name]
    with pytest.raises(StepError) as info:
        load_x3d(CASES / name)
    (diag,) = info.value.diagnostics
    assert message in diag.message
    assert diag.span is not None and diag.span.file == str(CASES / name)
    assert diag.span.line == line
    if column is not None:
        assert diag.span.column == column
    text = format_diagnostic(diag)
    assert text.startswith(f"{CASES / name}:{line}:")


@pytest.mark.parametrize("data, message", [
    (b"\x00\x01\x02\x03binary", "binary data"),
    (b"<X3D>\n<Scene>\x00</Scene></X3D>", "binary data"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", "binary data"),
    (b"\xff\xfe\xfa garbage", "malformed X3D XML"),
    (b"just some words", "malformed X3D XML"),
])
def test_binary_and_garbage_bytes(data, message):
    with pytest.raises(StepError) as info:
        parse_x3d(data, "junk.x3d")
    assert message in info.value.diagnostics[0].message
    assert info.value.diagnostics[0].span.file == "junk.x3d"


def test_missing_file_and_gzip(tmp_path):
    with pytest.raises(StepError, match="no such file"):
        load_x3d(tmp_path / "absent.x3d")
    source = next(p for p in X3D_FILES if p.name == "Humanoid1.x3d")
    packed = tmp_path / "h1.x3dz"
    packed.write_bytes(gzip.compress(source.read_bytes()))
    assert load_x3d(packed) == corpus_scene(source)


def test_undeclared_proto_instance():
    with pytest.raises(StepError, match="undeclared prototype 'Markr'"):
        parse_x3d("<X3D><Scene><ProtoInstance name='Markr'/></Scene></X3D>", "p.x3d")


# ------------------------------------------------------------------ field tables


@pytest.mark.parametrize("node, field, ftype, access", [
    ("HAnimJoint", "center", "SFVec3f", "inputOutput"),
    ("HAnimJoint", "llimit", "MFFloat", "inputOutput"),
    ("HAnimHumanoid", "skeleton", "MFNode", "inputOutput"),
    ("TimeSensor", "fraction_changed", "SFFloat", "outputOnly"),
    ("OrientationInterpolator", "set_fraction", "SFFloat", "inputOnly"),
    ("OrientationInterpolator", "value_changed", "SFRotation", "outputOnly"),
    ("Transform", "bboxSize", "SFVec3f", "initializeOnly"),
    ("Shape", "geometry", "SFNode", "inputOutput"),
    ("WorldInfo", "info", "MFString", "inputOutput"),
    ("Joint", "center", "SFVec3f", "inputOutput"),  # H-Anim 1.1 PROTO
    ("Humanoid", "humanoidBody", "MFNode", "inputOutput"),
    ("Segment", "bboxCenter", "SFVec3f", "initializeOnly"),
    ("Site", "translation", "SFVec3f", "inputOutput"),
    ("Displacer", "displacements", "MFVec3f", "inputOutput"),
    ("Switch", "choice", "MFNode", "inputOutput"),  # VRML97 spelling
    ("Collision", "collide", "SFBool", "inputOutput"),
])
def test_field_tables(node, field, ftype, access):
    assert ft.field_type(node, field) == ftype
    assert ft.field_access(node, field) == access
    assert ft.field_access(node, field, vrml97=True) == ft.VRML97_ACCESS[access]


@pytest.mark.parametrize("node, container", [
    ("Coordinate", "coord"), ("Material", "material"), ("Appearance", "appearance"), ("Box", "geometry"),
    ("HAnimJoint", "children"), ("HAnimSite", "children"), ("Transform", "children"),
    ("TextureTransform", "textureTransform"), ("MetadataString", "value"), ("NoSuchNode", "children"),
])
def test_default_containers(node, container):
    assert ft.default_container(node) == container


def test_parent_aware_containers_and_unknowns():
    assert ft.container_for("MetadataSet", "MetadataString") == "value"
    assert ft.container_for("HAnimHumanoid", "MetadataSet") == "metadata"
    assert ft.container_for(None, "Coordinate") == "coord"
    assert ft.field_type("Transform", "nonsense") is None
    assert ft.field_type("NoSuchNode", "center") is None and ft.node_fields("NoSuchNode") == {}
    assert ft.x3d_field_name("LOD", "level") == "children" and ft.x3d_field_name("LOD", "range") == "range"
    assert ft.accepts_statements("Transform") and not ft.accepts_statements("HAnimJoint")
    assert len(ft.FIELD_TYPES) == 44 and "MFNode" in ft.FIELD_TYPES


def test_every_table_type_is_a_known_field_type():
    for node in ft.NODES:
        for name, (ftype, access) in ft.node_fields(node).items():
            assert ftype in ft.FIELD_TYPES, (node, name, ftype)
            assert access in ft.VRML97_ACCESS, (node, name, access)


VRML_PROTOS = """#VRML V2.0 utf8
PROTO Inner [ exposedField SFFloat size 1 field SFString label "" ] { Shape { geometry Box { size IS size } } }
PROTO Outer [ exposedField SFFloat size 2 eventIn SFFloat set_x exposedField MFNode kids [] ] {
  Group { children [ Inner { size IS size } ] }
  DEF S Script { eventIn SFFloat set_x IS set_x field SFNode who NULL url "javascript: function set_x(v) {}" }
  Transform { children IS kids }
}
EXTERNPROTO Far [ exposedField SFVec3f where ] [ "far.wrl#Far" "http://example.org/far.wrl#Far" ]
DEF O Outer { size 3 kids [ Shape { geometry Sphere {} } ] }
Far { where 1 2 3 }
Switch { choice [ Group {} ] whichChoice 0 }
Collision { collide FALSE children [ Group { } ] }
DEF T TimeSensor { loop TRUE }
Transform { children [ Shape { geometry Cone {} } ] ROUTE T.fraction_changed TO O.set_x }
"""


def test_vrml97_prototypes_scripts_and_renames_convert(schema):
    from step2vrml.avatar.vrml_reader import parse_vrml

    vrml = parse_vrml(VRML_PROTOS, "protos.wrl")
    text = write_x3d(vrml)
    assert_valid(schema, text)
    assert "<ProtoInstance name='Inner'>" in text and "<ExternProtoDeclare name='Far'" in text
    assert "<Switch whichChoice='0'>" in text and "<Collision enabled='false'>" in text
    assert "<field name='set_x' type='SFFloat' accessType='inputOnly'/>" in text
    again = parse_x3d(text, "protos.x3d")
    script = again.statements[1].body[1]
    assert script.type == "Script" and script.interface[0].default == IS("set_x")
    assert script.fields["url"].items == ["javascript: function set_x(v) {}"]
    route_holder = again.statements[-1]
    assert route_holder.inner == [Route("T", "fraction_changed", "O", "set_x")]
    assert write_x3d(again) == text
