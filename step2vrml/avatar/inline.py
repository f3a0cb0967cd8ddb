"""A Scene and the folder its file is in, in; the Scene with every Inline replaced by a Group of the inlined file's nodes, out.

Real avatars keep each segment's geometry in its own file (`Segment {
children Inline { url "l_thigh.wrl" } }`). Each `url` is tried in order,
relative to the including file's folder (`file:` URLs and %-escapes are
understood; http(s) URLs are not fetched); the first that exists is read,
its own Inlines resolved against its own folder, and its top-level nodes
become the Group's children. Its PROTO, EXTERNPROTO and ROUTE statements go
into the Group's body (`Node.inner`), where they stay in scope for its
nodes. DEF names of the inlined file that collide with names already in the
scene get the file's stem as a prefix (`l_thigh_Skin`), with USEs and
ROUTEs following, so the merged file has one meaning. A missing file or an
Inline cycle is a StepError at the Inline.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from urllib.parse import unquote, urlparse

from ..diagnostics import StepError, fail
from .scene import (
    IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scene, Use, Values,
)
from .vrml_reader import load_vrml, resolve_uses


def resolve_inlines(scene: Scene, base_dir: Path) -> Scene:
    """A new scene with each Inline (nested ones too) replaced by a Group of the file's nodes."""
    own = Path(scene.filename)
    stack = (own.resolve(),) if own.is_file() else ()
    inliner = _Inliner(_def_names(scene.statements))
    statements = inliner.file_statements(scene.statements, Path(base_dir), stack)
    out = Scene(scene.encoding, statements, scene.filename, scene.header, scene.version,
                scene.profile, list(scene.components), list(scene.meta))
    return resolve_uses(out)


class _Inliner:
    def __init__(self, taken: set[str]) -> None:
        self.taken = taken  # DEF names in the merged scene so far
        # DEF name of an inlined Group -> {name its file EXPORTs -> DEF name of the node}
        self.exports: dict[str, dict[str, str]] = {}

    def file_statements(self, stmts: list, base: Path, stack: tuple[Path, ...]) -> list:
        """A file's top-level statements with its Inlines resolved and its IMPORTs of them linked."""
        out = self.statements(stmts, base, stack)
        aliases: dict[str, str] = {}  # IMPORTed local name -> the DEF name it stands for
        kept = []
        for st in out:
            if type(st) is Import and st.keyword == "IMPORT":
                inline_name, _, rest = st.text.partition(".")
                exported, _, local = (part.strip() for part in rest.partition(" AS "))
                target = self.exports.get(inline_name, {}).get(exported)
                if target is not None:
                    aliases[local or exported] = target
                    continue
            kept.append(st)
        if aliases:
            for route in _routes(kept):
                route.from_node = aliases.get(route.from_node, route.from_node)
                route.to_node = aliases.get(route.to_node, route.to_node)
        return kept

    def statements(self, stmts: list, base: Path, stack: tuple[Path, ...]) -> list:
        out = []
        for st in stmts:
            kind = type(st)
            if kind is Node:
                out.append(self.node(st, base, stack))
            elif kind is Use:
                out.append(Use(st.name, st.span))
            elif kind is Proto:
                out.append(Proto(st.name, [self.decl(d, base, stack) for d in st.interface],
                                 self.statements(st.body, base, stack), st.span))
            else:
                out.append(st)  # EXTERNPROTO, ROUTE, IMPORT/EXPORT: nothing to resolve inside
        return out

    def node(self, node: Node, base: Path, stack: tuple[Path, ...]) -> Node:
        if node.type == "Inline":
            return self.inline(node, base, stack)
        new = Node(node.type, {}, node.def_name, node.span, node.container_field)
        new.interface = [self.decl(d, base, stack) for d in node.interface]
        new.inner = self.statements(node.inner, base, stack)
        for key, value in node.fields.items():
            new.fields[key] = self.value(value, base, stack)
        return new

    def decl(self, d: FieldDecl, base: Path, stack: tuple[Path, ...]) -> FieldDecl:
        return FieldDecl(d.access, d.type, d.name, self.value(d.default, base, stack), d.span)

    def value(self, value, base: Path, stack: tuple[Path, ...]):
        kind = type(value)
        if kind is Node:
            return self.node(value, base, stack)
        if kind is Use:
            return Use(value.name, value.span)
        if kind is NodeList:
            return NodeList([self.node(n, base, stack) if type(n) is Node else Use(n.name, n.span)
                             for n in value.nodes], value.bracketed)
        if kind is Values:
            return Values(list(value.items), value.bracketed)
        if kind is IS:
            return IS(value.name, value.span)
        return value

    def inline(self, node: Node, base: Path, stack: tuple[Path, ...]) -> Node:
        path = _find(node, base)
        key = path.resolve()
        if key in stack:
            chain = " -> ".join(p.name for p in stack[stack.index(key):] + (key,))
            raise fail(f"Inline cycle: {chain}", node.span)
        child = _load(path, node)
        self.rename(child, path.stem)
        statements = self.file_statements(child.statements, path.parent, stack + (key,))
        group = Node("Group", def_name=node.def_name, span=node.span,
                     container_field=node.container_field)
        for box in ("bboxCenter", "bboxSize"):
            if box in node.fields:
                group.fields[box] = self.value(node.fields[box], base, stack)
        group.fields["children"] = NodeList([st for st in statements if type(st) in (Node, Use)])
        group.inner = [st for st in statements if type(st) in (Proto, ExternProto, Route)]
        if node.def_name:  # the including file's IMPORTs of this Inline become plain DEF names
            self.exports[node.def_name] = _exports(statements)
        return group

    def rename(self, child: Scene, stem: str) -> None:
        """Give the child's DEFs that collide with the scene's a '<stem>_' prefix; USEs and ROUTEs follow."""
        renamed: dict[str, str] = {}
        nodes = list(_nodes_and_uses(child.statements))
        for n in nodes:
            if type(n) is Node and n.def_name:
                old = n.def_name
                if old in self.taken and old not in renamed:
                    renamed[old] = self.unique(f"{stem}_{old}")
                if old in renamed:
                    n.def_name = renamed[old]
                self.taken.add(n.def_name)
        if not renamed:
            return
        for n in nodes:
            if type(n) is Use and n.node is not None:
                n.name = n.node.def_name or n.name
        for st in _routes(child.statements):
            st.from_node = renamed.get(st.from_node, st.from_node)
            st.to_node = renamed.get(st.to_node, st.to_node)
        for st in child.statements:
            if type(st) is Import and st.keyword == "EXPORT":
                local, sep, name = st.text.partition(" AS ")
                st.text = f"{renamed.get(local, local)} AS {name if sep else local}"

    def unique(self, base: str) -> str:
        name, k = base, 1
        while name in self.taken:
            k += 1
            name = f"{base}_{k}"
        return name


