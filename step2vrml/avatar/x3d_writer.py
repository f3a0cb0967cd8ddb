"""A `Scene` tree in (from any encoding), X3D 4.0 XML text (or lxml elements) out.

The output is what the X3D 4.0 XSD accepts: the XML declaration, the X3D 4.0
DOCTYPE, `<X3D profile version xmlns:xsd xsd:noNamespaceSchemaLocation>`, a
`<head>` with components, units and metas, and the `<Scene>`. Attributes are
single-quoted (so MFString's double quotes need no escaping), values are
formatted by field type with the shortest exact number text (or `precision`
significant digits), and containerField is written only where it differs from
the child's default. VRML97 input is converted on the way: PROTO instances
become ProtoInstance/fieldValue, `IS` fields become IS/connect, VRML97 access
keywords and renamed fields (`Switch.choice`) take their X3D names. ROUTEs and
PROTOs written inside a node whose XML element may not hold them (a Joint, a
Shape) move up to the nearest element that may, which means the same to X3D.
A scene with HAnim nodes but no HAnim component gets `<component name='HAnim'
level='1'/>`, which browsers need to load those nodes.
"""

from __future__ import annotations

import math
import re
from typing import Literal

from lxml import etree

from ..diagnostics import fail
from .fieldtypes import (
    X3D_ACCESS, accepts_statements, default_container, field_type, is_known_node, x3d_field_name,
)
from .prewritten import PLACEHOLDER, Prewritten, by_token
from .scene import IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scalar, Scene, Use, Values

XML_DECLARATION = '<?xml version="1.0" encoding="UTF-8"?>'
DOCTYPE = '<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D 4.0//EN" "https://www.web3d.org/specifications/x3d-4.0.dtd">'
XSD_NAMESPACE = "http://www.w3.org/2001/XMLSchema-instance"  # http, as the X3D schema expects
SCHEMA_LOCATION = "https://www.web3d.org/specifications/x3d-4.0.xsd"
_SCRIPT_SCHEMES = ("ecmascript:", "javascript:", "vrmlscript:")
_SOURCE_NODES = {"Script", "ShaderPart", "ShaderProgram"}
_IMPORT = re.compile(r"\s*([^.\s]+)\.(\S+)(?:\s+AS\s+(\S+))?\s*$")
_EXPORT = re.compile(r"\s*(\S+)(?:\s+AS\s+(\S+))?\s*$")

Fragment = Literal[False, True, "X3D", "Scene"]

# ------------------------------------------------------------------ values


