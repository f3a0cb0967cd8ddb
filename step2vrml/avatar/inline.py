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
ROUTEs following, so the merged file has one meaning. The relative urls of
an inlined file (textures, Scripts, EXTERNPROTOs, Anchors) are rewritten to
stay right from the top file's folder.

Urls are confined (`resolve_url`): a file is read only when it lies, after
resolving symlinks, inside the avatar's folder or a folder given with
`--allow-path` (`allowed_paths`). A refused, remote or missing Inline, or
one naming a file that is not VRML or X3D, is a located warning (X3D
browsers skip it too), kept in `Scene.warnings`, and the Inline becomes an empty
Group; no diagnostic quotes a file that is not a scene file. Each file is
read and parsed once per load; the merged scene may hold at most
MAX_INLINED_NODES nodes (a chain of files that each inline the next twice
doubles at every level). An Inline cycle or the bound is a StepError at the
Inline.
"""

from __future__ import annotations

import contextvars
import copy
import os
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Iterable, Iterator
from urllib.parse import quote, unquote, urlparse

from ..diagnostics import Diagnostic, Span, StepError, fail, warning
from .files import read_file_bytes
from .scene import (
    IS,
    ExternProto,
    FieldDecl,
    Import,
    Node,
    NodeList,
    Proto,
    Route,
    Scene,
    Use,
    Values,
)
from .scene_walk import (
    copy_statements,
    def_names,
    everything,
    exports,
    nodes_and_uses,
    routes,
)

MAX_INLINED_NODES = 50_000  # nodes the Inlines of one avatar may add, all files together
# Folders besides the avatar's own that urls may name (--allow-path); resolved paths.
_ALLOWED: contextvars.ContextVar[tuple[Path, ...]] = contextvars.ContextVar("allowed_paths", default=())
_URL_FIELDS = ("url", "backUrl", "bottomUrl", "frontUrl", "leftUrl", "rightUrl", "topUrl")


@contextmanager
def allowed_paths(folders: Iterable[str | Path]) -> Iterator[tuple[Path, ...]]:
    """Within the block, avatar urls may also name files under `folders` (the --allow-path option)."""
    roots = tuple(Path(f).resolve() for f in folders)
    token = _ALLOWED.set(_ALLOWED.get() + roots)
    try:
        yield roots
    finally:
        _ALLOWED.reset(token)


def roots_for(avatar_dir: Path) -> tuple[Path, ...]:
    """The folders an avatar in `avatar_dir` may read from: its own and the allowed ones."""
    return (Path(avatar_dir).resolve(),) + _ALLOWED.get()


def resolve_url(url: str, base: Path, roots: tuple[Path, ...]) -> tuple[Path | None, str]:
    """(the local file `url` names, "") or (None, why not): "remote", "outside", "missing" or "malformed"."""
    try:
        path = _local_path(url, base)
    except ValueError:  # urlparse: "http://[/x" (an unclosed IPv6 host)
        return None, "malformed"
    if path is None:
        return None, "remote"
    try:
        real = path.resolve()
    except (OSError, RuntimeError):  # a symlink loop
        return None, "missing"
    if not any(real.is_relative_to(root) for root in roots):
        return None, "outside"
    if not real.is_file():
        return None, "missing"
    return real, ""


def load_inlined(path: str | Path) -> Scene:
    """A .wrl/.x3dv file read (vrml_reader.load_vrml) with each of its Inlines loaded in (`resolve_inlines`)."""
    from .vrml_reader import load_vrml  # noqa: PLC0415 - lazy: lark and the grammar

    path = Path(path)
    return resolve_inlines(load_vrml(path), path.parent)


def resolve_inlines(scene: Scene, base_dir: Path, roots: tuple[Path, ...] | None = None) -> Scene:
    """A new scene with each Inline (nested ones too) replaced by a Group of the file's nodes; warnings in `.warnings`."""
    own = Path(scene.filename)
    stack = (own.resolve(),) if own.is_file() else ()
    inliner = _Inliner(def_names(scene.statements), roots or roots_for(base_dir), Path(base_dir))
    statements = inliner.file_statements(scene.statements, Path(base_dir), stack)
    out = Scene(scene.encoding, statements, scene.filename, scene.header, scene.version,
                scene.profile, list(scene.components), list(scene.meta))
    out.warnings = list(scene.warnings) + inliner.notes
    from .vrml_reader import resolve_uses  # noqa: PLC0415 - lazy: relocate_urls and allowed_paths need no lark

    return resolve_uses(out)


