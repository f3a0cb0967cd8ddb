"""A humanoid's segment geometry in; triangle meshes, each placed in its joint's own frame, out (for formats with nodes but no VRML geometry, glTF).

The H-Anim segment geometry is written in the humanoid's coordinates (every
joint is at rest, only its `center` differs), under Transforms, Groups and
Shapes. `segment_shapes` walks one segment's subtree, composes the
Transforms, triangulates what it can (IndexedFaceSet, Box, Sphere, Cylinder,
Cone) and gives each Shape with the matrix that places it in the frame whose
origin is the joint centre, which is where a node-per-joint format puts it.
A Shape that the file USEs again is triangulated once (`ShapeCache`), so an
avatar built from one unit sphere stays small. Everything it cannot convert
(other geometry, PROTO instances that are not expanded, textures) is a
warning naming the node, never an error: a player shows the rest.

Colours: VRML97/X3D Material colours are display (sRGB) values; glTF's
baseColorFactor is linear, so `Mesh.color` is converted here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..avatar.scene import Node, NodeList, Use, Values
from ..diagnostics import Diagnostic, warning

GROUPS = {"Group", "Transform", "Collision", "Anchor", "Billboard", "StaticGroup", "Switch", "LOD",
          "Segment", "HAnimSegment"}
SKIPPED = {"Site", "HAnimSite", "Joint", "HAnimJoint", "Viewpoint", "Script", "TimeSensor",
           "TouchSensor", "ProximitySensor", "WorldInfo", "NavigationInfo", "Background",
           "DirectionalLight", "PointLight", "SpotLight", "Sound", "Displacer", "HAnimDisplacer",
           "OrientationInterpolator", "PositionInterpolator", "ScalarInterpolator",
           "CoordinateInterpolator", "NormalInterpolator", "ColorInterpolator", "ROUTE"}
ROUND = 24  # facets around a sphere, cylinder or cone


@dataclass(frozen=True, eq=False)
class Mesh:
    """One triangulated Shape, ready for a vertex buffer."""

    positions: np.ndarray  # (n, 3) float32 metres, in the joint's frame (origin at its centre)
    normals: np.ndarray  # (n, 3) float32 unit
    indices: np.ndarray  # (m, 3) uint16 (fewer than 65535 vertices) or uint32, counter-clockwise seen from outside
    color: tuple[float, float, float, float]  # linear RGBA (alpha = 1 - transparency)
    roughness: float  # 0..1, from the Material's shininess
    double_sided: bool  # the Shape's geometry was solid FALSE

    def __post_init__(self) -> None:
        n = len(self.positions)
        if self.positions.shape != (n, 3) or self.normals.shape != (n, 3):
            raise ValueError("positions and normals must be (n, 3)")
        if self.indices.ndim != 2 or self.indices.shape[1] != 3 or (self.indices.size and self.indices.max() >= n):
            raise ValueError("indices must be (m, 3) into the vertices")


def _floats(node: Node, name: str, default: list[float]) -> list[float]:
    value = node.get(name)
    if isinstance(value, Values) and value.items:
        try:
            return [float(v) for v in value.items]
        except (TypeError, ValueError):
            return default
    return default


def _node(value) -> Node | None:
    if isinstance(value, Use):
        return value.node
    return value if isinstance(value, Node) else None


def _children(node: Node) -> list[Node]:
    out = []
    for key in ("children", "choice", "level"):
        value = node.get(key)
        items = value.nodes if isinstance(value, NodeList) else [value]
        out.extend(n for n in (_node(v) for v in items) if n is not None)
    if node.type == "Switch":
        which = int(_floats(node, "whichChoice", [-1])[0])
        return [out[which]] if 0 <= which < len(out) else []
    if node.type == "LOD":
        return out[:1]
    return out


def _rotation_matrix(axis_angle: list[float]) -> np.ndarray:
    x, y, z, angle = (axis_angle + [0, 0, 1, 0])[:4]
    norm = math.sqrt(x * x + y * y + z * z)
    if norm < 1e-12 or abs(angle) < 1e-12:
        return np.eye(3)
    x, y, z = x / norm, y / norm, z / norm
    c, s = math.cos(angle), math.sin(angle)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def _affine(linear: np.ndarray | None = None, shift=(0.0, 0.0, 0.0)) -> np.ndarray:
    m = np.eye(4)
    if linear is not None:
        m[:3, :3] = linear
    m[:3, 3] = shift
    return m


def transform_matrix(node: Node) -> np.ndarray:
    """A Transform's 4x4 matrix: T C R SR S -SR -C (VRML97 6.52)."""
    t = _floats(node, "translation", [0, 0, 0])[:3]
    c = _floats(node, "center", [0, 0, 0])[:3]
    r = _rotation_matrix(_floats(node, "rotation", [0, 0, 1, 0]))
    s = np.diag(_floats(node, "scale", [1, 1, 1])[:3])
    sr = _rotation_matrix(_floats(node, "scaleOrientation", [0, 0, 1, 0]))
    neg_c = [-v for v in c]
    return (_affine(None, t) @ _affine(None, c) @ _affine(r) @ _affine(sr) @ _affine(s)
            @ _affine(sr.T) @ _affine(None, neg_c))


