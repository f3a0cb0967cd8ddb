"""Shape descriptions in, scene-tree nodes out: ellipsoids and generated meshes for the avatars' segments.

A body part is either an `Ellipsoid` (written as a scaled, rotated unit
`Sphere`, a few bytes) or a `Mesh` (an `IndexedFaceSet` for tapered limbs,
torso slices, eyelids). Both are given in humanoid coordinates at rest, so a
part placed in a Segment follows its Joint when the joint turns. Appearances
are written once with DEF and re-used with USE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from step2vrml.avatar.scene import Node, NodeList, Use, Values

DIGITS = 4  # 0.1 mm: plenty for a body, and short, reproducible numbers

# name -> (diffuseColor, specularColor, shininess); DEF name is "app_" + name.
MATERIALS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float], float]] = {
    "skin": ((0.86, 0.66, 0.53), (0.15, 0.12, 0.1), 0.15),
    "shirt": ((0.16, 0.3, 0.52), (0.1, 0.1, 0.1), 0.1),
    "trousers": ((0.2, 0.2, 0.24), (0.05, 0.05, 0.05), 0.1),
    "shoes": ((0.12, 0.08, 0.06), (0.3, 0.3, 0.3), 0.4),
    "hair": ((0.22, 0.14, 0.08), (0.1, 0.08, 0.06), 0.2),
    "eye_white": ((0.96, 0.96, 0.94), (0.5, 0.5, 0.5), 0.6),
    "iris": ((0.3, 0.2, 0.1), (0.4, 0.4, 0.4), 0.6),
    "pupil": ((0.02, 0.02, 0.02), (0.6, 0.6, 0.6), 0.8),
    "brow": ((0.16, 0.1, 0.06), (0.0, 0.0, 0.0), 0.0),
    "lips": ((0.72, 0.3, 0.3), (0.2, 0.1, 0.1), 0.3),
}


@dataclass
class Ellipsoid:
    """A solid ellipsoid: unit sphere scaled by `radii` along the columns of `rotation`."""

    center: np.ndarray  # (3,) metres
    rotation: np.ndarray  # (3, 3) orthonormal, det +1; column i is semi-axis i's direction
    radii: tuple[float, float, float]  # metres, along the rotation's columns
    material: str


@dataclass
class Rod:
    """A solid elliptic cylinder: unit Cylinder (radius 1, height 2) scaled by `radii` (x, half length, z)."""

    center: np.ndarray  # (3,) metres, middle of the axis
    rotation: np.ndarray  # (3, 3); column 1 is the axis direction
    radii: tuple[float, float, float]  # metres: across (column 0), half length, across (column 2)
    material: str


@dataclass
class Mesh:
    """A polygon mesh; faces wind counter-clockwise seen from outside (VRML `ccw TRUE`)."""

    vertices: np.ndarray  # (n, 3) metres
    faces: list[tuple[int, ...]]  # vertex indices per face
    material: str
    solid: bool = True  # False for open surfaces seen from both sides (eyelids)
    crease_angle: float = 1.2  # radians: smooth shading across gentler edges
    normals: np.ndarray | None = None  # (n, 3) unit, per vertex; None lets the player compute them


Part = Ellipsoid | Rod | Mesh


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def frame_along(direction, reference=(1.0, 0.0, 0.0)) -> np.ndarray:
    """Rotation whose Y column is `direction` and whose X column is as close to `reference` as possible."""
    y = unit(direction)
    ref = np.asarray(reference, dtype=float)
    x = ref - np.dot(ref, y) * y
    if np.linalg.norm(x) < 1e-6:  # reference parallel to the direction: any perpendicular will do
        x = np.cross(y, [0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.cross(y, [1.0, 0.0, 0.0])
    x = unit(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


def ellipsoid_between(a, b, r_x: float, r_z: float, material: str, overhang: float = 0.0,
                      reference=(1.0, 0.0, 0.0)) -> Ellipsoid:
    """An ellipsoid spanning a -> b (plus `overhang` metres at each end), r_x/r_z across it."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    length = float(np.linalg.norm(b - a))
    return Ellipsoid((a + b) / 2, frame_along(b - a, reference), (r_x, length / 2 + overhang, r_z), material)


