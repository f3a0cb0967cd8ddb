"""A Scene with PROTO instances in, an equivalent Scene without PROTO declarations or instances out.

For players with no PROTO support: each instance of a PROTO declared in the
file becomes a copy of the PROTO body's first node with every `IS` replaced
by the instance's field value (or the interface default). The instance's DEF
name moves onto that node, so `DEF hanim_l_elbow Joint {...}` becomes
`DEF hanim_l_elbow Transform {...}` and ROUTEs to `hanim_l_elbow` still
work: a ROUTE to a PROTO field is re-aimed at the inner field it is IS'd to
(one ROUTE per connection; none when the field is connected to nothing).

The rest of a PROTO body (Scripts, sensors, interpolators and their ROUTEs)
keeps working: its nodes go into a never-drawn `Switch { whichChoice -1 }`
at the end of the scene and its ROUTEs after it. DEF names inside a body
get a per-instance prefix so copies never capture each other's ROUTEs.
EXTERNPROTO instances and unknown node types are left as they are.

PROTOs declared in a node body (inline.py puts an Inline'd file's PROTOs
there) are visible in that node's subtree only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..diagnostics import did_you_mean, fail
from .scene import (
    IS, ExternProto, FieldDecl, Import, Node, NodeList, Proto, Route, Scene, Use, Values, unique_name,
)

EVENTS = frozenset({"eventIn", "eventOut", "inputOnly", "outputOnly"})

# (proto field, node in the output, field of that node): one IS connection of an instance
Link = tuple[str, Node, str]


@dataclass
class _Ctx:
    """Where a copy is being made: the scene itself, or one PROTO instance's body."""

    env: dict[str, Proto | ExternProto]  # PROTO name -> declaration visible here
    stack: tuple[str, ...] = ()  # names of the PROTOs being expanded, outermost first
    proto: Proto | None = None  # the PROTO whose body this is (None: the scene, or a default value)
    is_values: dict = field(default_factory=dict)  # proto field -> the instance's (expanded) value
    rename: dict[str, str] = field(default_factory=dict)  # body DEF name -> this copy's DEF name
    links: list[Link] = field(default_factory=list)
    routes: list[Route] = field(default_factory=list)  # this body's own ROUTEs, renamed


# Expansion multiplies nodes (a PROTO of ten instances of a PROTO of ten...): a bound keeps a small
# hostile file from becoming an unbounded scene. Real avatars expand to a few thousand nodes.
MAX_EXPANDED_NODES = 200_000


def expand_protos(scene: Scene) -> Scene:
    """A new scene with every instance of an in-file PROTO expanded and the PROTO declarations gone."""
    return _Expander(scene).run()