@dataclass(frozen=True, eq=False)
class Placed:
    """One Shape instance: its mesh (in the Shape's own coordinates) and where it sits."""

    mesh: Mesh
    matrix: np.ndarray  # (4, 4) float, column vectors: Shape coordinates -> the joint's frame
    shape: Node  # the Shape node (one per DEF, shared by its USEs)


class ShapeCache:
    """Triangulated Shapes by node identity, for one emit: a USEd Shape is converted once."""

    def __init__(self, warnings: list[Diagnostic]) -> None:
        self.warnings = warnings
        self._meshes: dict[int, Mesh | None] = {}
        self._left_out: dict[str, tuple[Node, int]] = {}  # what -> (first node, count)

    def mesh(self, shape: Node) -> Mesh | None:
        if id(shape) not in self._meshes:
            self._meshes[id(shape)] = _shape(shape, self)
        return self._meshes[id(shape)]

    def left_out(self, what: str, node: Node) -> None:
        """Note a node not converted; `report` gives one warning per kind, at its first place."""
        first, count = self._left_out.get(what, (node, 0))
        self._left_out[what] = (first, count + 1)

    def report(self) -> None:
        for what, (node, count) in self._left_out.items():
            times = f" ({count} in all)" if count > 1 else ""
            self.warnings.append(warning(f"{what} not converted{times}", node.span))
        self._left_out.clear()


def segment_shapes(segment: Node, origin, cache: ShapeCache) -> list[Placed]:
    """The triangulated Shapes under a segment node, placed in the frame whose origin is `origin` (the joint centre)."""
    out: list[Placed] = []
    start = _affine(None, [-float(v) for v in origin])
    _visit(segment, start, out, cache, set())
    return out


def _visit(node: Node, matrix: np.ndarray, out: list[Placed], cache: ShapeCache, seen: set) -> None:
    if id(node) in seen:  # a USE cycle in a hostile file
        return
    seen = seen | {id(node)}
    if node.type == "Transform":
        matrix = matrix @ transform_matrix(node)
    if node.type in GROUPS:
        for child in _children(node):
            _visit(child, matrix, out, cache, seen)
    elif node.type == "Shape":
        mesh = cache.mesh(node)
        if mesh is not None:
            out.append(Placed(mesh, matrix, node))
    elif node.type not in SKIPPED:
        cache.left_out(f"{node.type} node (only Shapes under Transforms and Groups are converted)", node)


def _shape(shape: Node, cache: ShapeCache) -> Mesh | None:
    geometry = _node(shape.get("geometry"))
    if geometry is None:
        return None
    maker = _MAKERS.get(geometry.type)
    if maker is None:
        cache.left_out(f"{geometry.type} geometry", geometry)
        return None
    made = maker(geometry)
    if made is None:
        return None
    positions, normals, indices = made
    color, roughness = _material(shape, cache)
    solid = geometry.get("solid")
    double = isinstance(solid, Values) and solid.items[:1] == [False]
    index_type = np.uint16 if len(positions) < 65535 else np.uint32
    return Mesh(np.asarray(positions, dtype=np.float32), np.asarray(normals, dtype=np.float32),
                np.ascontiguousarray(indices, dtype=index_type), color, roughness, double)