def format_number(value: Scalar, precision: int | None = None) -> str:
    """Shortest exact text for a number ('1' for 1.0), or `precision` significant digits."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, str)):
        return str(value)
    if not math.isfinite(value):
        return repr(value)
    text = format(value, f".{precision}g") if precision else repr(value)
    mantissa, e, exponent = text.partition("e")
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    text = mantissa + (e + exponent if e else "")
    return "0" if text in ("-0", "") else text


def quote_string(text: Scalar) -> str:
    """One MFString entry: double-quoted, with backslash and double quote escaped."""
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"') + '"'


def format_value(ftype: str | None, values: Values, precision: int | None = None) -> str:
    """The attribute text for `values` of a field of type `ftype` (None: unknown type)."""
    items = values.items
    if ftype == "MFString":
        return " ".join(quote_string(v) for v in items)
    if ftype == "SFString" or (ftype is None and all(isinstance(v, str) for v in items)):
        return " ".join(str(v) for v in items)
    if ftype in ("SFBool", "MFBool"):
        return " ".join(str(v).lower() if isinstance(v, str) else ("true" if v else "false") for v in items)
    return " ".join(format_number(v, precision) for v in items)


# ------------------------------------------------------------------ tree building


class _Builder:
    """Scene statements -> lxml elements, remembering prototypes and DEF'd nodes as it goes."""

    def __init__(self, protos: dict[str, list[FieldDecl]] | None = None, precision: int | None = None,
                 watch: frozenset[int] = frozenset()):
        self.protos: dict[str, dict[str, FieldDecl]] = {
            name: {d.name: d for d in decls} for name, decls in (protos or {}).items()}
        self.precision = precision
        self.defs: list[dict[str, Node]] = [{}]
        self.watch = watch  # id() of nodes and statements whose element goes in `found`
        self.found: dict[int, object] = {}

    def statements(self, parent, statements) -> None:
        """Append elements for `statements` to `parent` (a <Scene>, a <ProtoBody> or a grouping node)."""
        pending: list = []
        for st in statements:
            self.statement(parent, st, pending)
        for st in pending:  # ROUTEs and PROTOs hoisted out of nodes that cannot hold them
            self.statement(parent, st, [])

    def statement(self, parent, st, pending: list) -> None:
        handler = self.HANDLERS[type(st)]
        count = len(parent)
        handler(self, parent, st, pending)
        if self.watch and id(st) in self.watch and len(parent) == count + 1:
            self.found[id(st)] = parent[count]

    def prewritten(self, parent, st: Prewritten, pending: list) -> None:
        parent.append(placeholder(st))

    def _node_statement(self, parent, node, pending: list) -> None:
        parent.append(self.node(node, None, pending))

    def _use_statement(self, parent, use, pending: list) -> None:
        parent.append(self.use(use, None))

    def route(self, parent, route: Route, pending: list) -> None:
        etree.SubElement(parent, "ROUTE", fromNode=route.from_node, fromField=route.from_field,
                         toNode=route.to_node, toField=route.to_field)

    def import_(self, parent, st: Import, pending: list) -> None:
        if st.keyword == "IMPORT":
            m = _IMPORT.match(st.text)
            if m is None:
                raise fail(f"cannot write IMPORT '{st.text}': expected 'inline.exported AS local'", st.span)
            el = etree.SubElement(parent, "IMPORT", inlineDEF=m.group(1), importedDEF=m.group(2))
            if m.group(3):
                el.set("AS", m.group(3))
        elif st.keyword == "EXPORT":
            m = _EXPORT.match(st.text)
            if m is None:
                raise fail(f"cannot write EXPORT '{st.text}': expected 'local AS name'", st.span)
            el = etree.SubElement(parent, "EXPORT", localDEF=m.group(1))
            if m.group(2):
                el.set("AS", m.group(2))
        # UNIT statements belong to <head>; write_x3d puts them there.

    def proto(self, parent, proto: Proto, pending: list) -> None:
        self.protos[proto.name] = {d.name: d for d in proto.interface}
        el = etree.SubElement(parent, "ProtoDeclare", name=proto.name)
        interface = etree.SubElement(el, "ProtoInterface")
        for decl in proto.interface:
            interface.append(self.field_decl(decl, pending))
        body = etree.SubElement(el, "ProtoBody")
        self.defs.append({})
        try:
            self.statements(body, proto.body)
        finally:
            self.defs.pop()

    def extern_proto(self, parent, proto: ExternProto, pending: list) -> None:
        self.protos[proto.name] = {d.name: d for d in proto.interface}
        el = etree.SubElement(parent, "ExternProtoDeclare", name=proto.name)
        el.set("url", format_value("MFString", Values(list(proto.urls))))
        for decl in proto.interface:
            el.append(self.field_decl(decl, pending, with_value=False))

    def field_decl(self, decl: FieldDecl, pending: list, with_value: bool = True):
        access = X3D_ACCESS.get(decl.access, decl.access)
        el = etree.Element("field", name=decl.name, type=decl.type, accessType=access)
        value = decl.default if with_value else None
        if isinstance(value, IS):  # a Script field connected to a PROTO field: node_content writes the IS
            return el
        if isinstance(value, Values):
            el.set("value", format_value(decl.type, value, self.precision))
        elif value is not None:
            self.node_children(el, value, None, pending)
        return el

    HANDLERS = {
        Node: _node_statement, Use: _use_statement, Route: route, Import: import_,
        Proto: proto, ExternProto: extern_proto, Prewritten: prewritten,
    }

    # ------------------------------------------------------------------ nodes

    def is_instance(self, node_type: str) -> bool:
        return node_type in self.protos

    def node(self, node: Node, field: str | None, pending: list):
        """The element for one node that sits in `field` of its parent (None at the top level).

        Statements inside the node (its own `inner` and any hoisted from below)
        are written in the element when X3D allows it there, else passed up
        through `pending`.
        """
        instance = self.is_instance(node.type)
        el = etree.Element("ProtoInstance" if instance else node.type)
        if self.watch and id(node) in self.watch:
            self.found[id(node)] = el
        if instance:
            el.set("name", node.type)
        if node.def_name:
            el.set("DEF", node.def_name)
            self.defs[-1][node.def_name] = node
        inside: list = []
        (self.instance_content if instance else self.node_content)(el, node, inside)
        inside.extend(node.inner)
        if inside and not instance and accepts_statements(node.type):
            for st in inside:
                self.statement(el, st, pending)
        else:
            pending.extend(inside)
        self.set_container(el, node.type, instance, field)
        return el

    def set_container(self, el, node_type: str, instance: bool, field: str | None) -> None:
        default = "children" if instance else default_container(node_type)
        if field is not None and field != default:
            el.set("containerField", field)

    def use(self, use: Use, field: str | None):
        node = use.node or self.defs[-1].get(use.name)
        if node is None:
            raise fail(f"cannot write USE '{use.name}': no node has that DEF name", use.span)
        instance = self.is_instance(node.type)
        el = etree.Element("ProtoInstance" if instance else node.type)
        if instance:
            el.set("name", node.type)
        el.set("USE", use.name)
        self.set_container(el, node.type, instance, field)
        return el

    def node_content(self, el, node: Node, pending: list) -> None:
        """Attributes, then child elements in the XSD's order: <field>s, IS, metadata, the rest."""
        source = self.source_text(node)
        node_fields = []
        for name, value in node.fields.items():
            xname = x3d_field_name(node.type, name)
            if isinstance(value, Values):
                if xname == "url" and source is not None:
                    value = Values(value.items[1:], value.bracketed)
                    if not value.items:
                        continue
                el.set(xname, format_value(self.type_of(node, name), value, self.precision))
            elif value is not None and not isinstance(value, IS):
                node_fields.append((xname, value))
        for decl in node.interface:
            el.append(self.field_decl(decl, pending))
        connects = [(name, v) for name, v in node.fields.items() if isinstance(v, IS)]
        connects += [(d.name, d.default) for d in node.interface if isinstance(d.default, IS)]
        if connects:
            self.connects(el, connects)
        node_fields.sort(key=lambda item: item[0] != "metadata")
        for xname, value in node_fields:
            self.node_children(el, value, xname, pending)
        if source is not None:
            el.text = source  # serialize() writes it as CDATA, after the children

    def instance_content(self, el, node: Node, pending: list) -> None:
        connects = [(name, v) for name, v in node.fields.items() if isinstance(v, IS)]
        if connects:
            self.connects(el, connects)
        declared = self.protos.get(node.type, {})
        for name, value in node.fields.items():
            if isinstance(value, IS):
                continue
            fv = etree.SubElement(el, "fieldValue", name=name)
            if isinstance(value, Values):
                decl = declared.get(name)
                fv.set("value", format_value(decl.type if decl else None, value, self.precision))
            elif value is not None:
                self.node_children(fv, value, None, pending)

    def node_children(self, el, value, field: str | None, pending: list) -> None:
        """Append the node(s) of an SFNode / MFNode value, each saying `field` where needed."""
        nodes = value.nodes if isinstance(value, NodeList) else [value]
        for item in nodes:
            if type(item) is Prewritten:
                el.append(placeholder(item))
            elif isinstance(item, Use):
                child = self.use(item, field)
                if self.watch and id(item) in self.watch:
                    self.found[id(item)] = child
                el.append(child)
            else:
                el.append(self.node(item, field, pending))

    def connects(self, el, pairs) -> None:
        is_el = etree.SubElement(el, "IS")
        for name, value in pairs:
            etree.SubElement(is_el, "connect", nodeField=name, protoField=value.name)

    def type_of(self, node: Node, name: str) -> str | None:
        for decl in node.interface:
            if decl.name == name:
                return decl.type
        return field_type(node.type, name)

    @staticmethod
    def source_text(node: Node) -> str | None:
        """A Script's inline source, written as CDATA: the first url entry when it is code."""
        if node.type not in _SOURCE_NODES:
            return None
        url = node.fields.get("url")
        if not isinstance(url, Values) or not url.items:
            return None
        first = url.items[0]
        if isinstance(first, str) and first.lstrip().lower().startswith(_SCRIPT_SCHEMES) and first == first.strip():
            return first
        return None


