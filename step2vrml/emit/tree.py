"""Scene-tree edits the emitters share: a scene in, a private copy, found or replaced nodes and consistent DEF/USE order out."""

from __future__ import annotations

import copy
from typing import Iterator

from ..avatar.scene import IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scene, Use, Values

Memo = dict[int, object]  # id(original) -> its copy, as copy.deepcopy keeps it


def clone_scene(scene: Scene, memo: Memo) -> Scene:
    """A copy of `scene` that shares nothing mutable with it; `memo` maps each copied object's id to its copy.

    The same result as `copy.deepcopy` (a node reached twice, by a USE or from
    two places, is copied once), several times faster because it knows the
    tree's types: spans are frozen and scalars immutable, so they are shared.
    """
    out = copy.copy(scene)
    out.statements = [clone(st, memo) for st in scene.statements]
    out.components = list(scene.components)
    out.meta = list(scene.meta)
    return out


def clone(item, memo: Memo):
    """A private copy of one tree item (node, value, statement); None stays None."""
    if item is None:
        return None
    done = memo.get(id(item))
    if done is not None:
        return done
    copier = _COPIERS.get(type(item))
    if copier is None:  # a type the tree does not normally hold: the generic copy, same memo
        return copy.deepcopy(item, memo)
    return copier(item, memo)


def _node(node: Node, memo: Memo) -> Node:
    out = Node(node.type, {}, node.def_name, node.span, node.container_field)
    memo[id(node)] = out  # before the fields: a USE below may lead back here
    out.fields = {name: clone(value, memo) for name, value in node.fields.items()}
    out.interface = [clone(d, memo) for d in node.interface]
    out.inner = [clone(st, memo) for st in node.inner]
    return out


def _remember(memo: Memo, original, made):
    memo[id(original)] = made
    return made


_COPIERS = {
    Node: _node,
    Values: lambda v, memo: _remember(memo, v, Values(list(v.items), v.bracketed)),
    NodeList: lambda v, memo: _remember(memo, v, NodeList([clone(n, memo) for n in v.nodes], v.bracketed)),
    Use: lambda u, memo: _remember(memo, u, Use(u.name, u.span, clone(u.node, memo))),
    IS: lambda v, memo: _remember(memo, v, IS(v.name, v.span)),
    FieldDecl: lambda d, memo: _remember(memo, d, FieldDecl(d.access, d.type, d.name,
                                                            clone(d.default, memo), d.span)),
    Proto: lambda p, memo: _remember(memo, p, Proto(p.name, [clone(d, memo) for d in p.interface],
                                                    [clone(st, memo) for st in p.body], p.span)),
    ExternProto: lambda p, memo: _remember(memo, p, ExternProto(p.name, [clone(d, memo) for d in p.interface],
                                                                list(p.urls), p.span)),
    Route: lambda r, memo: _remember(memo, r, Route(r.from_node, r.from_field, r.to_node, r.to_field, r.span)),
    Import: lambda i, memo: _remember(memo, i, Import(i.keyword, i.text, i.span)),
}


def slots(scene: Scene) -> Iterator[tuple[list | dict, int | str, Node | Use]]:
    """Every place a node sits, as (container, key, item), in document order.

    The container is the statement list, a NodeList's list or a node's field
    dict; `container[key] = other` puts `other` in that place.
    """
    for i, st in enumerate(scene.statements):
        if isinstance(st, (Node, Use)):
            yield scene.statements, i, st
            if isinstance(st, Node):
                yield from _node_slots(st)


def _node_slots(node: Node):
    for name, value in node.fields.items():
        if isinstance(value, (Node, Use)):
            yield node.fields, name, value
            if isinstance(value, Node):
                yield from _node_slots(value)
        elif isinstance(value, NodeList):
            for i, item in enumerate(value.nodes):
                yield value.nodes, i, item
                if isinstance(item, Node):
                    yield from _node_slots(item)


def find_def(scene: Scene, def_name: str) -> Node | None:
    """The node DEF'd `def_name` in the scene graph (the first one), or None."""
    for node in scene.nodes():
        if node.def_name == def_name:
            return node
    return None


def replace(scene: Scene, target: Node, replacement: Node) -> bool:
    """Put `replacement` where `target` (the very object) stands; False when it is not in the tree."""
    for container, key, item in slots(scene):
        if item is target:
            container[key] = replacement
            return True
    return False


def insert_after(scene: Scene, target: Node, nodes: list[Node]) -> bool:
    """Put `nodes` right after `target` among the top-level statements or in the `children` list it sits in.

    False when `target` stands anywhere else (an SFNode field, a Switch's
    choices, an LOD's levels): there a sibling would change what is shown.
    """
    lists = [scene.statements] + [n.fields["children"].nodes for n in scene.nodes()
                                  if isinstance(n.fields.get("children"), NodeList)]
    for items in lists:
        for i, item in enumerate(items):
            if item is target:
                items[i + 1:i + 1] = nodes
                return True
    return False


def relink(scene: Scene) -> int:
    """Make each DEF'd node's first appearance a full node and the later ones USEs.

    Conversions drop fields that held a node's DEF (an X3D skin, the
    Humanoid's `joints` list in X3DOM), which can leave a USE in front of
    the definition or without one. A USE seen before its node takes the node's
    place; the node met again later becomes a USE. Returns the number of fixes.
    """
    seen: set[int] = set()
    fixes = 0
    stack = [(scene.statements, i) for i in reversed(range(len(scene.statements)))]
    while stack:
        container, key = stack.pop()
        item = container[key]
        if isinstance(item, Use):
            node = item.node
            if node is None or id(node) in seen:
                continue
            container[key] = item = node  # the USE comes first now: it becomes the definition
            fixes += 1
        if not isinstance(item, Node):
            continue
        if item.def_name and id(item) in seen:
            container[key] = Use(item.def_name, node=item)
            fixes += 1
            continue
        seen.add(id(item))
        stack.extend(reversed(list(_child_keys(item))))
    return fixes


def _child_keys(node: Node):
    for name, value in node.fields.items():
        if isinstance(value, (Node, Use)):
            yield node.fields, name
        elif isinstance(value, NodeList):
            for i in range(len(value.nodes)):
                yield value.nodes, i
