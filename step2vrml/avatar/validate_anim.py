"""A scene tree in, the findings about its animation out: ROUTE endpoints and types, interpolator keys and values, TimeSensors.

A ROUTE's source must be an output event (an outputOnly/eventOut field, or
`x` / `x_changed` of an inputOutput/exposedField `x`) and its destination an
input event (inputOnly/eventIn, or `x` / `set_x` of an inputOutput `x`), both
of the same field type. Field tables come from the node's PROTO interface when
the file declares one, else from `fieldtypes` (X3D 4.0 nodes and the H-Anim 1.1
PROTO fields); ROUTEs touching nodes of unknown types, or names brought in by
IMPORT, are not checked. ROUTEs inside PROTO bodies are not checked either:
they live in the body's own name scope. Interpolator keys must not decrease
and, for an interpolator a TimeSensor drives, lie in [0, 1]; one driven by
another node (a ScalarInterpolator warping time: `--clocks shared`) has that
node's values as keys, in any interval.
"""

from __future__ import annotations

import math

from ..diagnostics import did_you_mean
from .fieldtypes import SF_WIDTH, node_fields, single_type
from .scene import Import, Node, Route, Scene, Values
from .validate_hanim import Fields, Findings

_OUT = ("outputOnly", "inputOutput")
_IN = ("inputOnly", "inputOutput")
# interpolators whose keyValue holds a whole set of values (one per vertex) for each key
_PER_KEY_SETS = {"CoordinateInterpolator", "CoordinateInterpolator2D", "NormalInterpolator"}
AXIS_TOLERANCE = 0.005  # axes written with 3 decimals per component are within 0.001 of unit length


def check_animation(scene: Scene, fields: Fields, out: Findings) -> None:
    """ROUTEs, interpolators and TimeSensors of the whole scene graph."""
    defs = scene.defs()
    imported = _imported_names(scene)
    routes = _routes(scene)
    for route in routes:
        _check_route(route, defs, imported, fields, out)
    # keys of an interpolator whose set_fraction comes from another node than a TimeSensor (a clock
    # ScalarInterpolator warping time, emit/animation_nodes.py) are that node's values, in any interval
    warped = {r.to_node for r in routes if r.to_field == "set_fraction" and r.from_node in defs
              and defs[r.from_node].type != "TimeSensor"}
    for node in scene.nodes():
        if node.type.endswith(("Interpolator", "Sequencer")) and node.type not in fields.protos:
            _check_keys(node, fields, out, node.def_name in warped)
        elif node.type == "TimeSensor":
            interval = fields.numbers(node, "cycleInterval")
            if interval and interval[0] <= 0:
                out.error(f"TimeSensor '{node.def_name or ''}' has cycleInterval {interval[0]:g}; "
                          "it must be greater than 0", node.span)


def _routes(scene: Scene) -> list[Route]:
    """Top-level ROUTEs and those written inside node bodies, in file order."""
    routes = [st for st in scene.statements if isinstance(st, Route)]
    for node in scene.nodes():
        routes.extend(st for st in node.inner if isinstance(st, Route))
    return routes


def _imported_names(scene: Scene) -> set[str]:
    names = set()
    for st in scene.statements:
        if isinstance(st, Import) and st.keyword == "IMPORT":
            head, _, alias = st.text.partition(" AS ")
            names.add(alias.strip() or head.split(".")[-1])
    return names


# ---------------------------------------------------------------- ROUTEs

def _check_route(route: Route, defs: dict[str, Node], imported: set[str], fields: Fields,
                 out: Findings) -> None:
    ends = []
    for role, node_name, event, direction in (("source", route.from_node, route.from_field, _OUT),
                                               ("destination", route.to_node, route.to_field, _IN)):
        node = defs.get(node_name)
        if node is None:
            if node_name not in imported:
                out.error(f"ROUTE {role} node '{node_name}' is not defined"
                          f"{did_you_mean(node_name, defs)}", route.span)
            return
        table = fields.interface(node)
        if table is None:
            return  # a node type nobody declared: its fields are unknown
        ftype, problem = _event(table, event, direction)
        if problem:
            out.error(f"ROUTE {role} '{node_name}.{event}': {node.type} {problem}", route.span)
            return
        ends.append(ftype)
    if ends[0] != ends[1]:
        out.error(f"ROUTE from '{route.from_node}.{route.from_field}' ({ends[0]}) to "
                  f"'{route.to_node}.{route.to_field}' ({ends[1]}): the field types differ", route.span)


