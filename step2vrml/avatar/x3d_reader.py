"""X3D XML encoding (bytes or text) in, the encoding-neutral `Scene` tree out.

lxml parses (with line numbers, no DTD or network access); each element becomes
a `Node` whose attributes are `Values` parsed by the field's type
(`fieldtypes`), and whose child elements go into the field their containerField
names (or the child's default containerField). X3D statements map onto the
same scene classes the VRML reader produces: ProtoDeclare / ExternProtoDeclare
-> Proto / ExternProto with FieldDecls, ProtoInstance + fieldValue -> a Node of
the prototype's type, IS/connect -> fields valued `IS`, ROUTE -> Route,
IMPORT / EXPORT -> Import, `<head>` unit -> Import("UNIT", "category name
factor") as the VRML reader keeps UNIT lines; components and metas go into the
Scene's fields. A Script's (or shader part's) CDATA source becomes the first
entry of its `url` field, as the X3D encodings define it. Comments are dropped;
unknown elements are kept as nodes with raw string attributes.
"""

from __future__ import annotations

import re
from pathlib import Path

from lxml import etree

from ..diagnostics import SOURCES, Span, StepError, did_you_mean, fail
from .files import read_file_bytes
from .fieldtypes import FIELD_TYPES, X3D_ACCESS, container_for, field_type, is_multiple
from .scene import (
    IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scalar, Scene, Statement, Use, Values,
)

_SEPARATORS = re.compile(r"[\s,]+")
_QUOTED = re.compile(r'"((?:[^"\\]|\\.)*)"', re.DOTALL)
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)
_INT = re.compile(r"[+-]?\d+")
_INT_TYPES = {"SFInt32", "MFInt32", "SFImage", "MFImage"}
_BOOL_TYPES = {"SFBool", "MFBool"}
# Attributes that are XML syntax, not fields.
_SYNTAX_ATTRIBUTES = {"DEF", "USE", "containerField"}
_SOURCE_NODES = {"Script", "ShaderPart", "ShaderProgram"}  # CDATA text is their source code


def parse_mfstring(text: str) -> list[str]:
    """'"a" "b \\"c\\""' -> ['a', 'b "c"']; text without any quote is one string (a common slip)."""
    found = [_ESCAPE.sub(r"\1", m.group(1)) for m in _QUOTED.finditer(text)]
    if found or '"' in text:
        return found
    return [text] if text.strip() else []


class _OutOfRange(ValueError):
    """A number Python reads but no player can: inf, NaN, or beyond the double range."""


_FLOAT_MAX = 1.7976931348623157e308


def _number(token: str, ftype: str) -> int | float:
    if ftype in _INT_TYPES:
        try:
            value = int(token, 0)  # SFImage pixels may be hex
        except ValueError:
            value = _finite(float(token))  # '1e3' matches the XSD's SFInt32 pattern
            if not value.is_integer():
                raise
            value = int(value)
    else:
        value = int(token) if _INT.fullmatch(token) else _finite(float(token))
    if type(value) is int and not -_FLOAT_MAX <= value <= _FLOAT_MAX:
        raise _OutOfRange(token)  # a 310-digit integer: every later float() of it would overflow
    return value


def _finite(value: float) -> float:
    # 'inf', 'NaN', '1e999': Python's float() takes them; the X3D XSD and the players do not.
    if value != value or value in (float("inf"), float("-inf")):
        raise _OutOfRange(value)
    return value


def _bool(token: str) -> bool:
    lowered = token.lower()
    if lowered not in ("true", "false"):
        raise ValueError(token)
    return lowered == "true"