def placeholder(pre: Prewritten):
    """The element `serialize` replaces by `pre`'s lines."""
    return etree.Element(PLACEHOLDER, ref=pre.token)


def _collect_protos(scene: Scene) -> dict[str, list[FieldDecl]]:
    return {st.name: st.interface for st in scene.statements if isinstance(st, (Proto, ExternProto))}


# ------------------------------------------------------------------ public API


def x3d_element(scene: Scene, *, precision: int | None = None):
    """The whole document as an lxml <X3D> element (head and Scene)."""
    return x3d_element_watched(scene, precision=precision)[0]


def x3d_element_watched(scene: Scene, *, precision: int | None = None, watch: frozenset[int] = frozenset()):
    """(<X3D> element, {id of each node or statement in `watch`: its element}), as scene_element_watched."""
    root = etree.Element("X3D", nsmap={"xsd": XSD_NAMESPACE})
    root.set("profile", scene.profile or "Immersive")
    root.set("version", "4.0")
    root.set(f"{{{XSD_NAMESPACE}}}noNamespaceSchemaLocation", SCHEMA_LOCATION)
    head = _head(scene)
    if len(head):
        root.append(head)
    scene_el, found = scene_element_watched(scene, precision=precision, watch=watch)
    root.append(scene_el)
    return root, found