def _event(table: dict[str, tuple[str, str]], event: str,
           direction: tuple[str, str]) -> tuple[str, str | None]:
    """(field type, None) for a valid event of that direction, or (\"\", why not)."""
    sending = direction is _OUT
    spec = table.get(event)
    if spec is not None:
        if spec[1] in direction:
            return spec[0], None
        kind = {"initializeOnly": "a field that takes no events", "inputOnly": "an input event",
                "outputOnly": "an output event"}[spec[1]]
        return "", f"'{event}' is {kind}, so a ROUTE cannot {'send from' if sending else 'send to'} it"
    affix = ("", "_changed") if sending else ("set_", "")
    base = event[len(affix[0]): len(event) - len(affix[1]) or None]
    if event.startswith(affix[0]) and event.endswith(affix[1]) and event != base:
        spec = table.get(base)
        if spec is not None and spec[1] == "inputOutput":
            return spec[0], None
    names = [n for n, (_, a) in table.items() if a in direction]
    names += [affix[0] + n + affix[1] for n, (_, a) in table.items() if a == "inputOutput"]
    what = "output" if sending else "input"
    return "", f"has no {what} event '{event}'{did_you_mean(event, names)}"


# ---------------------------------------------------------------- interpolators

def _check_keys(node: Node, fields: Fields, out: Findings, warped: bool = False) -> None:
    table = node_fields(node.type)
    if "key" not in table or "keyValue" not in table:
        return
    label = f"{node.type} '{node.def_name}'" if node.def_name else node.type
    keys = fields.numbers(node, "key") or []
    values = _scalars(fields.value(node, "keyValue"))
    value_type = single_type(table["keyValue"][0])
    width = SF_WIDTH.get(value_type) or 1
    if len(values) % width:
        out.error(f"{label}: keyValue has {len(values)} numbers, not a whole number of {value_type} "
                  f"values ({width} numbers each)", node.span)
        return
    count = len(values) // width
    if node.type in _PER_KEY_SETS:
        if keys and count % len(keys):
            out.error(f"{label}: {count} keyValues do not split evenly over {len(keys)} keys", node.span)
    elif count != len(keys):
        out.error(f"{label}: {len(keys)} key{'s' if len(keys) != 1 else ''} but {count} "
                  f"keyValue{'s' if count != 1 else ''} (one value per key)", node.span)
    _check_key_order(label, node, keys, out, warped)
    if value_type == "SFRotation":
        _check_axes(label, node, values, out)


def _scalars(value) -> list:
    return list(value.items) if isinstance(value, Values) else []


def _check_key_order(label: str, node: Node, keys: list[float], out: Findings, warped: bool = False) -> None:
    outside = None if warped else next((k for k in keys if not 0.0 <= k <= 1.0), None)
    if outside is not None:
        out.error(f"{label}: key {outside:g} is outside [0, 1] (keys are TimeSensor fractions)", node.span)
    for i in range(1, len(keys)):
        if keys[i] < keys[i - 1]:
            out.error(f"{label}: keys decrease at key {i + 1} ({keys[i]:g} after {keys[i - 1]:g}); "
                      "keys must be non-decreasing", node.span)
            break


def _check_axes(label: str, node: Node, values: list, out: Findings) -> None:
    """One finding per interpolator: how many rotation axes are not unit length, and the first one."""
    bad = []
    for i in range(0, len(values) - 3, 4):
        try:
            length = math.sqrt(sum(float(v) ** 2 for v in values[i:i + 3]))
        except (TypeError, ValueError):
            continue
        if abs(length - 1.0) > AXIS_TOLERANCE:
            bad.append((i // 4 + 1, values[i:i + 3], length))
    if bad:
        index, axis, length = bad[0]
        axis_text = " ".join(f"{float(v):g}" for v in axis)
        out.error(f"{label}: {len(bad)} of {len(values) // 4} rotation axes are not unit length "
                  f"(first: value {index}, axis {axis_text}, length {length:.4g})", node.span)