def rod_between(a, b, r_x: float, r_z: float, material: str, reference=(1.0, 0.0, 0.0)) -> Rod:
    """A cylinder from a to b with elliptic section r_x by r_z."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    length = float(np.linalg.norm(b - a))
    return Rod((a + b) / 2, frame_along(b - a, reference), (r_x, length / 2, r_z), material)


def sphere(center, radius: float, material: str) -> Ellipsoid:
    return Ellipsoid(np.asarray(center, dtype=float), np.eye(3), (radius, radius, radius), material)


def ellipsoid(center, radii, material: str, rotation=None) -> Ellipsoid:
    rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    return Ellipsoid(np.asarray(center, dtype=float), rot, tuple(float(r) for r in radii), material)


def ring(center, e1, e2, r1: float, r2: float, sides: int) -> np.ndarray:
    """`sides` points of the ellipse center + r1 cos(t) e1 + r2 sin(t) e2, t from 0."""
    t = np.arange(sides) * (2 * math.pi / sides)
    return (np.asarray(center, dtype=float)[None, :]
            + np.outer(r1 * np.cos(t), e1) + np.outer(r2 * np.sin(t), e2))


def loft(rings: list[np.ndarray], material: str, cap_start: bool = True, cap_end: bool = True,
         own_cap_vertices: bool = False) -> Mesh:
    """A closed tube through equal-sized rings; caps are polygons over the first and last ring.

    Faces point outward when each ring is drawn with e2 = e1 x (direction of
    travel), as `limb` and `torso_slice` do. With `own_cap_vertices` (limbs)
    a cap has its own copy of its ring's vertices: X3DOM smooths every edge
    when creaseAngle > 0 (it reads the field as on/off), and a cap sharing
    the tube's vertices tilted the rim's normals along the bone, which drew
    a dark crescent where a bent joint shows the end of a tube. The torso's
    slices keep shared rims (their caps are inside the body), which keeps
    the files small.
    """
    sides = len(rings[0])
    vertices = [*rings]
    faces: list[tuple[int, ...]] = []
    for i in range(len(rings) - 1):
        lo, hi = i * sides, (i + 1) * sides
        for k in range(sides):
            k1 = (k + 1) % sides
            faces.append((lo + k, hi + k, hi + k1, lo + k1))
    count = len(rings) * sides
    if cap_start:
        start = count if own_cap_vertices else 0
        if own_cap_vertices:
            vertices.append(rings[0])
            count += sides
        faces.append(tuple(range(start, start + sides)))
    if cap_end:
        start = count if own_cap_vertices else (len(rings) - 1) * sides
        if own_cap_vertices:
            vertices.append(rings[-1])
        faces.append(tuple(start + k for k in reversed(range(sides))))
    return Mesh(np.vstack(vertices), faces, material)


def limb(a, b, profile: list[tuple[float, float, float]], material: str, sides: int = 12,
         reference=(1.0, 0.0, 0.0)) -> Mesh:
    """A tapered tube along a -> b: profile rows (t in [0, 1] along the bone, r across X, r across Z)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    frame = frame_along(b - a, reference)
    e1, e2 = frame[:, 0], frame[:, 2]  # frame_along gives e2 = e1 x direction, as loft() wants
    rings = [ring(a + t * (b - a), e1, e2, r1, r2, sides) for t, r1, r2 in profile]
    return loft(rings, material, own_cap_vertices=True)


Row = tuple[float, float, float, float]  # (y, half width, front z, back z), metres


