"""An X3DOM-bound scene (or its XML element) in; the same with only the node types and fields X3DOM knows, and no script-bearing urls, out.

The X3DOM page, the gallery pages and the author page put the scene into an
HTML document, where an element the HTML parser knows (`img`, `svg`,
`iframe`, `script`) or an `on*` attribute runs script. So the X3DOM output
is allow-listed, never deny-listed: element names are X3DOM 1.8.3's
concrete node types (`_x3domnodes.py`, generated from x3dom.js by
tools/gen_x3dom_nodes.py) plus ROUTE; attributes are that type's X3DOM
fields plus DEF, USE, containerField (and the `id` the emitter adds after
this filter). Text content is dropped (in HTML a CDATA section is a bogus
comment that ends at the first `>`, so text could smuggle markup), and so
are comments and processing instructions. Urls (url, backUrl, ...) keep only
relative, http: and https: references: an Anchor's `javascript:` url would
run on a click. What goes is reported as one warning, counted per node type.
"""

from __future__ import annotations

import re
from collections import Counter

from ..avatar.prewritten import PLACEHOLDER
from ..avatar.scene import Scene, Values
from ..diagnostics import Diagnostic, warning
from ._x3domnodes import NODES
from .strip import remove_nodes

FIELDS: dict[str, frozenset[str]] = {name: frozenset(fields.split()) for name, fields in NODES.items()}
FIELDS["ROUTE"] = frozenset({"fromNode", "fromField", "toNode", "toField"})
COMMON = frozenset({"DEF", "USE", "containerField"})
_SCHEME = re.compile(r"^\s*([A-Za-z][A-Za-z0-9+.\-]*):")
_SAFE_SCHEMES = frozenset({"http", "https"})
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def is_safe_url(url: str) -> bool:
    """A relative reference or an http(s) url (not javascript:, data:, file:, ...)."""
    # As a browser's URL parser reads it: tabs and newlines anywhere vanish ("java\tscript:"),
    # leading controls and spaces too.
    cleaned = re.sub(r"[\t\n\r]", "", url).lstrip("".join(map(chr, range(0x21))))
    m = _SCHEME.match(cleaned)
    if m is None:
        return ":" not in cleaned.split("/", 1)[0]  # "x:y" with an odd scheme is not relative either
    return m.group(1).lower() in _SAFE_SCHEMES


def allow_list() -> dict[str, list[str]]:
    """{element name: [attribute names]} for pages that build the scene with DOM calls (the author page)."""
    return {tag: sorted(fields | COMMON | {"id"}) for tag, fields in FIELDS.items()}


def filter_scene(scene: Scene, warnings: list[Diagnostic]) -> None:
    """Remove (in place) nodes X3DOM does not know, with their USEs and ROUTEs, fields it does not know, and unsafe urls."""
    lost: Counter = Counter()
    dropped = remove_nodes(scene, lambda n: n.type not in FIELDS)
    dropped.pop("ROUTE", None)
    for node in scene.nodes():
        known = FIELDS[node.type]
        for name in [f for f in node.fields if f not in known]:
            del node.fields[name]
            lost[f"{node.type}.{name}"] += 1
        if node.interface:
            lost[f"{node.type} (field declarations)"] += 1
            node.interface = []
        for name, value in node.fields.items():
            if name.lower().endswith("url") and isinstance(value, Values):
                kept = [u for u in value.items if not isinstance(u, str) or is_safe_url(u)]
                if len(kept) != len(value.items):
                    lost[f"{node.type}.{name} (non-http urls)"] += len(value.items) - len(kept)
                    value.items = kept
    _report(warnings, dropped, lost)


def filter_element(root, warnings: list[Diagnostic] | None = None) -> None:
    """Make an lxml element tree X3DOM-safe in place: the last word before the markup reaches a page."""
    lost: Counter = Counter()
    for el in list(root.iter()):
        if el is not root and el.getparent() is None:
            continue  # inside a subtree removed already
        tag = el.tag if isinstance(el.tag, str) else None
        if tag == PLACEHOLDER:
            continue  # an avatar's text, filtered when it was written (emit/avatar_text.py)
        if tag not in FIELDS:
            lost[tag or "comment"] += 1
            _remove(el)
            continue
        allowed = FIELDS[tag] | COMMON
        for key in list(el.attrib):
            if key not in allowed or (key == "containerField" and not _NAME.match(el.attrib[key])):
                del el.attrib[key]
                lost[f"{tag}.{key}"] += 1
        if el.text is not None and el.text.strip():
            lost[f"{tag} (text)"] += 1
        el.text = None
        if el is not root:
            el.tail = None
    if warnings is not None and lost:
        _report(warnings, Counter(), lost)


def _remove(el) -> None:
    parent = el.getparent()
    if parent is not None:
        parent.remove(el)  # lxml keeps the tail with the element; text is dropped anyway


def _report(warnings: list[Diagnostic], dropped: Counter, lost: Counter) -> None:
    if dropped:
        listed = ", ".join(f"{k} ({v})" if v > 1 else k for k, v in sorted(dropped.items()))
        warnings.append(warning(f"X3DOM does not know the node type(s) {listed}: left out of the page"))
    if lost:
        listed = ", ".join(f"{k} ({v})" if v > 1 else k for k, v in sorted(lost.items()))
        warnings.append(warning(f"X3DOM does not know {listed}: left out of the page"))
