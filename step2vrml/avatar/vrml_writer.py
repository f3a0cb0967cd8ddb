"""A `Scene` (or one node, or one field value) in, VRML97 or ClassicVRML text out.

Deterministic: two-space indentation, fields in their stored order, numbers
written compactly (floats by their shortest repr with integral values as
ints: `0.5`, `1`, `1e-7`; hex ints in decimal), strings quoted with `"` and
`\\` escaped. Long lists wrap at 12 numbers a line (whole points, rotations
and colours for 2-, 3- and 4-tuples) or after each `-1` of an index list.
Reading the output back gives a scene equal (`==`) to the one written.

Writing VRML97 maps X3D access types to their VRML97 names (inputOutput ->
exposedField, ...); X3D-only statements (PROFILE, COMPONENT, META, UNIT,
IMPORT, EXPORT) have no VRML97 form and are kept as comments.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from .prewritten import Prewritten
from .scene import (
    IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scene, Use, Values,
)

INDENT = "  "
PER_LINE = 12  # numbers per line in a wrapped list: 4 SFVec3f, 3 SFRotation, 6 SFVec2f
SHORT = 80  # a bracketed list that fits in this many characters stays on one line

_TO_VRML97 = {"initializeOnly": "field", "inputOutput": "exposedField",
              "inputOnly": "eventIn", "outputOnly": "eventOut"}
_EVENTS = {"eventIn", "eventOut", "inputOnly", "outputOnly"}


def write_vrml(scene: Scene, *, encoding: str | None = None) -> str:
    """The whole scene as text, in `encoding` ('vrml97' or 'x3dv'; default: the scene's own)."""
    return write_vrml_recorded(scene, encoding=encoding)[0]


def write_vrml_recorded(scene: Scene, *, encoding: str | None = None,
                        watch: frozenset[int] = frozenset()) -> tuple[str, dict[int, Prewritten]]:
    """`write_vrml`'s text, and the text of each node or top-level statement whose id() is in `watch`.

    A `Prewritten` in the scene (avatar/prewritten.py) is copied out as its lines.
    """
    encoding = encoding or scene.encoding
    if encoding == "x3d":
        encoding = "x3dv"  # an XML-read scene written as text is ClassicVRML
    if encoding not in ("vrml97", "x3dv"):
        raise ValueError(f"write_vrml writes 'vrml97' or 'x3dv', not {encoding!r}")
    writer = _Writer(encoding, watch)
    lines = writer.lines
    lines += _header(scene, encoding)
    previous = None
    for st in scene.statements:
        if isinstance(st, Import) and st.keyword == "UNIT":
            continue  # written in the header
        if previous is not None and not (_is_line(st) and _is_line(previous)):
            lines.append("")
        start = len(lines)
        writer.statement(st, 0)
        if id(st) in watch:
            writer.found[id(st)] = Prewritten(lines[start:], 0, encoding)
        previous = st
    lines.append("")
    return "\n".join(lines), writer.found


def write_node(node: Node | Use, indent: int = 0, *, encoding: str = "vrml97") -> str:
    """One node (or USE) as text; `indent` is the nesting level (two spaces each); no final newline."""
    writer = _Writer(encoding)
    writer.node(node, indent, INDENT * indent)
    return "\n".join(writer.lines)


# A process that writes the same avatar many times (the resident compiler, the gallery) formats its
# long lists (coordinates, normals, indices) once: texts by content, one scalar type per list, so
# 1 and 1.0 or True and 1 (equal as keys, written differently) never share an entry.
MEMO_ITEMS = 2  # lists at least this long are remembered (a single value formats as fast as it is found)
MEMO_SIZE = 8192  # entries kept; the memo starts afresh when it is full
_FORMATTED: dict[tuple, str] = {}


def format_values(values: Values, indent: int = 0) -> str:
    """Scalars as a field value: `0 1 0`, `[ "a" "b" ]`, or a wrapped list whose lines sit at `indent`+1."""
    items = values.items
    if len(items) < MEMO_ITEMS:
        return _format_values(values, indent)
    kinds = set(map(type, items))
    if len(kinds) != 1:
        return _format_values(values, indent)
    key = (kinds.pop(), values.bracketed, indent, tuple(items))
    text = _FORMATTED.get(key)
    if text is None:
        if len(_FORMATTED) >= MEMO_SIZE:
            _FORMATTED.clear()
        text = _FORMATTED[key] = _format_values(values, indent)
    return text


def _format_values(values: Values, indent: int) -> str:
    items = values.items
    words = [format_scalar(v) for v in items]
    pad = "\n" + INDENT * (indent + 1)
    if not values.bracketed and words:  # an SFImage can be long: it wraps like a list
        one_line = " ".join(words)
        return one_line if len(one_line) <= SHORT else pad.join(_rows(items, words)).lstrip()
    if not words:
        return "[]"
    one_line = "[ " + " ".join(words) + " ]"
    if len(one_line) <= SHORT:
        return one_line
    return "[" + pad + pad.join(_rows(items, words)) + "\n" + INDENT * indent + "]"


def format_scalar(value) -> str:
    """One scalar: TRUE/FALSE, an int, a compact float, or a quoted string."""
    kind = type(value)
    if kind is int:
        return str(value)
    if kind is float:
        return _float(value)
    if kind is str:
        return _quote(value)
    if kind is bool:
        return "TRUE" if value else "FALSE"
    # numpy scalars and other numeric types the emitters may hand in
    if isinstance(value, (bool, np.bool_)):
        return "TRUE" if value else "FALSE"
    if isinstance(value, Integral):
        return str(int(value))
    if isinstance(value, Real):
        return _float(float(value))
    if isinstance(value, str):
        return _quote(value)
    raise TypeError(f"cannot write {value!r} as a VRML value")


def _float(value: float) -> str:
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    if not math.isfinite(value):
        raise ValueError(f"VRML has no way to write {value}")
    text = repr(value)
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}e{int(exponent)}"
    return text