def bake(placed: Placed) -> Mesh:
    """The mesh with its matrix applied (for a placement a node's TRS cannot express)."""
    mesh, matrix = placed.mesh, placed.matrix
    homog = np.c_[mesh.positions, np.ones(len(mesh.positions))] @ matrix.T
    linear = matrix[:3, :3]
    det = np.linalg.det(linear)
    normal_matrix = np.linalg.inv(linear).T if abs(det) > 1e-18 else linear
    indices = mesh.indices[:, ::-1] if det < 0 else mesh.indices  # a mirror turns the winding over
    return Mesh(homog[:, :3].astype(np.float32), _unit_rows(mesh.normals @ normal_matrix.T).astype(np.float32),
                np.ascontiguousarray(indices), mesh.color, mesh.roughness, mesh.double_sided)


def trs(matrix: np.ndarray) -> tuple[list[float], list[float], list[float]] | None:
    """(translation, rotation x y z w, scale) of an affine matrix, or None when it shears."""
    linear = matrix[:3, :3]
    scale = np.linalg.norm(linear, axis=0)
    if np.any(scale < 1e-12):
        return None
    rot = linear / scale
    if np.linalg.det(rot) < 0:
        scale[0], rot[:, 0] = -scale[0], -rot[:, 0]
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6):
        return None
    w = np.sqrt(max(0.0, 1.0 + rot[0, 0] + rot[1, 1] + rot[2, 2])) / 2
    if w > 1e-6:
        x = (rot[2, 1] - rot[1, 2]) / (4 * w)
        y = (rot[0, 2] - rot[2, 0]) / (4 * w)
        z = (rot[1, 0] - rot[0, 1]) / (4 * w)
    else:  # a half turn: the axis from the largest diagonal entry
        k = int(np.argmax(np.diag(rot)))
        axis = np.zeros(3)
        axis[k] = np.sqrt(max(0.0, (1 + 2 * rot[k, k] - np.trace(rot)))) / 2
        for j in range(3):
            if j != k:
                axis[j] = (rot[j, k] + rot[k, j]) / (4 * axis[k])
        x, y, z = axis
    q = np.array([x, y, z, w])
    q /= np.linalg.norm(q)
    return matrix[:3, 3].tolist(), q.tolist(), scale.tolist()


def _srgb_to_linear(c: float) -> float:
    c = min(1.0, max(0.0, c))
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _material(shape: Node, cache: ShapeCache) -> tuple[tuple[float, float, float, float], float]:
    appearance = _node(shape.get("appearance"))
    material = _node(appearance.get("material")) if appearance is not None else None
    if appearance is not None:
        texture = _node(appearance.get("texture"))
        if texture is not None:
            urls = texture.get("url")
            what = f" '{urls.items[0]}'" if isinstance(urls, Values) and urls.items else ""
            cache.left_out(f"{texture.type}{what} (the mesh keeps its Material colour)", texture)
    if material is None:  # VRML97: no material means unlit white
        return (1.0, 1.0, 1.0, 1.0), 1.0
    r, g, b = (_floats(material, "diffuseColor", [0.8, 0.8, 0.8]) + [0.8, 0.8])[:3]
    alpha = 1.0 - min(1.0, max(0.0, _floats(material, "transparency", [0.0])[0]))
    shininess = min(1.0, max(0.0, _floats(material, "shininess", [0.2])[0]))
    color = (_srgb_to_linear(r), _srgb_to_linear(g), _srgb_to_linear(b), alpha)
    return tuple(round(c, 4) for c in color), round(1.0 - 0.8 * shininess, 4)


# ------------------------------------------------------------------ geometry makers

def _face_set(node: Node):
    coord = _node(node.get("coord"))
    points = np.asarray(_floats(coord, "point", []) if coord is not None else [], dtype=float)
    if points.size < 9 or points.size % 3:
        return None
    points = points.reshape(-1, 3)
    raw = node.get("coordIndex")
    index = [int(v) for v in raw.items] if isinstance(raw, Values) else []
    triangles: list[tuple[int, int, int]] = []
    polygon: list[int] = []
    for i in index + [-1]:
        if i < 0:
            triangles.extend((polygon[0], polygon[k], polygon[k + 1]) for k in range(1, len(polygon) - 1))
            polygon = []
        elif i < len(points):
            polygon.append(i)
    if not triangles:
        return None
    tri = np.asarray(triangles, dtype=np.int64)
    ccw = node.get("ccw")
    if isinstance(ccw, Values) and ccw.items[:1] == [False]:
        tri = tri[:, ::-1]
    face = np.cross(points[tri[:, 1]] - points[tri[:, 0]], points[tri[:, 2]] - points[tri[:, 0]])
    if _floats(node, "creaseAngle", [0.0])[0] > 0.01:
        # Smooth: vertices shared, each normal the area-weighted mean of the faces meeting there.
        normals = np.zeros_like(points)
        for k in range(3):
            np.add.at(normals, tri[:, k], face)
        return points, _unit_rows(normals), tri
    # Flat (creaseAngle 0, the default): each triangle gets its own three vertices.
    return points[tri.reshape(-1)], _unit_rows(np.repeat(face, 3, axis=0)), np.arange(tri.size).reshape(-1, 3)


