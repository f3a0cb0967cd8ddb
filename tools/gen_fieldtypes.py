"""Generate step2vrml/avatar/_x3dfields.py (X3D 4.0 node field tables) from the `x3d` package and the X3D XSD.

    python tools/gen_fieldtypes.py [path/to/x3d-4.0.xsd]

Sources: the PyPI `x3d` package (x3d.py, the X3D Unified Object Model in
Python) gives every node's fields with type and access type and the node's
default containerField; it leaves out event-only fields (inputOnly,
outputOnly: set_fraction, value_changed, isActive, ...), so those come from the
XSD's appinfo annotations, walking each element's base types. The XSD also
tells which elements accept ROUTE/ProtoDeclare/IMPORT/EXPORT statements inside
them (grouping nodes), which the writer needs. The runtime never imports `x3d`
nor reads the XSD: it imports the generated module, which is committed.
"""

from __future__ import annotations

import contextlib
import inspect
import io
import sys
from pathlib import Path

from lxml import etree

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_XSD = ROOT.parent / "shared" / "x3d-schemas" / "x3d-4.0.xsd"
OUT = ROOT / "step2vrml" / "avatar" / "_x3dfields.py"
XS = "{http://www.w3.org/2001/XMLSchema}"

# x3d.py spells these Python-safe or keeps pseudo-fields for child statements.
RENAMED = {"class_": "class", "id_": "id", "style_": "style", "global_": "global"}
SKIPPED = {"DEF", "USE", "IS", "field", "fieldValue", "sourceCode"}
ACCESS_CODE = {"initializeOnly": "init", "inputOutput": "io", "inputOnly": "in", "outputOnly": "out"}
# X3D statements, not nodes: the reader and writer handle them by hand.
STATEMENTS = {
    "Comment", "component", "connect", "EXPORT", "ExternProtoDeclare", "field", "fieldValue",
    "head", "IMPORT", "IS", "meta", "ProtoBody", "ProtoDeclare", "ProtoInterface", "ROUTE",
    "Scene", "unit", "X3D", "SFNode", "MFNode", "ProtoInstance",
}
# Content-model groups that admit ROUTE / ProtoDeclare / IMPORT / EXPORT children.
STATEMENT_GROUPS = {"ChildContentModelSceneGraphStructure"}


def load_x3d_package():
    with contextlib.redirect_stdout(io.StringIO()):  # x3d prints a banner on import
        import x3d  # noqa: PLC0415
    return x3d


def package_tables(x3d) -> dict[str, tuple[str, dict[str, tuple[str, str]]]]:
    """node type -> (default containerField, {field: (type, access)}) from x3d.py."""
    nodes = {}
    for name, cls in sorted(vars(x3d).items()):
        if not inspect.isclass(cls) or name in STATEMENTS or name.startswith("_"):
            continue
        if not hasattr(cls, "FIELD_DECLARATIONS") or not hasattr(cls, "CONTAINERFIELD_DEFAULT"):
            continue
        fields = {}
        for decl in cls.FIELD_DECLARATIONS():
            fname = RENAMED.get(decl[0], decl[0])
            if fname in SKIPPED or fname.startswith("_"):
                continue
            fields[fname] = (decl[2].__name__, decl[3].__name__)
        nodes[name] = (cls.CONTAINERFIELD_DEFAULT(), fields)
    return nodes


class Schema:
    """Just enough of the XSD: named complex types, elements and groups with their bases."""

    def __init__(self, path: Path):
        tree = etree.parse(str(path))
        root = tree.getroot()
        self.types = {e.get("name"): e for e in root.findall(f"{XS}complexType")}
        self.elements = {e.get("name"): e for e in root.findall(f"{XS}element")}
        self.groups = {e.get("name"): e for e in root.findall(f"{XS}group")}

    def chain(self, element_name: str):
        """The element definition, then each base complexType it extends, most derived first."""
        node = self.elements.get(element_name)
        seen = set()
        while node is not None:
            yield node
            ext = node.find(f".//{XS}extension")
            base = ext.get("base") if ext is not None else None
            if base is None or base in seen:
                return
            seen.add(base)
            node = self.types.get(base)

    def events(self, element_name: str) -> dict[str, tuple[str, str]]:
        """Fields declared only in appinfo annotations (events and some MFNode fields)."""
        found: dict[str, tuple[str, str]] = {}
        for node in self.chain(element_name):
            ann = node.find(f"{XS}annotation/{XS}appinfo")
            if ann is None:
                continue
            for decl in ann:
                if decl.tag not in (f"{XS}attribute", f"{XS}element"):
                    continue
                fixed = decl.get("fixed") or ""
                if not fixed.endswith("Field"):
                    continue
                ftype = decl.get("type")
                if ftype is None:
                    restriction = decl.find(f".//{XS}restriction")
                    ftype = restriction.get("base") if restriction is not None else None
                name = decl.get("name")
                if ftype and not ftype.startswith("xs:") and name not in SKIPPED and name not in found:
                    found[name] = (ftype, fixed[: -len("Field")])
        return found

    def accepts_statements(self, element_name: str) -> bool:
        """True when ROUTE/ProtoDeclare/IMPORT/EXPORT may appear as this element's children."""
        for node in self.chain(element_name):
            for ref in node.iter(f"{XS}group"):
                if self._group_has_statements(ref.get("ref"), set()):
                    return True
        return False

    def _group_has_statements(self, name: str | None, seen: set[str]) -> bool:
        if name is None or name in seen:
            return False
        if name in STATEMENT_GROUPS:
            return True
        seen.add(name)
        group = self.groups.get(name)
        if group is None:
            return False
        return any(self._group_has_statements(g.get("ref"), seen) for g in group.iter(f"{XS}group"))


def render(nodes, grouping: list[str]) -> str:
    lines = [
        '"""X3D 4.0 node field tables, generated by tools/gen_fieldtypes.py: do not edit by hand.',
        "",
        "NODES maps a node type to (default containerField, field specs); a field spec is",
        "'name:Type:access' with access init|io|in|out (initializeOnly, inputOutput,",
        "inputOnly, outputOnly). GROUPING lists the node types whose XML element may",
        "contain ROUTE, ProtoDeclare, ExternProtoDeclare, IMPORT and EXPORT statements.",
        '"""',
        "",
        "NODES: dict[str, tuple[str, str]] = {",
    ]
    for name in sorted(nodes):
        container, fields = nodes[name]
        spec = " ".join(f"{f}:{t}:{ACCESS_CODE[a]}" for f, (t, a) in fields.items())
        lines.append(f"    {name!r}: ({container!r}, {spec!r}),")
    lines.append("}")
    lines.append("")
    lines.append("GROUPING: frozenset[str] = frozenset({")
    for i in range(0, len(grouping), 6):
        lines.append("    " + " ".join(f"{g!r}," for g in grouping[i:i + 6]))
    lines.append("})")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    xsd = Path(argv[1]) if len(argv) > 1 else DEFAULT_XSD
    nodes = package_tables(load_x3d_package())
    schema = Schema(xsd)
    for name, (_container, fields) in nodes.items():
        for fname, spec in schema.events(name).items():
            fields.setdefault(fname, spec)
    grouping = sorted(n for n in nodes if schema.accepts_statements(n))
    OUT.write_text(render(nodes, grouping), encoding="utf-8")
    print(f"wrote {OUT.relative_to(ROOT)}: {len(nodes)} node types, {len(grouping)} grouping")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
