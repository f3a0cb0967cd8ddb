"""VRML97 (`#VRML V2.0 utf8`) or ClassicVRML (`#X3D V4.0 utf8`) text or file in, a `Scene` tree out.

The lark grammar (`vrml.lark`) is parsed LALR with the tree built directly by
`_Builder` callbacks (no parse tree), and a run of numbers is one token split
here with `str.split`, which is what makes multi-megabyte avatars quick to
read. After parsing, `resolve_uses` links each `USE` to its DEF'd node (PROTO
bodies are their own name scope) and wraps the values of MFNode fields in
`NodeList` where the field is known to be MFNode (declared so in a PROTO
interface, or one of `MFNODE_FIELDS`), so `children Shape {}` and
`children [ Shape {} ]` look alike to the code that walks the tree. A failed
parse is explained (found, expected, open bracket) by vrml_errors.py.
"""

from __future__ import annotations

import re
import threading
from pathlib import Path

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedInput

from ..diagnostics import SOURCES, Span, did_you_mean, fail, warning
from .files import read_file_bytes
from .scene import (
    IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scene, Use, Values,
)
from .vrml_errors import syntax_error

GRAMMAR = Path(__file__).with_name("vrml.lark")

# Fields that hold MFNode in the VRML97 / X3D / H-Anim node sets and mean nothing else anywhere
# ("texture" is left out: SFNode in Appearance, MFNode in MultiTexture).
MFNODE_FIELDS = frozenset({
    "children", "addChildren", "removeChildren", "level", "choice",
    "humanoidBody", "joints", "segments", "sites", "viewpoints", "displacers",
    "skeleton", "skin", "motions", "parts", "shaders", "programs", "rootNode",
})

_HEADER = re.compile(r"#(VRML|X3D)[ \t]+V(\d+(?:\.\d+)?)[ \t]+(\S+)")
_UNESCAPE = re.compile(r"\\(.)", re.S)
_LOCK = threading.Lock()  # the one LALR parser carries the file name of the parse in progress


def parse_vrml(text: str, filename: str = "<memory>") -> Scene:
    """Parse VRML97 or ClassicVRML text into a Scene; bad input raises StepError with a span."""
    SOURCES.add(filename, text)
    if text.startswith("\ufeff"):
        text = " " + text[1:]  # a byte-order mark: keep columns, drop the mark
    encoding, header, version = _read_header(text, filename)
    try:
        with _LOCK:
            _BUILDER.file = filename
            _BUILDER.warnings = warnings = []
            items = _parser().parse(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, text, filename, encoding, _parser()) from None
    except RecursionError:
        raise fail("the file nests nodes too deeply to read", Span(filename, 1, 1)) from None
    scene = Scene(encoding, filename=filename, header=header, version=version, warnings=warnings)
    for item in items:
        if type(item) is tuple:
            _header_statement(scene, item)
        elif encoding == "vrml97" and isinstance(item, Import):
            # castle's and X_ITE's readers warn and go on: the statement means nothing in VRML97
            scene.warnings.append(warning(f"{item.keyword} is an X3D statement, not VRML97: ignored",
                                          item.span))
        else:
            scene.statements.append(item)
    scene.warnings.sort(key=lambda d: (d.span.line, d.span.column) if d.span else (0, 0))
    try:
        return resolve_uses(scene)
    except RecursionError:
        raise fail("the file nests nodes too deeply to read", Span(filename, 1, 1)) from None


def load_vrml(path: str | Path) -> Scene:
    """Read a .wrl/.x3dv file (gzip-compressed too); its Inlines stay Inline nodes (inline.py loads them in,
    through this module: the reader does not import it back)."""
    path = Path(path)
    return parse_vrml(read_text(path), str(path))


