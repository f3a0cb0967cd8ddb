"""Parsed VRML statements in, the nodes, USEs, ROUTEs and DEF names they hold (or a private copy of them) out.

The walkers the Inline resolver and URL relocation share: each goes through node
fields, PROTO interfaces and a node's inner statements, in file order.
"""

from __future__ import annotations

import copy

from .scene import (
    IS,
    ExternProto,
    FieldDecl,
    Import,
    Node,
    NodeList,
    Proto,
    Route,
    Use,
    Values,
)


def everything(stmts: list):
    """Every Node, Proto and ExternProto of the statements, PROTO bodies and node bodies included."""
    for st in stmts:
        kind = type(st)
        if kind is Proto:
            yield st
            for d in st.interface:
                yield from value_nodes(d.default)
            yield from everything(st.body)
        elif kind is ExternProto:
            yield st
        elif kind is Node:
            yield from value_nodes(st)


def value_nodes(value):
    if type(value) is Node:
        yield value
        for d in value.interface:
            yield from value_nodes(d.default)
        for v in value.fields.values():
            yield from value_nodes(v)
        yield from everything(value.inner)
    elif type(value) is NodeList:
        for n in value.nodes:
            yield from value_nodes(n)


def copy_statements(stmts: list) -> list:
    """A private copy of parsed statements (nodes, values, PROTOs, ROUTEs, IMPORTs); spans and scalars are shared."""
    out = []
    for st in stmts:
        kind = type(st)
        if kind is Node or kind is Use:
            out.append(copy_value(st))
        elif kind is Proto:
            out.append(Proto(st.name, [copy_decl(d) for d in st.interface], copy_statements(st.body), st.span))
        elif kind is ExternProto:
            out.append(ExternProto(st.name, [copy_decl(d) for d in st.interface], list(st.urls), st.span))
        elif kind is Route:
            out.append(Route(st.from_node, st.from_field, st.to_node, st.to_field, st.span))
        elif kind is Import:
            out.append(Import(st.keyword, st.text, st.span))
        else:
            out.append(copy.deepcopy(st))
    return out


def copy_decl(d: FieldDecl) -> FieldDecl:
    return FieldDecl(d.access, d.type, d.name, copy_value(d.default), d.span)


def copy_value(value):
    kind = type(value)
    if kind is Node:
        new = Node(value.type, {k: copy_value(v) for k, v in value.fields.items()}, value.def_name,
                   value.span, value.container_field)
        new.interface = [copy_decl(d) for d in value.interface]
        new.inner = copy_statements(value.inner)
        return new
    if kind is Use:
        return Use(value.name, value.span)
    if kind is NodeList:
        return NodeList([copy_value(n) for n in value.nodes], value.bracketed)
    if kind is Values:
        return Values(list(value.items), value.bracketed)
    if kind is IS:
        return IS(value.name, value.span)
    return value


def exports(stmts: list) -> dict[str, str]:
    """`EXPORT local AS name` statements as {name: local}."""
    out = {}
    for st in stmts:
        if type(st) is Import and st.keyword == "EXPORT":
            local, _, name = (part.strip() for part in st.text.partition(" AS "))
            out[name or local] = local
    return out


def nodes_and_uses(stmts: list):
    """Every Node and Use of the scene graph (PROTO bodies are their own name scope), in order."""
    for st in stmts:
        if type(st) is Use:
            yield st
        elif type(st) is Node:
            yield from walk(st)


def walk(node: Node):
    yield node
    for d in node.interface:
        yield from value_items(d.default)
    for value in node.fields.values():
        yield from value_items(value)
    yield from nodes_and_uses(node.inner)


def value_items(value):
    if type(value) is Node:
        yield from walk(value)
    elif type(value) is Use:
        yield value
    elif type(value) is NodeList:
        for n in value.nodes:
            yield from walk(n) if type(n) is Node else (n,)


def routes(stmts: list):
    for st in stmts:
        if type(st) is Route:
            yield st
        elif type(st) is Node:
            for n in walk(st):
                if type(n) is Node:
                    yield from (r for r in n.inner if type(r) is Route)


def def_names(stmts: list) -> set[str]:
    return {n.def_name for n in nodes_and_uses(stmts) if type(n) is Node and n.def_name}