def _head(scene: Scene):
    head = etree.Element("head")
    components = list(scene.components)
    if not any(name == "HAnim" for name, _ in components) and _uses_hanim(scene):
        components.append(("HAnim", 1))
    for name, level in components:
        etree.SubElement(head, "component", name=name, level=str(level))
    for st in scene.statements:
        if isinstance(st, Import) and st.keyword == "UNIT":
            parts = st.text.split()
            if len(parts) != 3:
                raise fail(f"cannot write UNIT '{st.text}': expected 'category name factor'", st.span)
            etree.SubElement(head, "unit", category=parts[0], name=parts[1], conversionFactor=parts[2])
    for name, content in scene.meta:
        etree.SubElement(head, "meta", name=name, content=content)
    return head


def _uses_hanim(scene: Scene) -> bool:
    return any(n.type.startswith("HAnim") and is_known_node(n.type) for n in scene.nodes())


def scene_element(scene: Scene, *, precision: int | None = None):
    """The lxml <Scene> element with every statement of the scene."""
    return scene_element_watched(scene, precision=precision)[0]


def scene_element_watched(scene: Scene, *, precision: int | None = None, watch: frozenset[int] = frozenset()):
    """(<Scene> element, {id of each node or statement in `watch`: its element})."""
    el = etree.Element("Scene")
    builder = _Builder(_collect_protos(scene), precision, watch)
    builder.statements(el, scene.statements)
    return el, builder.found


def write_x3d_node(node: Node | Use, *, protos: dict[str, list[FieldDecl]] | None = None,
                   field: str | None = None, precision: int | None = None):
    """One node as an lxml element (for emitters); `protos` names the prototypes it may instantiate.

    `field` is the field of the parent the node will sit in (for containerField).
    ROUTEs and PROTOs inside the node that its element may not hold are appended
    at the end of the element, since there is no enclosing element to move them to.
    """
    builder = _Builder(protos, precision)
    if isinstance(node, Use):
        return builder.use(node, field)
    pending: list = []
    el = builder.node(node, field, pending)
    for st in pending:
        builder.statement(el, st, [])
    return el