def parse_value(ftype: str | None, text: str, span: Span | None = None, what: str = "value") -> Values:
    """Attribute text of a field of type `ftype` as Values (type None: unknown, kept as one raw string)."""
    if ftype is None or ftype in ("SFString", "SFNode", "MFNode"):
        return Values([text])
    if ftype == "MFString":
        return Values(parse_mfstring(text), bracketed=True)
    is_bool = ftype in _BOOL_TYPES
    items: list[Scalar] = []
    for token in _SEPARATORS.split(text.strip()):
        if not token:
            continue
        try:
            items.append(_bool(token) if is_bool else _number(token, ftype))
        except _OutOfRange:
            raise fail(f"invalid {ftype} {what}: '{token}' is not a finite number in the double range",
                       span) from None
        except ValueError:
            kind = "true or false" if is_bool else "a number"
            raise fail(f"invalid {ftype} {what}: '{token}' is not {kind}", span) from None
    return Values(items, bracketed=is_multiple(ftype))


def parse_x3d(data: bytes | str, filename: str = "<memory>") -> Scene:
    """Parse an X3D XML document; malformed, empty or binary input raises StepError with file:line:col."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    text = raw.decode("utf-8", errors="replace")
    SOURCES.add(filename, text)
    _check_content(raw, filename)
    parser = etree.XMLParser(remove_comments=True, remove_pis=True, resolve_entities=False,
                             load_dtd=False, no_network=True, huge_tree=True)
    try:
        root = etree.fromstring(raw, parser)
    except etree.XMLSyntaxError as exc:
        line, column = exc.position if exc.position else (1, 1)
        message = (exc.msg or str(exc)).split(", line ")[0]
        raise fail(f"malformed X3D XML: {message}", Span(filename, max(line, 1), max(column, 1))) from None
    try:
        return _Reader(filename, text).document(root)
    except RecursionError:
        raise fail("the file nests elements too deeply to read", Span(filename, 1, 1)) from None


def load_x3d(path: str | Path) -> Scene:
    """Read and parse an .x3d file (gzip-compressed .x3dz too)."""
    path = Path(path)
    return parse_x3d(read_x3d_bytes(path), str(path))


def _check_content(raw: bytes, filename: str) -> None:
    if not raw.strip():
        raise fail("empty file: expected an X3D XML document", Span(filename, 1, 1))
    nul = raw.find(b"\0")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        column = nul - (raw.rfind(b"\n", 0, nul) + 1) + 1
        raise fail(f"binary data (a NUL byte at offset {nul}), not an X3D XML document",
                   Span(filename, line, column))


def _local(tag) -> str | None:
    """The element's name without a namespace; None for comments, entities and the like."""
    if not isinstance(tag, str):
        return None
    return tag.rsplit("}", 1)[-1]


