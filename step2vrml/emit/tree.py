"""Scene-tree edits the emitters share: a scene in, found or replaced nodes and consistent DEF/USE order out."""

from __future__ import annotations

from typing import Iterator

from ..avatar.scene import Node, NodeList, Scene, Use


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
