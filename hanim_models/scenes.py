"""A Body in, its scene tree out: VRML97 with the H-Anim 1.1 PROTOs, or X3D 4.0 with HAnim nodes.

Both trees nest the same way: each Joint carries its Segment first in its
children, then its child joints; a Segment holds its shapes and its Sites.
DEF names are `hanim_` + the H-Anim name; the Humanoid lists every joint,
segment and site once by USE and carries the five standard viewpoints.
"""

from __future__ import annotations

from dataclasses import dataclass

from step2vrml.avatar.scene import Node, NodeList, Scene, Statement, Use, Values

from bodies import Body, ViewSpec
from geometry import AppearanceBook, part_node, values
from hanim11 import hanim11_protos

PREFIX = "hanim_"
BACKGROUND = (0.86, 0.89, 0.93)


@dataclass(frozen=True)
class Flavour:
    """Node type names and Humanoid details of one encoding."""

    humanoid: str
    joint: str
    segment: str
    site: str
    version: str
    body_field: str  # where the root joint goes: humanoidBody (1.1) or skeleton (X3D)


VRML97 = Flavour("Humanoid", "Joint", "Segment", "Site", "1.1", "humanoidBody")
X3D = Flavour("HAnimHumanoid", "HAnimJoint", "HAnimSegment", "HAnimSite", "2.0", "skeleton")


def _string(text: str) -> Values:
    return Values([text])


class _TreeBuilder:
    """Builds the joint tree of one body, remembering every DEF'd joint, segment and site in order."""

    def __init__(self, body: Body, flavour: Flavour):
        self.body, self.flavour = body, flavour
        self.book = AppearanceBook(dict(body.palette))
        self.children: dict[str, list] = {}
        for spec in body.joints:
            if spec.parent is not None:
                self.children.setdefault(spec.parent, []).append(spec)
        self.sites_by_segment: dict[str, list] = {}
        for site in body.sites:
            self.sites_by_segment.setdefault(site.segment, []).append(site)
        self.joints: list[Node] = []
        self.segments: list[Node] = []
        self.sites: list[Node] = []

    def root(self) -> Node:
        return self.joint(next(j for j in self.body.joints if j.parent is None))

    def joint(self, spec) -> Node:
        node = Node(self.flavour.joint, {"name": _string(spec.name), "center": values(*spec.center)},
                    def_name=PREFIX + spec.name)
        self.joints.append(node)
        kids: list = []
        if spec.segment:
            kids.append(self.segment(spec.segment))
        kids.extend(self.joint(child) for child in self.children.get(spec.name, []))
        if kids:
            node.fields["children"] = NodeList(kids)
        return node

    def segment(self, name: str) -> Node:
        node = Node(self.flavour.segment, {"name": _string(name)}, def_name=PREFIX + name)
        self.segments.append(node)
        shapes = [part_node(p, self.book) for p in self.body.parts.get(name, [])]
        wrapper = self.body.wrappers.get(name)
        if wrapper and shapes and not _is_identity(wrapper):
            translation, center, scale = wrapper
            shapes = [Node("Transform", {"translation": values(*translation), "center": values(*center),
                                         "scale": values(*scale), "children": NodeList(shapes)})]
        kids = shapes + [self.site(s) for s in self.sites_by_segment.get(name, [])]
        if kids:
            node.fields["children"] = NodeList(kids)
        return node

    def site(self, spec) -> Node:
        node = Node(self.flavour.site, {"name": _string(spec.name), "translation": values(*spec.position)},
                    def_name=PREFIX + spec.name)
        self.sites.append(node)
        return node

    def listing(self, nodes: list[Node]) -> NodeList:
        return NodeList([Use(n.def_name, node=n) for n in nodes])


def _is_identity(wrapper) -> bool:
    translation, _, scale = wrapper
    return tuple(translation) == (0.0, 0.0, 0.0) and tuple(scale) == (1.0, 1.0, 1.0)


def _viewpoint(view: ViewSpec, def_name: str) -> Node:
    fields = {"description": _string(view.name), "position": values(*view.position)}
    if view.orientation[3] != 0.0:
        fields["orientation"] = values(*view.orientation)
    return Node("Viewpoint", fields, def_name=def_name)


def _world(body: Body) -> list[Node]:
    nav_type = Values(["EXAMINE", "ANY"], bracketed=True)
    return [
        Node("WorldInfo", {"title": _string(f"{body.name}: {body.description}"),
                           "info": Values(body.info(), bracketed=True)}),
        Node("NavigationInfo", {"type": nav_type}),
        Node("Background", {"skyColor": Values(list(BACKGROUND), bracketed=True)}),
    ]


def _humanoid(body: Body, flavour: Flavour) -> Node:
    tree = _TreeBuilder(body, flavour)
    if flavour is X3D:  # HAnim 2.0 holds viewpoints in Sites (DEF = prefix + name, like every Site)
        views = [Node("HAnimSite", {"name": _string(v.name),
                                    "children": NodeList([_viewpoint(v, f"{PREFIX}{v.name}_viewpoint")])},
                      def_name=PREFIX + v.name) for v in body.viewpoints]
    else:  # H-Anim 1.1 lists the Viewpoint nodes themselves
        views = [_viewpoint(v, PREFIX + v.name) for v in body.viewpoints]
    fields: dict = {"name": _string(body.name), "version": _string(flavour.version),
                    "info": Values(body.info(), bracketed=True)}
    if flavour is X3D and body.loa is not None:
        fields["loa"] = Values([body.loa])
    # Viewpoints first, then the body: every DEF precedes its USE in the lists after it.
    fields["viewpoints"] = NodeList(views)
    fields[flavour.body_field] = NodeList([tree.root()])
    fields["joints"] = tree.listing(tree.joints)
    fields["segments"] = tree.listing(tree.segments)
    fields["sites"] = tree.listing(tree.sites)
    return Node(flavour.humanoid, fields, def_name=PREFIX + "Humanoid")


def vrml_scene(body: Body) -> Scene:
    """The VRML97 file: H-Anim 1.1 PROTOs, world nodes, the Humanoid."""
    statements: list[Statement] = [*hanim11_protos(), *_world(body), _humanoid(body, VRML97)]
    return Scene("vrml97", statements, filename=f"{body.key}.wrl", header="#VRML V2.0 utf8")


def x3d_scene(body: Body) -> Scene:
    """The X3D 4.0 file: HAnim component nodes, same joints, names and shapes."""
    meta = [
        ("title", f"{body.key}.x3d"),
        ("description", body.description),
        ("creator", "step2vrml project"),
        ("generator", "hanim_models/generate.py"),
        ("license", "MIT"),
    ]
    statements: list[Statement] = [*_world(body), _humanoid(body, X3D)]
    return Scene("x3d", statements, filename=f"{body.key}.x3d", header="", version="4.0",
                 profile="Immersive", components=[("HAnim", 1)], meta=meta)