def _quote(text: str) -> str:
    if "\\" in text:
        text = text.replace("\\", "\\\\")
    if '"' in text:
        text = text.replace('"', '\\"')
    return f'"{text}"'


def _rows(items: list, words: list[str]) -> list[str]:
    if "-1" in words and all(type(v) is int for v in items):
        return _index_rows(words)
    per_line = PER_LINE if all(type(v) is not str for v in items) else 1
    return [" ".join(words[i:i + per_line]) for i in range(0, len(words), per_line)]


def _index_rows(words: list[str]) -> list[str]:
    """coordIndex-style lists: whole -1-terminated polygons per line, lines up to SHORT wide."""
    rows: list[str] = []
    line: list[str] = []
    width = polygon_start = 0
    for w in words:
        line.append(w)
        width += len(w) + 1
        if w == "-1":
            if width > SHORT and polygon_start > 0:  # this polygon overflows: it starts the next line
                rows.append(" ".join(line[:polygon_start]))
                line = line[polygon_start:]
                width = sum(len(x) + 1 for x in line)
            polygon_start = len(line)
    if line:
        rows.append(" ".join(line))
    return rows


def _is_line(st) -> bool:
    return isinstance(st, (Route, Import))


def _header(scene: Scene, encoding: str) -> list[str]:
    units = [st for st in scene.statements if isinstance(st, Import) and st.keyword == "UNIT"]
    if encoding == "vrml97":
        lines = ["#VRML V2.0 utf8"]
        lines += [f"# X3D {st.keyword} {st.text} (no VRML97 form)" for st in units]
        lines += [f"# META {_quote(k)} {_quote(v)}" for k, v in scene.meta]
        return lines + [""]
    lines = [f"#X3D V{scene.version or '4.0'} utf8"]
    profile = scene.profile or ("Immersive" if scene.encoding != "x3dv" else None)
    if profile:
        lines.append(f"PROFILE {profile}")
    lines += [f"COMPONENT {name}:{level}" for name, level in scene.components]
    lines += [f"UNIT {st.text}" for st in units]
    lines += [f"META {_quote(k)} {_quote(v)}" for k, v in scene.meta]
    return lines + [""]