class _Expander:
    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.extras: list[Node | Use] = []  # non-first body nodes of every instance
        self.body_routes: list[Route] = []  # ROUTEs of every body, final (already re-aimed)
        self.hoisted: list[ExternProto] = []  # EXTERNPROTOs declared inside PROTO bodies
        self.table: dict[str, tuple[Proto, dict[str, list[tuple[Node, str]]]]] = {}
        self.copies: dict[int, Node] = {}  # id(input node) -> its copy, to re-aim USEs
        self.decl_env: dict[int, dict] = {}  # id(Proto) -> the env it was declared in
        self.taken: set[str] = _all_def_names(scene)
        self.counts: dict[str, int] = {}
        self.made = 0  # nodes copied so far (MAX_EXPANDED_NODES)

    def run(self) -> Scene:
        ctx = _Ctx(env={})
        statements = self.statements(self.scene.statements, ctx)
        if self.extras:
            holder = "choice" if self.scene.encoding == "vrml97" else "children"
            statements.append(Node("Switch", {"whichChoice": Values([-1]),
                                              holder: NodeList(self.extras)}))
        statements = self.hoisted + statements
        _Finisher(self).statements(statements)
        out = Scene(self.scene.encoding, statements + self.body_routes, self.scene.filename,
                    self.scene.header, self.scene.version, self.scene.profile,
                    list(self.scene.components), list(self.scene.meta), list(self.scene.warnings))
        from .vrml_reader import resolve_uses  # noqa: PLC0415 - lazy: the reader brings lark

        return resolve_uses(out)

    # ------------------------------------------------------------ copying

    def statements(self, stmts: list, ctx: _Ctx) -> list:
        out = []
        for st in stmts:
            kind = type(st)
            if kind is Proto:
                ctx.env[st.name] = st
                self.decl_env[id(st)] = ctx.env
            elif kind is ExternProto:
                ctx.env[st.name] = st
                out.append(st)
            elif kind is Node:
                out.append(self.node(st, ctx))
            elif kind is Use:
                out.append(self.use(st, ctx))
            elif kind is Route:
                out.append(Route(st.from_node, st.from_field, st.to_node, st.to_field, st.span))
            elif kind is Import:
                out.append(Import(st.keyword, st.text, st.span))
        return out

    def node(self, node: Node, ctx: _Ctx) -> Node:
        self.made += 1
        if self.made > MAX_EXPANDED_NODES:
            raise fail(f"expanding the PROTOs makes more than {MAX_EXPANDED_NODES:,} nodes (instances of "
                       f"PROTOs that hold instances multiply); the file is refused", node.span)
        ctx = self.scoped(node, ctx)
        name = ctx.rename.get(node.def_name, node.def_name) if node.def_name else None
        new = Node(node.type, def_name=name, span=node.span, container_field=node.container_field)
        self.copies[id(node)] = new
        start = len(ctx.links)
        for key, value in node.fields.items():
            if type(value) is IS:
                self.connect(value, new, key, ctx, new.fields)
            else:
                new.fields[key] = self.value(value, ctx)
        new.interface = [self.decl(d, new, ctx) for d in node.interface]
        for st in node.inner:
            if type(st) is Route:
                (ctx.routes if ctx.proto else new.inner).append(_renamed(st, ctx.rename))
            elif type(st) is ExternProto:
                (self.hoisted if ctx.proto else new.inner).append(st)
        target = ctx.env.get(new.type)
        if type(target) is not Proto:
            return new
        expanded, mapping = self.instantiate(target, new, ctx)
        self.copies[id(node)] = expanded
        # this instance's own IS connections now lead to the nodes its body made
        mine = ctx.links[start:]
        ctx.links[start:] = [link for link in mine if link[1] is not new] + [
            (pf, inner, inner_field)
            for pf, n, f in mine if n is new
            for inner, inner_field in mapping.get(f, [])
        ]
        return expanded

    def scoped(self, node: Node, ctx: _Ctx) -> _Ctx:
        """The context for a node's subtree: PROTOs declared in its body are visible there."""
        local = [st for st in node.inner if isinstance(st, (Proto, ExternProto))]
        if not local:
            return ctx
        env = dict(ctx.env)
        for st in local:
            env[st.name] = st
            self.decl_env[id(st)] = env
        return _Ctx(env, ctx.stack, ctx.proto, ctx.is_values, ctx.rename, ctx.links, ctx.routes)

    def value(self, value, ctx: _Ctx):
        kind = type(value)
        if kind is Values:
            return Values(list(value.items), value.bracketed)
        if kind is Node:
            return self.node(value, ctx)
        if kind is Use:
            return self.use(value, ctx)
        if kind is NodeList:
            return NodeList([self.node(n, ctx) if type(n) is Node else self.use(n, ctx)
                             for n in value.nodes], value.bracketed)
        if kind is IS:
            raise fail(f"IS {value.name} outside a PROTO body", value.span)
        return value  # None (NULL)

    def use(self, use: Use, ctx: _Ctx) -> Use:
        return Use(ctx.rename.get(use.name, use.name), span=use.span, node=use.node)

    def connect(self, ref: IS, new: Node, key: str, ctx: _Ctx, into: dict) -> None:
        """`key IS ref` in a body: record the connection and put the instance's value in."""
        decl = self.interface_field(ref, ctx)
        ctx.links.append((ref.name, new, key))
        if decl.access not in EVENTS:
            into[key] = _share(ctx.is_values[ref.name])

    def decl(self, d: FieldDecl, new: Node, ctx: _Ctx) -> FieldDecl:
        if type(d.default) is not IS:
            return FieldDecl(d.access, d.type, d.name, self.value(d.default, ctx), d.span)
        holder: dict = {}
        self.connect(d.default, new, d.name, ctx, holder)
        return FieldDecl(d.access, d.type, d.name, holder.get(d.name), d.span)

    def interface_field(self, ref: IS, ctx: _Ctx) -> FieldDecl:
        if ctx.proto is None:
            raise fail(f"IS {ref.name} outside a PROTO body", ref.span)
        for d in ctx.proto.interface:
            if d.name == ref.name:
                return d
        names = [d.name for d in ctx.proto.interface]
        raise fail(f"IS {ref.name}: PROTO '{ctx.proto.name}' has no field '{ref.name}'"
                   f"{did_you_mean(ref.name, names)}", ref.span)

    # ------------------------------------------------------------ instances

    def instantiate(self, proto: Proto, inst: Node, ctx: _Ctx):
        """(the node the instance becomes, proto field -> [(node, field)] it is connected to)."""
        if proto.name in ctx.stack:
            chain = " -> ".join(ctx.stack[ctx.stack.index(proto.name):] + (proto.name,))
            where = f" (declared at line {proto.span.line})" if proto.span else ""
            raise fail(f"PROTO '{proto.name}'{where} instantiates itself: {chain}", inst.span)
        decls = {d.name: d for d in proto.interface}
        for key in inst.fields:
            if key not in decls:
                raise fail(f"PROTO '{proto.name}' has no field '{key}'{did_you_mean(key, decls)}",
                           inst.span)
        env = dict(self.decl_env.get(id(proto), ctx.env))
        stack = ctx.stack + (proto.name,)
        body = _Ctx(env, stack, proto, rename=self.body_names(proto, inst))
        defaults = _Ctx(env, stack)
        for d in proto.interface:
            if d.name in inst.fields:
                body.is_values[d.name] = inst.fields[d.name]
            elif d.access not in EVENTS:
                body.is_values[d.name] = self.value(d.default, defaults)
        first = None
        for st in proto.body:
            if type(st) is Node and first is None:
                first = self.node(st, body)
            elif type(st) in (Node, Use):
                self.extras.append(self.node(st, body) if type(st) is Node else self.use(st, body))
            elif type(st) is Route:
                body.routes.append(_renamed(st, body.rename))
            elif type(st) is ExternProto:
                self.hoisted.append(st)
            elif type(st) is Proto:  # local to this body; declared before its uses
                body.env[st.name] = st
                self.decl_env[id(st)] = body.env
        if first is None:
            raise fail(f"PROTO '{proto.name}' has no node in its body to stand for it", proto.span)
        if inst.def_name:
            first.def_name = inst.def_name
        # aimed now, while the table knows this body's nested instances but not this one
        self.body_routes += [r for route in body.routes for r in self.reroute(route)]
        mapping: dict[str, list[tuple[Node, str]]] = {}
        for pf, node, f in body.links:
            mapping.setdefault(pf, []).append((node, f))
        if first.def_name:
            self.table[first.def_name] = (proto, mapping)
        return first, mapping

    def body_names(self, proto: Proto, inst: Node) -> dict[str, str]:
        """Unique DEF names for this copy of the body; the first node takes the instance's DEF."""
        prefix = inst.def_name
        if prefix is None:
            self.counts[proto.name] = self.counts.get(proto.name, 0) + 1
            prefix = f"{proto.name}{self.counts[proto.name]}"
        rename = {}
        for st in proto.body:
            for n in st.walk() if type(st) is Node else ():
                if n.def_name and n.def_name not in rename:
                    rename[n.def_name] = self.unique(f"{prefix}_{n.def_name}")
        first = next((st for st in proto.body if type(st) is Node), None)
        if first is not None and first.def_name and inst.def_name:
            rename[first.def_name] = inst.def_name
        return rename

    def unique(self, base: str) -> str:
        return unique_name(base, self.taken)

    # ------------------------------------------------------------ ROUTEs

    def reroute(self, route: Route) -> list[Route]:
        """The ROUTE aimed at expanded nodes: unchanged, several (fan-out), or none (unconnected)."""
        froms = self.endpoint(route.from_node, route.from_field)
        tos = self.endpoint(route.to_node, route.to_field)
        return [Route(a, b, c, d, route.span) for a, b in froms for c, d in tos]

    def endpoint(self, name: str, event: str) -> list[tuple[str, str]]:
        entry = self.table.get(name)
        if entry is None:
            return [(name, event)]
        proto, mapping = entry
        names = {d.name: d for d in proto.interface}
        pre, base, post = "", event, ""
        if event not in names:  # set_x / x_changed of an exposedField x
            if event.startswith("set_") and event[4:] in names:
                pre, base = "set_", event[4:]
            elif event.endswith("_changed") and event[:-8] in names:
                base, post = event[:-8], "_changed"
        out = []
        for node, f in mapping.get(base, []):
            if node.def_name is None:
                node.def_name = self.unique(f"{name}_{node.type}")
            out.append((node.def_name, pre + f + post))
        return out


