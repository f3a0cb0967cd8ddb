"""The humanoid model: joints, segments, sites and viewpoints of one H-Anim humanoid.

It is derived from a scene tree (`humanoid.py` does the extraction) and is the
same for VRML97 H-Anim 1.1 avatars and X3D HAnim 2.0 avatars. Coordinates are
the humanoid's own (metres, +Y up, facing +Z, +X to its left), at rest.

Each joint has two names: `name`, exactly as the file writes it (what DEF
names and ROUTEs use), and `canonical`, the H-Anim 1.1 name (`l_wrist` for a
2.0 `l_radiocarpal`) that scripts use. `Humanoid.joint()` resolves either,
plus friendly aliases (`left_arm`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..diagnostics import Span
from .scene import Node


@dataclass(eq=False)
class Joint:
    """One Joint / HAnimJoint at rest."""

    name: str  # as written in the file ("l_radiocarpal" or "l_wrist")
    canonical: str  # H-Anim 1.1 name, or `name` when there is no 1.1 equivalent
    def_name: str | None
    center: np.ndarray  # (3,) float, metres, humanoid coordinates
    parent: str | None = None  # parent joint's `name`; None for the root
    children: list[str] = field(default_factory=list)  # child joints' `name`s, in order
    llimit: tuple[float, float, float] | None = None  # radians, as written (advisory)
    ulimit: tuple[float, float, float] | None = None
    limit_orientation: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.0)  # axis-angle
    stiffness: tuple[float, float, float] = (0.0, 0.0, 0.0)
    span: Span | None = None
    node: Node | None = None  # the scene node, for emitters
    # Derived rest geometry (set by humanoid.py): where the segment this joint carries points.
    rest_direction: np.ndarray | None = None  # (3,) unit, humanoid coords; None when undefined
    segment_length: float | None = None  # metres, center to the child's center or the _tip site


@dataclass(eq=False)
class Segment:
    name: str
    def_name: str | None
    joint: str | None  # the `name` of the joint that carries it
    span: Span | None = None
    node: Node | None = None


@dataclass(eq=False)
class Site:
    name: str
    def_name: str | None
    position: np.ndarray  # (3,) metres, humanoid coordinates at rest
    segment: str | None  # the segment it sits in
    joint: str | None  # the joint that carries that segment
    span: Span | None = None
    node: Node | None = None


@dataclass(eq=False)
class Viewpoint:
    description: str
    def_name: str | None
    position: np.ndarray  # (3,)
    orientation: tuple[float, float, float, float]  # axis-angle
    span: Span | None = None
    node: Node | None = None


@dataclass(eq=False)
class Displacer:
    name: str
    def_name: str | None
    segment: str | None
    span: Span | None = None
    node: Node | None = None


@dataclass(eq=False)
class Humanoid:
    """One Humanoid / HAnimHumanoid node and everything under it."""

    name: str
    version: str
    info: dict[str, str]  # tag=value strings of the `info` field
    def_name: str | None
    joints: dict[str, Joint]  # by `name`, in document (depth-first) order
    segments: dict[str, Segment] = field(default_factory=dict)
    sites: dict[str, Site] = field(default_factory=dict)
    viewpoints: list[Viewpoint] = field(default_factory=list)
    displacers: list[Displacer] = field(default_factory=list)
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    # "1.1" flavour: PROTO Humanoid/Joint (VRML97); "2.0": HAnimHumanoid (X3D)
    flavour: str = "1.1"
    span: Span | None = None
    node: Node | None = None
    # canonical / alias / file name -> file name; filled by humanoid.py
    lookup: dict[str, str] = field(default_factory=dict)

    def joint(self, name: str) -> Joint | None:
        """The joint a script means by `name` (file name, 1.1 name, 2.0 name or alias)."""
        key = self.lookup.get(name, name)
        return self.joints.get(key)

    @property
    def root(self) -> Joint | None:
        for j in self.joints.values():
            if j.parent is None:
                return j
        return None

    def script_names(self) -> list[str]:
        """Every name a script may use for a joint of this humanoid (for did-you-mean)."""
        return sorted(set(self.lookup) | set(self.joints))