def _section(row: Row, sides: int) -> np.ndarray:
    y, half_width, z_front, z_back = row
    # e2 = +X x up = +Z, as loft() wants for outward faces.
    return ring((0.0, y, (z_front + z_back) / 2), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0),
                half_width, (z_front - z_back) / 2, sides)


def torso_slice(rows: list[Row], material: str, sides: int = 16,
                before: Row | None = None, after: Row | None = None) -> Mesh:
    """A horizontal-section tube through `rows`, bottom to top.

    Its normals are those of the whole torso surface: `before` and `after`
    are the neighbouring pieces' rows next to this one's ends, so adjacent
    pieces shade as one surface instead of showing a band at each seam.
    """
    mesh = loft([_section(row, sides) for row in rows], material)
    mesh.normals = _section_normals(rows, before, after, sides)
    return mesh


def _section_normals(rows: list[Row], before: Row | None, after: Row | None, sides: int) -> np.ndarray:
    t = np.arange(sides) * (2 * math.pi / sides)
    normals = []
    for i, row in enumerate(rows):
        below = rows[i - 1] if i > 0 else (before or row)
        above = rows[i + 1] if i + 1 < len(rows) else (after or row)
        along_profile = _section(above, sides) - _section(below, sides)
        _, half_width, z_front, z_back = row
        around = np.column_stack([-half_width * np.sin(t), np.zeros(sides), (z_front - z_back) / 2 * np.cos(t)])
        n = np.cross(along_profile, around)
        normals.append(n / np.linalg.norm(n, axis=1)[:, None])
    return np.vstack(normals)


def spherical_cap(center, radius: float, pole, front, max_angle: float, material: str,
                  rings_n: int = 5, sides: int = 12) -> Mesh:
    """The part of a sphere within `max_angle` of `pole` (an eyelid), seen from both sides.

    `front` fixes where the azimuth starts so the mesh is deterministic.
    """
    frame = frame_along(pole, front)
    e1, axis, e2 = frame[:, 0], frame[:, 1], frame[:, 2]
    c = np.asarray(center, dtype=float)
    vertices = [c + radius * axis]
    for i in range(1, rings_n + 1):
        polar = max_angle * i / rings_n
        for k in range(sides):
            az = 2 * math.pi * k / sides
            d = math.cos(polar) * axis + math.sin(polar) * (math.cos(az) * e1 + math.sin(az) * e2)
            vertices.append(c + radius * d)
    faces: list[tuple[int, ...]] = []
    for k in range(sides):
        faces.append((0, 1 + (k + 1) % sides, 1 + k))
    for i in range(rings_n - 1):
        lo, hi = 1 + i * sides, 1 + (i + 1) * sides
        for k in range(sides):
            k1 = (k + 1) % sides
            faces.append((lo + k, lo + k1, hi + k1, hi + k))
    return Mesh(np.array(vertices), faces, material, solid=False)


def mesh_volume(mesh: Mesh) -> float:
    """Signed volume (m^3): positive when every face points outward (a closed mesh)."""
    v = mesh.vertices
    total = 0.0
    for face in mesh.faces:
        p0 = v[face[0]]
        for i in range(1, len(face) - 1):
            total += float(np.dot(p0, np.cross(v[face[i]], v[face[i + 1]])))
    return total / 6.0