class _Writer:
    """Appends the text of statements, nodes and fields to `lines`, one output line each."""

    def __init__(self, encoding: str, watch: frozenset[int] = frozenset()) -> None:
        self.encoding = encoding
        self.lines: list[str] = []
        self.watch = watch  # id() of nodes whose text goes in `found`
        self.found: dict[int, Prewritten] = {}
        self.handlers = {
            Node: self._node_statement, Use: self._node_statement, Proto: self.proto,
            ExternProto: self.externproto, Route: self.route, Import: self.import_,
            Prewritten: self._node_statement,
        }

    def statement(self, st, level: int) -> None:
        self.handlers[type(st)](st, level)

    def _node_statement(self, node: Node | Use, level: int) -> None:
        self.node(node, level, INDENT * level)

    def node(self, node: Node | Use | Prewritten, level: int, prefix: str) -> None:
        """`prefix` is what goes before the node on its first line (indent, maybe a field name)."""
        if type(node) is Prewritten:
            node.check(level, self.encoding)
            self.lines.append(prefix + node.lines[0])
            self.lines.extend(node.lines[1:])
            return
        if self.watch and id(node) in self.watch:
            start = len(self.lines)
            self._write_node(node, level, prefix)
            written = self.lines[start:]
            written[0] = written[0][len(prefix):]
            self.found[id(node)] = Prewritten(written, level, self.encoding)
            return
        self._write_node(node, level, prefix)

    def _write_node(self, node: Node | Use, level: int, prefix: str) -> None:
        if type(node) is Use:
            self.lines.append(f"{prefix}USE {node.name}")
            return
        head = f"{prefix}DEF {node.def_name} {node.type} {{" if node.def_name else f"{prefix}{node.type} {{"
        if not (node.fields or node.interface or node.inner):
            self.lines.append(head + " }")
            return
        self.lines.append(head)
        inner = level + 1
        declared = [st for st in node.inner if type(st) in (Proto, ExternProto)]
        for st in declared:  # before the fields, whose nodes may be instances of them
            self.statement(st, inner)
        for decl in node.interface:
            self.decl(decl, inner, with_value=True)
        for name, value in node.fields.items():
            self.field(name, value, inner)
        for st in node.inner:
            if type(st) not in (Proto, ExternProto):
                self.statement(st, inner)
        self.lines.append(INDENT * level + "}")

    def field(self, name: str, value, level: int) -> None:
        self.value(f"{INDENT * level}{name} ", value, level)

    def value(self, head: str, value, level: int) -> None:
        kind = type(value)
        if kind is Values:
            self.lines.append(head + format_values(value, level))
        elif value is None:
            self.lines.append(head + "NULL")
        elif kind is Node or kind is Use:
            self.node(value, level, head)
        elif kind is NodeList:
            self.node_list(head, value, level)
        elif kind is IS:
            self.lines.append(f"{head}IS {value.name}")
        else:
            raise TypeError(f"cannot write a field holding {value!r}")

    def node_list(self, head: str, value: NodeList, level: int) -> None:
        nodes = value.nodes
        if not nodes:
            self.lines.append(head + "[]")
        elif len(nodes) == 1 and not value.bracketed:
            self.node(nodes[0], level, head)
        else:
            self.lines.append(head + "[")
            pad = INDENT * (level + 1)
            for item in nodes:
                self.node(item, level + 1, pad)
            self.lines.append(INDENT * level + "]")

    def decl(self, decl: FieldDecl, level: int, with_value: bool) -> None:
        access = _TO_VRML97.get(decl.access, decl.access) if self.encoding == "vrml97" else decl.access
        head = f"{INDENT * level}{access} {decl.type} {decl.name}"
        if not with_value:
            self.lines.append(head)
        elif decl.access in _EVENTS:
            self.lines.append(f"{head} IS {decl.default.name}" if isinstance(decl.default, IS) else head)
        else:
            self.value(head + " ", decl.default, level)

    def proto(self, proto: Proto, level: int) -> None:
        pad = INDENT * level
        self.lines.append(f"{pad}PROTO {proto.name} [")
        for decl in proto.interface:
            self.decl(decl, level + 1, with_value=True)
        self.lines += [f"{pad}]", f"{pad}{{"]
        for st in proto.body:
            self.statement(st, level + 1)
        self.lines.append(f"{pad}}}")

    def externproto(self, proto: ExternProto, level: int) -> None:
        pad = INDENT * level
        self.lines.append(f"{pad}EXTERNPROTO {proto.name} [")
        for decl in proto.interface:
            self.decl(decl, level + 1, with_value=False)
        urls = " ".join(_quote(u) for u in proto.urls)
        self.lines.append(f"{pad}] [ {urls} ]" if urls else f"{pad}] []")

    def route(self, route: Route, level: int) -> None:
        self.lines.append(f"{INDENT * level}ROUTE {route.from_node}.{route.from_field} "
                          f"TO {route.to_node}.{route.to_field}")

    def import_(self, st: Import, level: int) -> None:
        if self.encoding == "vrml97":
            self.lines.append(f"{INDENT * level}# X3D {st.keyword} {st.text} (no VRML97 form)")
        elif st.keyword != "UNIT":
            self.lines.append(f"{INDENT * level}{st.keyword} {st.text}")