class _Finisher:
    """Last pass over the output: ROUTEs re-aimed, shared nodes made USEs, USE-before-DEF fixed."""

    def __init__(self, expander: _Expander) -> None:
        self.x = expander
        self.seen: set[int] = set()
        self.defined: dict[str, Node] = {}

    def statements(self, stmts: list) -> None:
        stmts[:] = self.routed(stmts)
        for i, st in enumerate(stmts):
            if type(st) in (Node, Use):
                stmts[i] = self.item(st)

    def routed(self, stmts: list) -> list:
        out = []
        for st in stmts:
            out += self.x.reroute(st) if type(st) is Route else [st]
        return out

    def item(self, item):
        if type(item) is Use:
            return self.use(item)
        if id(item) in self.seen:
            if item.def_name:
                return Use(item.def_name, node=item)
            item = Node(item.type, dict(item.fields), None, item.span, item.container_field,
                        [FieldDecl(d.access, d.type, d.name, d.default, d.span) for d in item.interface],
                        list(item.inner))
        self.seen.add(id(item))
        for key, value in item.fields.items():
            item.fields[key] = self.value(value)
        for d in item.interface:
            d.default = self.value(d.default)
        item.inner[:] = self.routed(item.inner)
        if item.def_name:
            self.defined[item.def_name] = item
        return item

    def value(self, value):
        kind = type(value)
        if kind is Node or kind is Use:
            return self.item(value)
        if kind is NodeList:
            return NodeList([self.item(n) for n in value.nodes], value.bracketed)
        return value

    def use(self, use: Use):
        if use.name in self.defined:
            return use
        target = self.x.copies.get(id(use.node))
        if target is None or id(target) in self.seen:
            return use
        # its DEF was dropped or comes later in the output: this USE becomes the DEF'd node
        return self.item(target)


def _share(value):
    """An instance's value put into the body: fresh containers, the same (already copied) nodes."""
    if type(value) is Values:
        return Values(list(value.items), value.bracketed)
    if type(value) is NodeList:
        return NodeList(list(value.nodes), value.bracketed)
    return value


def _renamed(route: Route, rename: dict[str, str]) -> Route:
    return Route(rename.get(route.from_node, route.from_node), route.from_field,
                 rename.get(route.to_node, route.to_node), route.to_field, route.span)


def _all_def_names(scene: Scene) -> set[str]:
    names: set[str] = set()

    def visit(stmts: list) -> None:
        for st in stmts:
            if type(st) is Node:
                for n in st.walk():
                    if n.def_name:
                        names.add(n.def_name)
                    visit(n.inner)
            elif type(st) is Proto:
                visit(st.body)

    visit(scene.statements)
    return names