def axis_angle(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """VRML SFRotation (x, y, z, angle in radians) of a rotation matrix; identity gives 0 0 1 0."""
    r = np.asarray(rotation, dtype=float)
    cos_angle = max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0))
    angle = math.acos(cos_angle)
    if angle < 1e-9:
        return (0.0, 0.0, 1.0, 0.0)
    if math.pi - angle < 1e-6:  # near a half turn the antisymmetric part vanishes
        axis = np.sqrt(np.maximum((np.diag(r) + 1.0) / 2.0, 0.0))
        i = int(np.argmax(axis))
        for j in range(3):
            if j != i:
                axis[j] = math.copysign(axis[j], r[i, j])
        axis = unit(axis)
    else:
        axis = unit([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return (*(float(c) for c in axis), angle)


def num(x: float, digits: int = DIGITS) -> float | int:
    """A short, stable number: rounded, -0 folded to 0, whole numbers as ints."""
    value = round(float(x), digits) + 0.0
    return int(value) if value.is_integer() else value


def values(*xs: float, digits: int = DIGITS) -> Values:
    return Values([num(x, digits) for x in xs])


@dataclass
class AppearanceBook:
    """Writes each material's Appearance once (DEF) and USEs it afterwards, in document order.

    `palette` overrides entries of MATERIALS for one body (other clothes, hair).
    """

    palette: dict = field(default_factory=dict)
    written: set[str] = field(default_factory=set)

    def get(self, material: str) -> Node | Use:
        name = f"app_{material}"
        if material in self.written:
            return Use(name)
        self.written.add(material)
        diffuse, specular, shininess = self.palette.get(material, MATERIALS[material])
        mat = Node("Material", {
            "diffuseColor": values(*diffuse, digits=3),
            "specularColor": values(*specular, digits=3),
            "shininess": values(shininess, digits=3),
        })
        return Node("Appearance", {"material": mat}, def_name=name)

    def unit_shape(self, material: str, primitive: str) -> Node | Use:
        """A unit Sphere (radius 1) or Cylinder (radius 1, height 2) Shape in `material`, DEF'd once."""
        name = f"unit_{material}_{primitive.lower()}"
        if name in self.written:
            return Use(name)
        self.written.add(name)
        geometry = Node(primitive, {"radius": Values([1])} | ({"height": Values([2])} if primitive == "Cylinder" else {}))
        return Node("Shape", {"appearance": self.get(material), "geometry": geometry}, def_name=name)


def part_node(part: Part, book: AppearanceBook) -> Node:
    """The scene node that draws one part."""
    return _PART_WRITERS[type(part)](part, book)


def _ellipsoid_node(part: Ellipsoid, book: AppearanceBook) -> Node:
    return _scaled_unit(part.center, part.rotation, part.radii, book.unit_shape(part.material, "Sphere"))


def _rod_node(part: Rod, book: AppearanceBook) -> Node:
    return _scaled_unit(part.center, part.rotation, part.radii, book.unit_shape(part.material, "Cylinder"))


def _scaled_unit(center, rotation, radii, shape: Node | Use) -> Node:
    """Transform { translation rotation scale children <unit shape> }: one shared Shape, many placements."""
    fields: dict = {"translation": values(*center)}
    axis_and_angle = axis_angle(rotation)
    if axis_and_angle[3] != 0.0:
        fields["rotation"] = values(*axis_and_angle)
    fields["scale"] = values(*radii)
    fields["children"] = NodeList([shape], bracketed=False)
    return Node("Transform", fields)


def _mesh_node(part: Mesh, book: AppearanceBook) -> Node:
    points = [num(c) for p in part.vertices for c in p]
    index: list[int] = []
    for face in part.faces:
        index.extend(int(i) for i in face)
        index.append(-1)
    geometry_fields: dict = {"coord": Node("Coordinate", {"point": Values(points, bracketed=True)})}
    if part.normals is not None:
        vectors = [num(c, 3) for n in part.normals for c in n]
        geometry_fields["normal"] = Node("Normal", {"vector": Values(vectors, bracketed=True)})
    geometry_fields |= {
        "coordIndex": Values(index, bracketed=True),
        "creaseAngle": values(part.crease_angle, digits=3),
    }
    if not part.solid:
        geometry_fields["solid"] = Values([False])
    return Node("Shape", {"appearance": book.get(part.material),
                          "geometry": Node("IndexedFaceSet", geometry_fields)})


_PART_WRITERS = {Ellipsoid: _ellipsoid_node, Rod: _rod_node, Mesh: _mesh_node}