def read_text(path: Path) -> str:
    """The file's text: gunzipped if gzip, utf-8; empty, binary or undecodable files are StepErrors."""
    name = str(path)
    data = read_file_bytes(path)
    if not data.strip():
        raise fail(f"'{name}' is empty: not a VRML file", Span(name, 1, 1))
    nul = data.find(b"\0")
    if nul >= 0:
        raise fail(f"'{name}' is a binary file (a NUL byte at offset {nul}), not VRML text",
                   _byte_span(name, data, nul))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise fail(f"'{name}' is not valid UTF-8 (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                   _byte_span(name, data, exc.start)) from None


def _byte_span(name: str, data: bytes, offset: int) -> Span:
    line = data.count(b"\n", 0, offset) + 1
    column = offset - (data.rfind(b"\n", 0, offset) + 1) + 1
    return Span(name, line, column)


def _read_header(text: str, filename: str) -> tuple[str, str, str | None]:
    """(encoding, header, X3D version) from the first line; anything after the encoding word is ignored."""
    m = _HEADER.match(text)
    first = Span(filename, 1, 1, 1, max(1, len(text.split("\n", 1)[0])))
    if m is None:
        if text.lstrip().startswith("<"):
            raise fail("this is an XML file (X3D XML encoding?), not VRML97 or ClassicVRML text", first,
                       hint="the VRML reader reads files starting '#VRML V2.0 utf8' or '#X3D V4.0 utf8'")
        raise fail("missing header: a VRML97 file starts with '#VRML V2.0 utf8' "
                   "(ClassicVRML: '#X3D V4.0 utf8')", first)
    kind, version, enc = m.groups()
    if kind == "VRML" and version != "2.0":
        raise fail(f"VRML V{version} is not supported: only VRML97 ('#VRML V2.0 utf8')", first)
    if kind == "X3D" and not re.fullmatch(r"[34]\.\d", version):
        raise fail(f"X3D V{version} is not supported: ClassicVRML V3.0 to V4.x", first)
    if enc != "utf8":
        raise fail(f"unsupported encoding '{enc}' in the header: only utf8 is read", first)
    if kind == "VRML":
        return "vrml97", m.group(0), None
    return "x3dv", m.group(0), version


def _header_statement(scene: Scene, item: tuple) -> None:
    keyword, value, span = item
    if scene.encoding == "vrml97":
        scene.warnings.append(warning(f"{keyword} is an X3D statement, not VRML97: ignored", span))
        return
    if keyword == "PROFILE":
        scene.profile = value
    elif keyword == "COMPONENT":
        scene.components.append(value)
    else:
        scene.meta.append(value)


# ---------------------------------------------------------------- numbers and strings

_CHUNK = 1 << 16  # characters of a number run converted at a time


def numbers(run: str) -> list[int | float]:
    """'0 1.5, -2 0x1F' -> [0, 1.5, -2, 31]: ints stay ints, hex is read as int.

    A long run (a coordinate array of megabytes is one token) is converted in
    slices cut at a separator, so the temporary list of number strings stays
    small: the floats are all that is kept.
    """
    if len(run) <= _CHUNK:
        return _convert(run)
    out: list[int | float] = []
    start = 0
    while start < len(run):
        end = start + _CHUNK
        if end < len(run):
            end = max(run.rfind(" ", start, end), run.rfind(",", start, end),
                      run.rfind("\n", start, end), run.rfind("\t", start, end))
            if end <= start:  # no separator in the slice: one enormous number
                end = len(run)
        out += _convert(run[start:end])
        start = end
    return out


def _convert(run: str) -> list[int | float]:
    parts = run.replace(",", " ").split() if "," in run else run.split()
    if "x" in run or "X" in run:
        values = [int(p, 16) if "x" in p or "X" in p else float(p) if "." in p or "e" in p or "E" in p
                  else int(p) for p in parts]
    elif "." not in run and "e" not in run and "E" not in run:
        values = list(map(int, parts))
    else:
        values = [float(p) if "." in p or "e" in p or "E" in p else int(p) for p in parts]
    # 1e999 reads as inf, and a 310-digit integer overflows every later float(): neither is a number
    # a player can use. max/min run in C; both bounds hold for ints and floats alike.
    if values and (max(values) > _FLOAT_MAX or min(values) < -_FLOAT_MAX):
        raise ValueError("number out of range")
    return values


_FLOAT_MAX = 1.7976931348623157e308


def unescape(token: str) -> str:
    """'"a \\"b\\" \\\\"' -> 'a "b" \\': a backslash keeps the next character as is."""
    body = token[1:-1]
    return _UNESCAPE.sub(r"\1", body) if "\\" in body else body


def _span(file: str, first: Token, last: Token) -> Span:
    return Span(file, first.line, first.column, last.end_line, last.end_column - 1)


# ---------------------------------------------------------------- tree building

@v_args(inline=True)
class _Builder(Transformer):
    """Parser callbacks: each grammar rule's children straight into scene objects."""

    file = "<memory>"
    warnings: list = []  # the parse in progress's warnings (parse_vrml sets a fresh list)

    def start(self, *items):
        return list(items)

    def node(self, type_tok, *rest):
        node = Node(str(type_tok), span=_span(self.file, type_tok, rest[-1]))
        fields = node.fields
        for item in rest[:-1]:
            kind = type(item)
            if kind is tuple:
                name, value = item
                key = str(name)
                if key in fields:  # browsers take the last value; say so, and where
                    self.warnings.append(warning(
                        f"field '{key}' given twice in this {node.type}: the second value is used",
                        _span(self.file, name, name)))
                    del fields[key]
                fields[key] = value
            elif kind is FieldDecl:
                node.interface.append(item)
            else:
                node.inner.append(item)
        if node.inner:  # declarations first: they are in scope for the whole body
            node.inner.sort(key=lambda st: type(st) not in (Proto, ExternProto))
        return node

    def def_node(self, name, node):
        node.def_name = str(name)
        return node

    def use(self, name):
        return Use(str(name), span=_span(self.file, name, name))

    def field(self, name, value):
        return (name, value)

    def null(self):
        return None

    def is_ref(self, name):
        return IS(str(name), span=_span(self.file, name, name))

    def scalars(self, *toks):
        return Values(self._scalars(toks), False)

    def mf(self, lsqb, *items):
        if not items:
            return Values([], True)
        if all(isinstance(i, Token) for i in items):
            return Values(self._scalars(items), True)
        for i in items:
            if isinstance(i, Token):
                raise fail("this list mixes nodes and values", _span(self.file, i, i),
                           hint=f"the list opened at {lsqb.line}:{lsqb.column}")
        return NodeList(list(items), True)

    def _scalars(self, toks) -> list:
        out: list = []
        for t in toks:
            kind = t.type
            if kind == "NUMRUN":
                try:
                    out += numbers(t)
                except ValueError:
                    raise fail("number out of range", _span(self.file, t, t)) from None
            elif kind == "STRING":
                out.append(unescape(t))
            else:
                out.append(kind == "TRUE")
        return out

    def event_access(self, tok):
        return str(tok)

    field_access = event_access

    def field_decl(self, access, ftype, name, value=None):  # events: no value, or an IS
        return FieldDecl(access, str(ftype), str(name), value, span=_span(self.file, ftype, name))

    event_decl = extern_decl = field_decl

    def proto(self, name, *rest):
        interface = [x for x in rest if type(x) is FieldDecl]
        body = [x for x in rest if not isinstance(x, (FieldDecl, Token))]
        return Proto(str(name), interface, body, span=_span(self.file, name, rest[-1]))

    def externproto(self, name, *rest):
        interface = [x for x in rest if type(x) is FieldDecl]
        urls = [unescape(t) for t in rest if isinstance(t, Token) and t.type == "STRING"]
        return ExternProto(str(name), interface, urls, span=_span(self.file, name, name))

    def route(self, keyword, a, b, c, d):
        return Route(str(a), str(b), str(c), str(d), span=_span(self.file, keyword, d))

    def import_stmt(self, node, exported, local=None):
        text = f"{node}.{exported}" + (f" AS {local}" if local else "")
        return Import("IMPORT", text, span=_span(self.file, node, local or exported))

    def export_stmt(self, node, name=None):
        text = str(node) + (f" AS {name}" if name else "")
        return Import("EXPORT", text, span=_span(self.file, node, name or node))

    def profile(self, name):
        return ("PROFILE", str(name), _span(self.file, name, name))

    def component(self, name, *rest):
        text = str(name) + "".join(str(t) for t in rest)
        span = _span(self.file, name, rest[-1] if rest else name)
        comp, _, level = text.partition(":")
        if not comp or not level.isdigit():
            raise fail(f"COMPONENT needs 'name:level', not '{text}'", span)
        return ("COMPONENT", (comp, int(level)), span)

    def unit(self, category, name, factor):
        return Import("UNIT", f"{category} {name} {factor}", span=_span(self.file, category, factor))

    def meta(self, key, value):
        return ("META", (unescape(key), unescape(value)), _span(self.file, key, value))


_BUILDER = _Builder()
_PARSER: Lark | None = None


def _parser() -> Lark:
    global _PARSER
    if _PARSER is None:
        _PARSER = Lark(GRAMMAR.read_text(encoding="utf-8"), parser="lalr", lexer="contextual",
                       transformer=_BUILDER, maybe_placeholders=False, cache=True)
    return _PARSER


# ---------------------------------------------------------------- USE resolution

class _Scope:
    """One DEF name space: the file, or one PROTO body."""

    def __init__(self, in_proto: bool = False, proto: str | None = None, outer: "_Scope | None" = None) -> None:
        self.in_proto = in_proto  # IS is only meaningful inside a PROTO body
        self.proto = proto  # the PROTO whose body this is (None: the file)
        self.outer = outer  # the scope the PROTO is declared in: its names are NOT visible here
        self.defs: dict[str, Node] = {}
        self.open: set[str] = set()  # DEF names of the nodes being walked (a USE of one is a cycle)


def resolve_uses(scene: Scene) -> Scene:
    """Link every USE (in place) to the most recent DEF of its name; a USE with none is a StepError."""
    _Linker(scene).statements(scene.statements, _Scope(), {})
    return scene


class _Linker:
    def __init__(self, scene: Scene) -> None:
        self.scene = scene

    def statements(self, stmts: list, scope: _Scope, protos: dict) -> None:
        for st in stmts:
            kind = type(st)
            if kind is Node:
                self.node(st, scope, protos)
            elif kind is Use:
                self.use(st, scope)
            elif kind is Proto:
                protos[st.name] = {d.name: d.type for d in st.interface}
                body_scope = _Scope(in_proto=True, proto=st.name, outer=scope)
                self.decls(st.interface, body_scope, protos)
                self.statements(st.body, body_scope, dict(protos))
            elif kind is ExternProto:
                protos[st.name] = {d.name: d.type for d in st.interface}

    def decls(self, decls: list[FieldDecl], scope: _Scope, protos: dict) -> None:
        for d in decls:
            d.default = self.value(d.default, scope, protos, d.type == "MFNode")

    def node(self, node: Node, scope: _Scope, protos: dict) -> None:
        name = node.def_name
        if name:
            scope.open.add(name)
        if node.inner:  # PROTOs declared in a body are in scope for that subtree
            protos = dict(protos)
            self.statements(node.inner, scope, protos)
        types = protos.get(node.type)
        self.decls(node.interface, scope, protos)
        fields = node.fields
        for key, value in fields.items():
            if type(value) is not Values or not value.items:  # scalar data needs no linking
                mf = types.get(key) == "MFNode" if types is not None else key in MFNODE_FIELDS
                fields[key] = self.value(value, scope, protos, mf)
        if name:
            scope.open.discard(name)
            scope.defs[name] = node

    def value(self, value, scope: _Scope, protos: dict, mf: bool):
        kind = type(value)
        if kind is Node:
            self.node(value, scope, protos)
        elif kind is Use:
            self.use(value, scope)
        elif kind is NodeList:
            for item in value.nodes:
                self.node(item, scope, protos) if type(item) is Node else self.use(item, scope)
            return value
        elif kind is Values and mf and not value.items:
            return NodeList([], value.bracketed)
        elif kind is IS and not scope.in_proto:
            raise fail(f"IS {value.name} outside a PROTO body", value.span)
        else:
            return value
        return NodeList([value], False) if mf else value

    def use(self, use: Use, scope: _Scope) -> None:
        target = scope.defs.get(use.name)
        if target is not None:
            use.node = target
            return
        if use.name in scope.open:
            raise fail(f"USE '{use.name}' inside the node it names would make a cycle", use.span)
        if scope.proto is not None:
            raise self._unknown_in_proto(use, scope)
        later = next((n for n in self.scene.nodes() if n.def_name == use.name), None)
        if later is not None and later.span is not None:
            raise fail(f"USE '{use.name}' comes before its DEF (line {later.span.line})", use.span)
        raise fail(f"USE of unknown node name '{use.name}'{did_you_mean(use.name, scope.defs)}",
                   use.span)

    def _unknown_in_proto(self, use: Use, scope: _Scope):
        """A failed USE in a PROTO body: the body is its own DEF/USE name space (VRML97 and X3D alike)."""
        outside = scope.outer
        while outside is not None and use.name not in outside.defs:
            outside = outside.outer
        where = f"in the body of PROTO '{scope.proto}'"
        if outside is not None:
            node = outside.defs[use.name]
            line = f" (line {node.span.line})" if node.span is not None else ""
            return fail(f"USE '{use.name}' {where}: '{use.name}' is DEF'd outside it{line}, and a "
                        "PROTO body has its own DEF/USE names", use.span,
                        hint="DEF the node inside the PROTO body, or pass it in through an SFNode field")
        return fail(f"USE of unknown node name '{use.name}' {where} (its own DEF/USE name space)"
                    f"{did_you_mean(use.name, scope.defs)}", use.span)