class _Inliner:
    def __init__(self, taken: set[str], roots: tuple[Path, ...], top: Path) -> None:
        self.taken = taken  # DEF names in the merged scene so far
        # DEF name of an inlined Group -> {name its file EXPORTs -> DEF name of the node}
        self.exports: dict[str, dict[str, str]] = {}
        self.roots = roots
        self.top = top  # the top file's folder: inlined relative urls are rewritten against it
        self.files: dict[Path, Scene | None] = {}  # resolved path -> parsed file (None: not a scene file)
        self.added = 0  # nodes the Inlines have added so far
        self.notes: list[Diagnostic] = []
        self.suffix: dict[str, int] = {}  # base DEF name -> the last _k suffix tried
        self.found: dict[tuple[Path, tuple[str, ...]], Path] = {}  # (folder, urls) -> the file they name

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
            for route in routes(kept):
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
        group = Node("Group", def_name=node.def_name, span=node.span,
                     container_field=node.container_field)
        for box in ("bboxCenter", "bboxSize"):
            if box in node.fields:
                group.fields[box] = self.value(node.fields[box], base, stack)
        key = self.find(node, base)
        if key is None:
            return group
        if key in stack:
            chain = " -> ".join(p.name for p in stack[stack.index(key):] + (key,))
            raise fail(f"Inline cycle: {chain}", node.span)
        child = self.read(key, node)
        if child is None:
            return group
        self.count(child, node)
        self.rename(child, key.stem)
        statements = self.file_statements(child.statements, key.parent, stack + (key,))
        group.fields["children"] = NodeList([st for st in statements if type(st) in (Node, Use)])
        group.inner = [st for st in statements if type(st) in (Proto, ExternProto, Route)]
        if node.def_name:  # the including file's IMPORTs of this Inline become plain DEF names
            self.exports[node.def_name] = exports(statements)
        return group

    def find(self, node: Node, base: Path) -> Path | None:
        """The first url of the Inline naming a readable file inside the allowed folders; else a warning."""
        urls = node.get("url")
        names = [u for u in urls.items if isinstance(u, str)] if isinstance(urls, Values) else []
        known = self.found.get((base, tuple(names)))
        if known is not None:
            return known
        tried = []
        for url in names:
            path, why = resolve_url(url, base, self.roots)
            if path is not None:
                self.found[(base, tuple(names))] = path
                return path
            tried.append(f"'{url}' ({_WHY[why]})")
        what = "; ".join(tried) if tried else "no url"
        self.notes.append(warning(f"Inline skipped: {what}", node.span,
                                  hint="only files inside the avatar's folder are read; "
                                       "--allow-path DIR allows another folder"))
        return None

    def read(self, path: Path, node: Node) -> Scene | None:
        """A private copy of the file's scene, parsed once per load; None (and a warning) if it is not a scene file."""
        if path not in self.files:
            self.files[path] = scene = _load(path, node, self.notes)
            if scene is not None:  # its relative urls, once: to stay right from the top file's folder
                _rebase_urls(scene.statements, path.parent, self.top)
        scene = self.files[path]
        if scene is None:
            return None
        out = copy.copy(scene)
        out.statements = copy_statements(scene.statements)
        return out

    def count(self, child: Scene, node: Node) -> None:
        self.added += sum(1 for _ in nodes_and_uses(child.statements))
        if self.added > MAX_INLINED_NODES:
            raise fail(f"the avatar's Inlines expand to more than {MAX_INLINED_NODES} nodes", node.span,
                       hint="files that inline each other several times multiply; is this a real avatar?")

    def rename(self, child: Scene, stem: str) -> None:
        """Give the child's DEFs that collide with the scene's a '<stem>_' prefix; USEs and ROUTEs follow."""
        renamed: dict[str, str] = {}
        nodes = list(nodes_and_uses(child.statements))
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
            if type(n) is Use:  # a DEF renamed renames every DEF of that name, so by name is exact
                n.name = renamed.get(n.name, n.name)
        for st in routes(child.statements):
            st.from_node = renamed.get(st.from_node, st.from_node)
            st.to_node = renamed.get(st.to_node, st.to_node)
        for st in child.statements:
            if type(st) is Import and st.keyword == "EXPORT":
                local, sep, name = st.text.partition(" AS ")
                st.text = f"{renamed.get(local, local)} AS {name if sep else local}"

    def unique(self, base: str) -> str:
        name, k = base, self.suffix.get(base, 1)
        while name in self.taken:  # the count per base name keeps a file inlined n times linear, not n^2
            k += 1
            name = f"{base}_{k}"
        self.suffix[base] = k
        return name


_WHY = {"remote": "remote, not fetched", "outside": "outside the avatar's folder, refused",
        "missing": "no such file", "malformed": "not a well-formed url"}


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