def _unit_rows(v: np.ndarray) -> np.ndarray:
    lengths = np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(lengths > 1e-15, v / np.maximum(lengths, 1e-15), [0.0, 1.0, 0.0])


def _box(node: Node):
    sx, sy, sz = (np.asarray(_floats(node, "size", [2, 2, 2])[:3]) / 2).tolist()
    positions, normals, indices = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(n, u)
            base = len(positions)
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                positions.append((n + a * u + b * v) * (sx, sy, sz))
                normals.append(n)
            indices += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.asarray(positions), np.asarray(normals), np.asarray(indices)


def _sphere(node: Node):
    radius = _floats(node, "radius", [1.0])[0]
    rings, segments = ROUND // 2, ROUND
    theta = np.linspace(0, math.pi, rings + 1)
    phi = np.linspace(0, 2 * math.pi, segments + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    normals = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], axis=-1).reshape(-1, 3)
    indices = []
    for i in range(rings):
        for j in range(segments):
            a, b = i * (segments + 1) + j, (i + 1) * (segments + 1) + j
            indices += [(a, b, a + 1), (a + 1, b, b + 1)]
    return normals * radius, normals, np.asarray(indices)


def _round_solid(radius_bottom: float, radius_top: float, height: float, caps: tuple[bool, bool]):
    """A cylinder or cone along +Y centred on the origin (VRML97 6.10, 6.17)."""
    phi = np.linspace(0, 2 * math.pi, ROUND + 1)
    ring = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], axis=-1)
    slope = (radius_bottom - radius_top) / height if height else 0.0
    side_normal = ring + np.array([0.0, slope, 0.0])
    side_normal /= np.linalg.norm(side_normal, axis=1, keepdims=True)
    bottom = ring * radius_bottom + [0, -height / 2, 0]
    top = ring * radius_top + [0, height / 2, 0]
    positions = [bottom, top]
    normals = [side_normal, side_normal]
    n = ROUND + 1
    indices = [(j, j + 1, n + j) for j in range(ROUND)] + [(j + 1, n + j + 1, n + j) for j in range(ROUND)]
    for is_top, (radius, y, keep) in enumerate(((radius_bottom, -height / 2, caps[0]),
                                                (radius_top, height / 2, caps[1]))):
        if not keep or radius <= 0:
            continue
        base = sum(len(p) for p in positions)
        up = 1.0 if is_top else -1.0
        positions.append(np.vstack([[0, y, 0], ring * radius + [0, y, 0]]))
        normals.append(np.tile([0, up, 0], (n + 1, 1)))
        for j in range(ROUND):
            tri = (base, base + 1 + j, base + 2 + j)
            indices.append(tri if is_top else (tri[0], tri[2], tri[1]))
    return np.vstack(positions), np.vstack(normals), np.asarray(indices)


def _flag(node: Node, name: str) -> bool:
    value = node.get(name)
    return not (isinstance(value, Values) and value.items[:1] == [False])


def _cylinder(node: Node):
    r = _floats(node, "radius", [1.0])[0]
    h = _floats(node, "height", [2.0])[0]
    return _round_solid(r, r, h, (_flag(node, "bottom"), _flag(node, "top")))


def _cone(node: Node):
    r = _floats(node, "bottomRadius", [1.0])[0]
    h = _floats(node, "height", [2.0])[0]
    return _round_solid(r, 0.0, h, (_flag(node, "bottom"), False))


_MAKERS = {"IndexedFaceSet": _face_set, "Box": _box, "Sphere": _sphere, "Cylinder": _cylinder,
           "Cone": _cone}