def write_x3d(scene: Scene, *, self_closing: bool = True, fragment: Fragment = False,
              precision: int | None = None) -> str:
    """The scene as X3D 4.0 XML text.

    self_closing=False writes `<Box></Box>` instead of `<Box/>` (X3DOM's HTML
    parser needs it); fragment=True or "X3D" returns just the <X3D> element,
    fragment="Scene" just the <Scene> element, for embedding in HTML.
    precision rounds floats to that many significant digits.
    """
    if fragment == "Scene":
        return serialize(scene_element(scene, precision=precision), self_closing=self_closing)
    body = serialize(x3d_element(scene, precision=precision), self_closing=self_closing)
    if fragment:
        return body
    return f"{XML_DECLARATION}\n{DOCTYPE}\n{body}"


# ------------------------------------------------------------------ serialization

_ATTRIBUTE_ESCAPES = str.maketrans({
    "&": "&amp;", "<": "&lt;", ">": "&gt;", "'": "&apos;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;",
})


def _attribute_name(key: str, nsmap: dict) -> str:
    if key.startswith("{"):
        uri, local = key[1:].split("}", 1)
        prefix = next((p for p, u in nsmap.items() if u == uri), None)
        return f"{prefix}:{local}" if prefix else local
    return key


def serialize(el, *, self_closing: bool = True, indent: str = "  ") -> str:
    """An lxml element as indented XML text with single-quoted attributes (deterministic)."""
    out: list[str] = []
    _serialize(el, 0, out, self_closing, indent)
    return "\n".join(out) + "\n"


def written(el, *, self_closing: bool = True, indent: str = "  ") -> Prewritten:
    """One element of a tree as the lines `serialize` writes for it where it stands (its depth)."""
    depth = sum(1 for _ in el.iterancestors())
    out: list[str] = []
    _serialize(el, depth, out, self_closing, indent)
    return Prewritten(out, depth, "xml" if self_closing else "xml-open")


def _serialize(el, depth: int, out: list[str], self_closing: bool, indent: str) -> None:
    tag = el.tag
    if tag == PLACEHOLDER:
        pre = by_token(el.get("ref"))
        pre.check(depth, "xml" if self_closing else "xml-open")
        out.extend(pre.lines)
        return
    pad = indent * depth
    attrs = []
    if depth == 0:
        for prefix, uri in el.nsmap.items():
            attrs.append(f" xmlns:{prefix}='{uri}'" if prefix else f" xmlns='{uri}'")
    for key, value in el.attrib.items():
        attrs.append(f" {_attribute_name(key, el.nsmap)}='{value.translate(_ATTRIBUTE_ESCAPES)}'")
    if depth == 0 and tag == "X3D":
        attrs.sort(key=lambda a: _ROOT_ORDER.get(a.split("=")[0].strip(), 9))
    start = f"{pad}<{tag}{''.join(attrs)}"
    children = list(el)
    if el.text is not None and el.text != "":
        inner = "<![CDATA[" + el.text.replace("]]>", "]]]]><![CDATA[>") + "]]>"
        if not children:
            out.append(f"{start}>{inner}</{tag}>")
            return
        out.append(f"{start}>")
        for child in children:
            _serialize(child, depth + 1, out, self_closing, indent)
        out.append(f"{pad}{indent}{inner}")  # the reader joins text around children, so order is free
        out.append(f"{pad}</{tag}>")
        return
    if not children:
        out.append(f"{start}/>" if self_closing else f"{start}></{tag}>")
        return
    out.append(f"{start}>")
    for child in children:
        _serialize(child, depth + 1, out, self_closing, indent)
    out.append(f"{pad}</{tag}>")


_ROOT_ORDER = {"profile": 0, "version": 1, "xmlns:xsd": 2, "xsd:noNamespaceSchemaLocation": 3}