class _Reader:
    """One document: DEF scopes (a ProtoBody has its own) and the prototypes declared so far."""

    def __init__(self, filename: str, text: str):
        self.filename = filename
        self.lines = text.splitlines()
        self.spans: dict = {}  # element -> Span of its start tag
        self.scopes: list[dict[str, Node]] = [{}]
        self.scope_protos: list[str] = []  # the ProtoDeclare of each scope after the document's
        self.protos: dict[str, dict[str, FieldDecl]] = {}

    # ------------------------------------------------------------------ positions

    def index_spans(self, root) -> None:
        """Every element's start-tag position, in document order (lxml gives lines, not columns)."""
        cursor: dict[int, int] = {}  # line -> where the next search on it starts
        for el in root.iter():
            tag = _local(el.tag)
            if tag is None:
                continue
            line = el.sourceline or 1
            column = 1
            if 1 <= line <= len(self.lines):
                found = self.lines[line - 1].find("<" + tag, cursor.get(line, 0))
                if found >= 0:
                    column = found + 1
                    cursor[line] = found + 1
            self.spans[el] = Span(self.filename, line, column, line, column + len(tag))

    def span(self, el) -> Span:
        found = self.spans.get(el)
        return found if found is not None else Span(self.filename, el.sourceline or 1, 1)

    def attribute_span(self, start: Span, key: str) -> Span:
        """Where `key=` is written in a start tag beginning at `start` (the tag may span lines)."""
        for line in range(start.line, min(start.line + 50, len(self.lines)) + 1):
            text = self.lines[line - 1]
            offset = start.column if line == start.line else 0
            found = re.search(rf"(?<![\w:.-]){re.escape(key)}\s*=", text[offset:])
            if found:
                column = offset + found.start() + 1
                return Span(self.filename, line, column, line, column + len(key) - 1)
            if ">" in text[offset:]:
                break
        return start

    def need(self, el, attribute: str) -> str:
        value = el.get(attribute)
        if value is None:
            raise fail(f"<{_local(el.tag)}> needs a '{attribute}' attribute", self.span(el))
        return value

    # ------------------------------------------------------------------ document

    def document(self, root) -> Scene:
        self.index_spans(root)
        tag = _local(root.tag)
        scene = Scene("x3d", filename=self.filename)
        if tag == "Scene":  # a bare <Scene> fragment, as write_x3d(fragment="Scene") gives
            scene.statements = self.statements(root)
            return scene
        if tag != "X3D":
            raise fail(f"the root element is <{tag}>, not <X3D>: not an X3D document", self.span(root))
        scene.version = root.get("version")
        scene.profile = root.get("profile")
        for child in root:
            kind = _local(child.tag)
            if kind == "head":
                self.head(child, scene)
            elif kind == "Scene":
                scene.statements.extend(self.statements(child))
        return scene

    def head(self, el, scene: Scene) -> None:
        units: list[Statement] = []
        for child in el:
            kind = _local(child.tag)
            if kind == "component":
                level = self.need(child, "level")
                if not level.strip().isdigit():
                    raise fail(f"component level must be a whole number, not '{level}'", self.span(child))
                scene.components.append((self.need(child, "name"), int(level)))
            elif kind == "meta":
                scene.meta.append((child.get("name", ""), child.get("content", "")))
            elif kind == "unit":
                parts = [self.need(child, a) for a in ("category", "name", "conversionFactor")]
                units.append(Import("UNIT", " ".join(parts), span=self.span(child)))
        scene.statements[:0] = units

    def statements(self, el) -> list[Statement]:
        """The children of <Scene> or <ProtoBody>: nodes and statements in order."""
        out: list[Statement] = []
        for child in el:
            kind = _local(child.tag)
            if kind is None:
                continue
            handler = self.STATEMENTS.get(kind)
            out.append(handler(self, child) if handler else self.node(child, None))
        return out

    # ------------------------------------------------------------------ statements

    def route(self, el) -> Route:
        a, b, c, d = (self.need(el, x) for x in ("fromNode", "fromField", "toNode", "toField"))
        return Route(a, b, c, d, span=self.span(el))

    def import_(self, el) -> Import:
        text = f"{self.need(el, 'inlineDEF')}.{self.need(el, 'importedDEF')}"
        if el.get("AS"):
            text += f" AS {el.get('AS')}"
        return Import("IMPORT", text, span=self.span(el))

    def export(self, el) -> Import:
        text = self.need(el, "localDEF") + (f" AS {el.get('AS')}" if el.get("AS") else "")
        return Import("EXPORT", text, span=self.span(el))

    def proto(self, el) -> Proto:
        name = self.need(el, "name")
        span = self.span(el)
        interface: list[FieldDecl] = []
        body: list[Statement] = []
        for child in el:
            kind = _local(child.tag)
            if kind == "ProtoInterface":
                interface = [self.field_decl(f) for f in child if _local(f.tag) == "field"]
                self.protos[name] = {d.name: d for d in interface}
            elif kind == "ProtoBody":
                self.scopes.append({})
                self.scope_protos.append(name)
                try:
                    body = self.statements(child)
                finally:
                    self.scopes.pop()
                    self.scope_protos.pop()
        self.protos.setdefault(name, {})
        return Proto(name, interface, body, span=span)

    def extern_proto(self, el) -> ExternProto:
        name = self.need(el, "name")
        interface = [self.field_decl(f, extern=True) for f in el if _local(f.tag) == "field"]
        self.protos[name] = {d.name: d for d in interface}
        urls = parse_mfstring(el.get("url", ""))
        return ExternProto(name, interface, urls, span=self.span(el))

    def field_decl(self, el, extern: bool = False) -> FieldDecl:
        span = self.span(el)
        name = self.need(el, "name")
        ftype = self.need(el, "type")
        access = self.need(el, "accessType")
        if ftype not in FIELD_TYPES:
            raise fail(f"unknown field type '{ftype}' for field '{name}'{did_you_mean(ftype, FIELD_TYPES)}",
                       self.attribute_span(span, "type"))
        if access not in X3D_ACCESS:
            raise fail(f"unknown accessType '{access}' for field '{name}'{did_you_mean(access, X3D_ACCESS)}",
                       self.attribute_span(span, "accessType"))
        decl = FieldDecl(access, ftype, name, span=span)
        if extern or access in ("inputOnly", "outputOnly", "eventIn", "eventOut"):
            return decl
        if el.get("value") is not None:
            decl.default = parse_value(ftype, el.get("value"), self.attribute_span(span, "value"),
                                       f"value of field '{name}'")
        elif ftype in ("SFNode", "MFNode"):
            nodes = [self.node(c, None) for c in el if _local(c.tag) not in (None, "IS")]
            decl.default = NodeList(nodes) if ftype == "MFNode" else (nodes[0] if nodes else None)
        return decl

    STATEMENTS = {
        "ROUTE": route, "ProtoDeclare": proto, "ExternProtoDeclare": extern_proto,
        "IMPORT": import_, "EXPORT": export,
    }

    # ------------------------------------------------------------------ nodes

    def node(self, el, parent_type: str | None) -> Node | Use:
        kind = _local(el.tag)
        span = self.span(el)
        if el.get("USE") is not None:
            return self.use(el, span)
        if kind == "ProtoInstance":
            name = self.need(el, "name")
            if name not in self.protos:
                raise fail(f"ProtoInstance of undeclared prototype '{name}'{did_you_mean(name, self.protos)}",
                           self.attribute_span(span, "name"))
            node = Node(name, span=span)
        else:
            node = Node(kind, span=span)
        node.def_name = el.get("DEF")
        node.container_field = el.get("containerField")
        if kind != "ProtoInstance":
            self.attributes(node, el, span)
        self.children(node, el, kind == "ProtoInstance")
        for decl in node.interface:  # a Script's own field connected to a PROTO field, as VRML has it
            if isinstance(node.fields.get(decl.name), IS):
                decl.default = node.fields.pop(decl.name)
        if node.type in _SOURCE_NODES:
            self.source_text(node, el)
        if node.def_name:
            self.scopes[-1][node.def_name] = node
        return node

    def use(self, el, span: Span) -> Use:
        name = el.get("USE")
        target = self.scopes[-1].get(name)
        if target is None:
            raise self.unknown_use(name, span)
        return Use(name, span=span, node=target)

    def unknown_use(self, name: str, span: Span) -> StepError:
        """A failed USE; inside a ProtoBody, which is its own DEF/USE name space, the message says so."""
        if not self.scope_protos:
            return fail(f"USE of unknown node name '{name}'{did_you_mean(name, self.scopes[-1])}", span)
        where = f"in the ProtoBody of '{self.scope_protos[-1]}'"
        if any(name in scope for scope in self.scopes[:-1]):
            return fail(f"USE '{name}' {where}: '{name}' is DEF'd outside it, and a ProtoBody has its "
                        "own DEF/USE names", span,
                        hint="DEF the node inside the ProtoBody, or pass it in through an SFNode field")
        return fail(f"USE of unknown node name '{name}' {where} (its own DEF/USE name space)"
                    f"{did_you_mean(name, self.scopes[-1])}", span)

    def field_type_of(self, node: Node, name: str) -> str | None:
        decl = self.protos.get(node.type, {}).get(name)
        if decl is not None:
            return decl.type
        for decl in node.interface:
            if decl.name == name:
                return decl.type
        return field_type(node.type, name)

    def attributes(self, node: Node, el, span: Span) -> None:
        for key, text in el.attrib.items():
            if key in _SYNTAX_ATTRIBUTES or key.startswith("{"):
                continue
            ftype = field_type(node.type, key)
            try:
                node.fields[key] = parse_value(ftype, text, span, f"value of '{key}'")
            except StepError as exc:
                raise fail(exc.diagnostics[0].message, self.attribute_span(span, key)) from None

    def children(self, node: Node, el, is_instance: bool) -> None:
        for child in el:
            kind = _local(child.tag)
            if kind is None:
                continue
            if kind == "IS":
                self.connects(node, child)
            elif kind == "field":
                node.interface.append(self.field_decl(child))
            elif kind == "fieldValue" and is_instance:
                self.field_value(node, child)
            elif kind in self.STATEMENTS:
                node.inner.append(self.STATEMENTS[kind](self, child))
            else:
                self.add_child(node, child)

    def add_child(self, node: Node, child) -> None:
        value = self.node(child, node.type)
        kind = _local(child.tag)
        child_type = child.get("name", "") if kind == "ProtoInstance" else kind
        container = child.get("containerField")
        if container is None:
            container = "children" if kind == "ProtoInstance" else container_for(node.type, child_type)
        self.put(node, container, value)

    def put(self, node: Node, name: str, value: Node | Use) -> None:
        """Add a child node to a field: SFNode holds one (a second makes it a list), MFNode a NodeList."""
        current = node.fields.get(name)
        if isinstance(current, NodeList):
            current.nodes.append(value)
        elif isinstance(current, (Node, Use)):
            node.fields[name] = NodeList([current, value])
        elif self.field_type_of(node, name) == "SFNode":
            node.fields[name] = value
        else:
            node.fields[name] = NodeList([value])

    def connects(self, node: Node, el) -> None:
        for connect in el:
            if _local(connect.tag) == "connect":
                field = self.need(connect, "nodeField")
                node.fields[field] = IS(self.need(connect, "protoField"), span=self.span(connect))

    def field_value(self, node: Node, el) -> None:
        name = self.need(el, "name")
        span = self.span(el)
        declared = self.protos.get(node.type)
        ftype = declared[name].type if declared and name in declared else None
        if declared is not None and name not in declared:
            raise fail(f"prototype '{node.type}' has no field '{name}'{did_you_mean(name, declared)}",
                       self.attribute_span(span, "name"))
        if el.get("value") is not None:
            node.fields[name] = parse_value(ftype, el.get("value"), self.attribute_span(span, "value"),
                                            f"value of '{name}'")
            return
        nodes = [self.node(c, None) for c in el if _local(c.tag) is not None]
        if ftype == "SFNode":
            node.fields[name] = nodes[0] if nodes else None
        elif ftype == "MFNode" or nodes:
            node.fields[name] = NodeList(nodes)
        else:  # <fieldValue name='x'/> of a scalar field: its empty value
            node.fields[name] = parse_value(ftype, "")

    def source_text(self, node: Node, el) -> None:
        """CDATA (or plain) text inside the element, before, between and after its children."""
        parts = [el.text or ""] + [c.tail or "" for c in el]
        source = "".join(parts).strip()
        if not source:
            return
        url = node.fields.get("url")
        entries = list(url.items) if isinstance(url, Values) else []
        node.fields["url"] = Values([source] + entries, bracketed=True)


def read_x3d_bytes(path: Path) -> bytes:
    """The bytes of an X3D file (gunzipped if gzip), or a StepError naming the file."""
    return read_file_bytes(path)