def _find(node: Node, base: Path) -> Path:
    """The first url of the Inline that names an existing local file."""
    urls = node.get("url")
    names = [u for u in urls.items if isinstance(u, str)] if isinstance(urls, Values) else []
    if not names:
        raise fail("Inline without a url", node.span)
    tried = []
    for url in names:
        path = _local_path(url, base)
        if path is None:
            tried.append(f"{url} (remote, not fetched)")
            continue
        if path.is_file():
            return path
        tried.append(str(path))
    raise fail(f"Inline file not found: {'; '.join(tried)}", node.span)


def _local_path(url: str, base: Path) -> Path | None:
    url = url.strip().split("#", 1)[0]
    parsed = urlparse(url)
    if parsed.scheme == "file":
        path = Path(unquote(parsed.path))
    elif parsed.scheme and len(parsed.scheme) > 1:  # http:, urn:, ... (one letter is a drive)
        return None
    else:
        path = Path(unquote(url))
    return path if path.is_absolute() else base / path


def _load(path: Path, node: Node) -> Scene:
    """The inlined file's scene; an error inside it also says which Inline asked for it."""
    try:
        if path.suffix.lower() in (".x3d", ".xml"):
            return _load_x3d(path, node)
        return load_vrml(path)
    except StepError as err:
        where = f" (inlined at {node.span})" if node.span else ""
        first = err.diagnostics[0]
        if first.hint is None and where:
            err.diagnostics[0] = replace(first, hint=f"read because of the Inline{where}")
        raise


def _load_x3d(path: Path, node: Node) -> Scene:
    try:
        from .x3d_reader import load_x3d  # the X3D XML reader, a separate module
    except ImportError:
        raise fail(f"cannot inline the X3D XML file '{path}': no X3D reader available",
                   node.span) from None
    return load_x3d(path)


def _exports(stmts: list) -> dict[str, str]:
    """`EXPORT local AS name` statements as {name: local}."""
    out = {}
    for st in stmts:
        if type(st) is Import and st.keyword == "EXPORT":
            local, _, name = (part.strip() for part in st.text.partition(" AS "))
            out[name or local] = local
    return out


def _nodes_and_uses(stmts: list):
    """Every Node and Use of the scene graph (PROTO bodies are their own name scope), in order."""
    for st in stmts:
        if type(st) is Use:
            yield st
        elif type(st) is Node:
            yield from _walk(st)


def _walk(node: Node):
    yield node
    for d in node.interface:
        yield from _value_items(d.default)
    for value in node.fields.values():
        yield from _value_items(value)
    yield from _nodes_and_uses(node.inner)


def _value_items(value):
    if type(value) is Node:
        yield from _walk(value)
    elif type(value) is Use:
        yield value
    elif type(value) is NodeList:
        for n in value.nodes:
            yield from _walk(n) if type(n) is Node else (n,)


def _routes(stmts: list):
    for st in stmts:
        if type(st) is Route:
            yield st
        elif type(st) is Node:
            for n in _walk(st):
                if type(n) is Node:
                    yield from (r for r in n.inner if type(r) is Route)


def _def_names(stmts: list) -> set[str]:
    return {n.def_name for n in _nodes_and_uses(stmts) if type(n) is Node and n.def_name}
