"""A scene and a rule saying which nodes go in; the scene without them (and without the USEs and ROUTEs that named them) out.

`strip_animation` is `--strip-animation`: it removes TimeSensors,
interpolators, sequencers, triggers and other event utilities, HAnimMotion,
Script nodes and every ROUTE (top-level or written inside a node). Scripts go
too because with no ROUTE left they are inert, and their SFNode fields often
USE the TimeSensors just removed (nancy's walk script does), which would leave
the file broken. A Group left empty by the removal goes as well (nancy keeps
its clips in such Groups). PROTO bodies are left alone: they define node
types, not this avatar's animation.

`remove_nodes` is the general form the encoding conversions use to drop
nodes a target lacks.
"""

from __future__ import annotations

from collections import Counter
from typing import Callable

from ..avatar.scene import Node, NodeList, Route, Scene, Use

_EXACT = frozenset({
    "TimeSensor", "Script", "HAnimMotion", "EaseInEaseOut", "BooleanFilter", "BooleanToggle",
})
_SUFFIXES = ("Interpolator", "Sequencer", "Trigger", "Chaser", "Damper")


def is_animation_node(node: Node) -> bool:
    return node.type in _EXACT or node.type.endswith(_SUFFIXES)


def strip_animation(scene: Scene) -> Counter:
    """Remove the scene's own animation in place; returns what was removed, by node type ("ROUTE" too)."""
    remover = _Remover(is_animation_node, prune_groups=True)
    remover.run(scene)
    remover.removed["ROUTE"] += remover.drop_routes(scene, every=True)
    return remover.removed


def remove_nodes(scene: Scene, predicate: Callable[[Node], bool]) -> Counter:
    """Remove every node for which `predicate` holds, their USEs, and ROUTEs naming them."""
    remover = _Remover(predicate, prune_groups=False)
    remover.run(scene)
    dangling = remover.drop_routes(scene, every=False)
    if dangling:
        remover.removed["ROUTE"] += dangling
    return remover.removed


def drop_dangling_routes(scene: Scene) -> int:
    """Remove ROUTEs whose nodes are not DEF'd in the scene graph; returns how many."""
    return _Remover(lambda n: False, prune_groups=False).drop_routes(scene, every=False)


class _Remover:
    def __init__(self, predicate: Callable[[Node], bool], prune_groups: bool) -> None:
        self.predicate = predicate
        self.prune_groups = prune_groups
        self.removed: Counter = Counter()
        self.gone: set[str] = set()  # DEF names of removed nodes, so their USEs go too

    def run(self, scene: Scene) -> None:
        scene.statements = [st for st in scene.statements
                            if not (isinstance(st, (Node, Use)) and self.drops(st))]

    def drops(self, item: Node | Use) -> bool:
        """True when `item` is to be removed; cleans its subtree otherwise (in document order)."""
        if isinstance(item, Use):
            return item.name in self.gone
        if self.predicate(item):
            self._forget(item)
            return True
        emptied = False
        for name, value in list(item.fields.items()):
            if isinstance(value, NodeList):
                before = len(value.nodes)
                value.nodes = [n for n in value.nodes if not self.drops(n)]
                emptied |= before > 0 and not value.nodes
            elif isinstance(value, (Node, Use)) and self.drops(value):
                del item.fields[name]
        if self.prune_groups and emptied and item.type == "Group" and not any(item.child_nodes()):
            self._forget(item)
            return True
        return False

    def _forget(self, item: Node) -> None:
        self.removed[item.type] += 1
        if item.def_name:
            self.gone.add(item.def_name)

    def drop_routes(self, scene: Scene, every: bool) -> int:
        """Remove all ROUTEs (every=True) or those naming a node not in the scene graph."""
        defined = set() if every else {n.def_name for n in scene.nodes() if n.def_name}

        def keep(st) -> bool:
            return not isinstance(st, Route) or (
                not every and st.from_node in defined and st.to_node in defined)

        before = sum(isinstance(st, Route) for st in scene.statements)
        scene.statements = [st for st in scene.statements if keep(st)]
        count = before - sum(isinstance(st, Route) for st in scene.statements)
        for node in scene.nodes():
            if node.inner:
                kept = [st for st in node.inner if keep(st)]
                count += len(node.inner) - len(kept)
                node.inner = kept
        return count
