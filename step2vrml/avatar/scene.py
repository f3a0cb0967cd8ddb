"""The scene tree: what the VRML97, ClassicVRML and X3D readers produce and the writers consume.

The tree is encoding-neutral and untyped at the value level: a field holds
either nodes or a flat list of scalars, exactly as written, so that any file
(with nodes and PROTOs we do not know) can be read and written back without
loss. Typed views (an SFVec3f as three floats) are taken by the code that
knows the field's type (`fieldtypes.py`, the humanoid model, the emitters).

Equality (`==`) compares structure and values, not source positions, so a
round trip "parse, write, parse" can be checked with one assertion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Literal, Union

from ..diagnostics import Diagnostic, Span

Scalar = Union[bool, int, float, str]


@dataclass
class Values:
    """Scalar field data as written: `center 0 1 0` -> Values([0, 1, 0]).

    `bracketed` records `[ ... ]` so MF fields with one value round-trip;
    ints stay ints (hex written back in decimal), strings are unescaped.
    """

    items: list[Scalar]
    bracketed: bool = False

    def floats(self) -> list[float]:
        return [float(v) for v in self.items]


@dataclass
class Use:
    """`USE name`; `node` is filled in by the reader with the DEF'd node."""

    name: str
    span: Span | None = field(default=None, compare=False, repr=False)
    node: "Node | None" = field(default=None, compare=False, repr=False)


@dataclass
class IS:
    """`field IS protoField` inside a PROTO body."""

    name: str
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass
class NodeList:
    """MFNode value `[ A B USE C ]` (bracketed=False for a single unbracketed node)."""

    nodes: list["Node | Use"]
    bracketed: bool = True


# SFNode NULL is None.
Value = Union["Node", Use, None, NodeList, Values, IS]


@dataclass(eq=False)
class Node:
    """One node: `DEF name Type { field value ... }` or `<Type DEF=... field='...'>`.

    `fields` keeps the source order. `container_field` is X3D's explicit
    containerField attribute (None when the default applies or in VRML).
    `is_map` holds X3D `<IS><connect nodeField= protoField=/></IS>` pairs too,
    so both encodings express PROTO bodies the same way (fields valued `IS`).
    """

    type: str
    fields: dict[str, Value] = field(default_factory=dict)
    def_name: str | None = None
    span: Span | None = None
    container_field: str | None = None
    # Script and PROTO-style interface declarations inside a node (Script, X3D ProtoInstance uses fields).
    interface: list["FieldDecl"] = field(default_factory=list)
    # ROUTE / PROTO statements written inside this node's body (VRML97 allows it), in order.
    inner: list["Statement"] = field(default_factory=list)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Node):
            return NotImplemented
        return (
            self.type == other.type
            and self.def_name == other.def_name
            and self.fields == other.fields
            and self.interface == other.interface
            and self.inner == other.inner
        )

    __hash__ = object.__hash__

    def get(self, name: str, default: Value = None) -> Value:
        return self.fields.get(name, default)

    def child_nodes(self) -> Iterator["Node | Use"]:
        """Every node directly in any of this node's fields, in field order."""
        for value in self.fields.values():
            if isinstance(value, (Node, Use)):
                yield value
            elif isinstance(value, NodeList):
                yield from value.nodes

    def walk(self) -> Iterator["Node"]:
        """This node and every node below it (USE references are not followed)."""
        yield self
        for child in self.child_nodes():
            if isinstance(child, Node):
                yield from child.walk()


AccessType = Literal[
    "field", "exposedField", "eventIn", "eventOut",  # VRML97
    "initializeOnly", "inputOutput", "inputOnly", "outputOnly",  # X3D
]


@dataclass
class FieldDecl:
    """One interface declaration of a PROTO, EXTERNPROTO or Script."""

    access: AccessType
    type: str  # "SFVec3f", "MFNode", ...
    name: str
    default: Value = None  # None for events and EXTERNPROTO
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass
class Proto:
    """`PROTO Name [ interface ] { body }`."""

    name: str
    interface: list[FieldDecl]
    body: list["Statement"]
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass
class ExternProto:
    """`EXTERNPROTO Name [ interface ] "url" | [ urls ]`."""

    name: str
    interface: list[FieldDecl]
    urls: list[str]
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass
class Route:
    """`ROUTE from_node.from_field TO to_node.to_field`."""

    from_node: str
    from_field: str
    to_node: str
    to_field: str
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass
class Import:
    """X3D `IMPORT inline.exported AS local`, `EXPORT local AS name`, `UNIT category name factor` (kept, not interpreted)."""

    keyword: Literal["IMPORT", "EXPORT", "UNIT"]
    text: str
    span: Span | None = field(default=None, compare=False, repr=False)


Statement = Union[Node, Use, Proto, ExternProto, Route, Import]

Encoding = Literal["vrml97", "x3dv", "x3d"]


@dataclass
class Scene:
    """A whole file: header facts plus the top-level statements in order."""

    encoding: Encoding
    statements: list[Statement] = field(default_factory=list)
    filename: str = "<memory>"
    # '#VRML V2.0 utf8' / '#X3D V4.0 utf8' (the part up to the encoding word; trailing text dropped)
    header: str = ""
    # X3D only: version '4.0', PROFILE, COMPONENT name -> level, META name -> content, UNIT lines
    version: str | None = None
    profile: str | None = None
    components: list[tuple[str, int]] = field(default_factory=list)
    meta: list[tuple[str, str]] = field(default_factory=list)
    # what the readers read past, as browsers do (a field given twice, a misplaced statement, an
    # Inline skipped: avatar/inline.py), located; not part of the scene's meaning
    warnings: list[Diagnostic] = field(default_factory=list)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scene):
            return NotImplemented
        return (
            self.encoding == other.encoding
            and self.statements == other.statements
            and self.profile == other.profile
            and self.components == other.components
            and self.meta == other.meta
        )

    def nodes(self) -> Iterator[Node]:
        """Every node in the scene graph (not inside PROTO bodies), depth first."""
        for st in self.statements:
            if isinstance(st, Node):
                yield from st.walk()

    def protos(self) -> dict[str, "Proto | ExternProto"]:
        return {st.name: st for st in self.statements if isinstance(st, (Proto, ExternProto))}

    def routes(self) -> list[Route]:
        return [st for st in self.statements if isinstance(st, Route)]

    def defs(self) -> dict[str, Node]:
        """DEF name -> node over the whole scene graph (the last DEF of a name wins, as in VRML)."""
        return {n.def_name: n for n in self.nodes() if n.def_name}


def unique_name(base: str, taken: set[str]) -> str:
    """`base`, or `base_2`, `base_3`... whichever is not in `taken`; added to `taken`."""
    name, n = base, 1
    while name in taken:
        n += 1
        name = f"{base}_{n}"
    taken.add(name)
    return name