def looks_like_scene(data: bytes) -> bool:
    """Does the (gunzipped) content start like VRML, ClassicVRML or XML?"""
    start = data.lstrip(b"\xef\xbb\xbf \t\r\n")[:5]
    return start.startswith((b"#VRML", b"#X3D", b"<"))


def _load(path: Path, node: Node, notes: list[Diagnostic]) -> Scene | None:
    """The inlined file's scene; an error inside it also says which Inline asked for it."""
    try:
        data = read_file_bytes(path)
        if not looks_like_scene(data):  # never quoted: it may be any file on the machine
            notes.append(warning(f"Inline skipped: '{path.name}' is not a VRML or X3D file", node.span))
            return None
        if data.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"<"):
            return _load_x3d(data, path, node)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise fail(f"'{path}' is not valid UTF-8 (at offset {exc.start})", Span(str(path), 1, 1)) from None
        from .vrml_reader import parse_vrml  # noqa: PLC0415

        return parse_vrml(text, str(path))
    except StepError as err:
        where = f" (inlined at {node.span})" if node.span else ""
        first = err.diagnostics[0]
        if first.hint is None and where:
            err.diagnostics[0] = replace(first, hint=f"read because of the Inline{where}")
        raise


def _load_x3d(data: bytes, path: Path, node: Node) -> Scene:
    try:
        from .x3d_reader import parse_x3d  # the X3D XML reader, a separate module
    except ImportError:
        raise fail(f"cannot inline the X3D XML file '{path}': no X3D reader available",
                   node.span) from None
    return parse_x3d(data, str(path))


def _rebase_urls(stmts: list, old: Path, new: Path) -> None:
    """Rewrite the relative urls written in folder `old` (nodes, PROTO bodies, EXTERNPROTOs) to mean the same from `new`.

    Inline urls stay: they are resolved against their own file's folder.
    """
    for item in everything(stmts):
        if type(item) is ExternProto:
            item.urls = [rebase_url(u, old, new) for u in item.urls]
        elif type(item) is Node and item.type != "Inline":
            for name in _URL_FIELDS:
                value = item.fields.get(name)
                if type(value) is Values:
                    value.items = [rebase_url(u, old, new) if isinstance(u, str) else u for u in value.items]


def relocate_urls(scene: Scene, avatar_dir: Path, out_dir: Path) -> list[Diagnostic]:
    """Rewrite (in place) the scene's relative urls, written from `avatar_dir`, to resolve from `out_dir`.

    This is what keeps nancy's `nancy.js` and an avatar's textures working
    when the output is written somewhere else: urls are rewritten, nothing is
    copied. A relative url naming a place outside the avatar's folder (and the
    --allow-path folders) is dropped with a located warning; Anchor urls are
    links to follow, not files to read, and are only rewritten.
    """
    roots, notes = roots_for(avatar_dir), []
    same = Path(avatar_dir).resolve() == Path(out_dir).resolve()

    def fix(urls: list, owner: str, span) -> list:
        kept = []
        for url in urls:
            if not isinstance(url, str) or _is_absolute_url(url):
                kept.append(url)
                continue
            target = (Path(avatar_dir) / unquote(url.strip().split("#", 1)[0])).resolve()
            if owner != "Anchor" and not any(target.is_relative_to(r) for r in roots):
                notes.append(warning(f"{owner} url '{url}' is outside the avatar's folder: left out", span,
                                     hint="--allow-path DIR allows another folder"))
                continue
            kept.append(url if same else rebase_url(url, avatar_dir, out_dir))
        return kept

    for item in everything(scene.statements):
        if type(item) is ExternProto:
            item.urls = fix(item.urls, "EXTERNPROTO", item.span)
        elif type(item) is Node:
            for name in _URL_FIELDS:
                value = item.fields.get(name)
                if type(value) is Values:
                    value.items = fix(value.items, item.type, item.span)
    return notes


def _is_absolute_url(url: str) -> bool:
    text = url.strip()
    try:
        parsed = urlparse(text)
    except ValueError:  # not a well-formed url ("http://[/x"): left as written, never resolved
        return True
    return bool(parsed.scheme and len(parsed.scheme) > 1) or bool(parsed.netloc) or text.startswith("#") or not text


def rebase_url(url: str, old: Path, new: Path) -> str:
    """A relative url written in folder `old`, as written in folder `new` (other urls unchanged)."""
    text = url.strip()
    if _is_absolute_url(text) or text.startswith("/"):
        return url
    path, sep, frag = text.partition("#")
    target = Path(os.path.normpath(Path(old).resolve() / unquote(path)))
    rel = os.path.relpath(target, Path(new).resolve())
    return quote(Path(rel).as_posix()) + sep + frag
