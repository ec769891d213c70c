"""Visual and collision meshes of a brick class, built from the catalogue geometry.

Frame and dimensions are the catalogue's (see :mod:`legocli.catalog`): origin at the centre of the
bottom face, z up, x along the short side, y along the long side, metres.

The body is a height field over the footprint: its top is the extrusion along x of a profile
``z = top(y)`` (flat, or flat then a planar or concave slope down to :data:`LIP_HEIGHT_M`). The
visual mesh is built as

* the flat top, cut into one rectangular cell per stud; each cell is triangulated between its
  rectangle and the stud's 16-gon (cell edges carry the points where the 16-gon's rays meet them,
  so neighbouring cells share vertices and no T-junction appears);
* the slope, one planar strip per profile segment; the strip that meets the flat top is zipped to
  the points on that cell edge;
* vertical walls under every outer edge of that top surface, and a bottom fan;
* the studs: walls and caps on the holes of the flat top.

Every edge is therefore shared by exactly two triangles, and the winding is counter-clockwise seen
from outside. The collision mesh is the convex hull of the profile's corners and 8-gon stud tops,
shrunk by the collision margin that Bullet adds back around a convex hull.
"""

from __future__ import annotations

import math

import numpy as np

from legocli.assets.hull import convex_hull, offset_inward
from legocli.assets.mesh import GRID_M, MeshBuilder, TriangleMesh, snap_m
from legocli.catalog import LIP_HEIGHT_M, STUD_RADIUS_M, BrickClass

STUD_SEGMENTS = 16
"""Sides of a stud in the visual mesh."""
COLLISION_STUD_SEGMENTS = 8
"""Sides of a stud top in the collision hull (few vertices keep contacts cheap)."""
COLLISION_MARGIN_M = 0.001
"""Margin PyBullet's URDF loader gives mesh collision shapes (``gUrdfDefaultCollisionMargin``)."""
FILLET_SEGMENTS = 8
"""Planar pieces of each concave (quarter-ellipse) slope."""


def top_profile_m(b: BrickClass) -> list[tuple[float, float]]:
    """The top outline ``(y, z)`` from ``y = -Y/2`` to ``y = +Y/2``, metres.

    A fillet is a quarter ellipse centred above the far end of the slope, at (Y/2, body height):
    it leaves the flat top horizontally and meets the lip vertically, a cove like the course's.
    """
    half_y = b.size_y_m / 2
    top_z = b.body_height_m
    y_start, y_end = b.flat_top_y_range_m()
    drop_z = top_z - LIP_HEIGHT_M
    run_y = half_y - y_end
    angles = [0.5 * math.pi * k / FILLET_SEGMENTS for k in range(1, FILLET_SEGMENTS + 1)]
    cove = [(half_y - run_y * math.cos(t), top_z - drop_z * math.sin(t)) for t in angles]
    flat = [(y_start, top_z), (y_end, top_z)]
    if b.slope == "chamfer":
        return flat + [(half_y, LIP_HEIGHT_M)]
    if b.slope == "fillet":
        return flat + cove
    if b.slope == "twinfillet":
        return [(-y, z) for y, z in reversed(cove)] + flat + cove
    return flat


def _ring_angles(segments: int) -> list[float]:
    # Half a segment of offset keeps stud vertices off the cell's axes and corner diagonals, and
    # the ring stays symmetric about both axes, so neighbouring cells put their ray points alike.
    return [2.0 * math.pi * (k + 0.5) / segments for k in range(segments)]


def _cell_bounds(centres: list[float], low: float, high: float) -> list[float]:
    return [low] + [(a + c) / 2 for a, c in zip(centres, centres[1:], strict=False)] + [high]


def _ray_hit(cx: float, cy: float, angle: float, rect: tuple[float, float, float, float]) -> tuple:
    """Point where the ray from (cx, cy) at ``angle`` leaves the rectangle (x0, x1, y0, y1)."""
    x0, x1, y0, y1 = rect
    dx, dy = math.cos(angle), math.sin(angle)
    tx = (x1 - cx) / dx if dx > 0 else (x0 - cx) / dx
    ty = (y1 - cy) / dy if dy > 0 else (y0 - cy) / dy
    if tx < ty:
        return (x1 if dx > 0 else x0, cy + tx * dy)
    return (cx + ty * dx, y1 if dy > 0 else y0)


class _VisualBuilder:
    """Builds one brick's visual mesh (see the module docstring for the plan)."""

    def __init__(self, b: BrickClass) -> None:
        self.b = b
        self.mesh = MeshBuilder()
        self.half_x = b.size_x_m / 2
        self.half_y = b.size_y_m / 2
        self.top_z = b.body_height_m
        self.top: list[tuple[int, int, int]] = []
        self.ring: set[int] = set()
        # Snapped y of a horizontal cell edge -> vertices on it, for zipping the slope to the flat top.
        self.cell_edge: dict[int, dict[int, int]] = {}

    def build(self) -> TriangleMesh:
        self._flat_top()
        self._slopes()
        for tri in self.top:
            self.mesh.triangle(*self._upward(tri))
        self._walls_and_bottom()
        return self.mesh.build()

    def _upward(self, tri: tuple[int, int, int]) -> tuple[int, int, int]:
        # The top is a height field, so "outside" is wherever the projected winding is positive.
        a, b, c = (self.mesh.position_m(i) for i in tri)
        area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        if abs(area2) < 1e-14:
            raise ValueError(f"{self.b.name}: top triangle with no area")
        return tri if area2 > 0 else (tri[0], tri[2], tri[1])

    def _flat_top(self) -> None:
        studs = self.b.stud_centres_m()
        y_start, y_end = self.b.flat_top_y_range_m()
        xs = sorted({x for x, _ in studs})
        ys = sorted({y for _, y in studs})
        x_bounds = _cell_bounds(xs, -self.half_x, self.half_x)
        y_bounds = _cell_bounds(ys, y_start, y_end)
        for i, cx in enumerate(xs):
            for j, cy in enumerate(ys):
                rect = (x_bounds[i], x_bounds[i + 1], y_bounds[j], y_bounds[j + 1])
                self._cell(cx, cy, rect)

    def _top_vertex(self, x: float, y: float, rect: tuple[float, float, float, float]) -> int:
        index = self.mesh.vertex(x, y, self.top_z)
        if snap_m(y) in (snap_m(rect[2]), snap_m(rect[3])):
            self.cell_edge.setdefault(snap_m(y), {})[snap_m(x)] = index
        return index

    def _cell(self, cx: float, cy: float, rect: tuple[float, float, float, float]) -> None:
        angles = _ring_angles(STUD_SEGMENTS)
        step = 2.0 * math.pi / STUD_SEGMENTS
        r = STUD_RADIUS_M
        inner = [self.mesh.vertex(cx + r * math.cos(t), cy + r * math.sin(t), self.top_z) for t in angles]
        self.ring.update(inner)
        hits = [_ray_hit(cx, cy, t, rect) for t in angles]
        x0, x1, y0, y1 = rect
        corners = [(math.atan2(y - cy, x - cx), x, y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
        for k in range(STUD_SEGMENTS):
            n = (k + 1) % STUD_SEGMENTS
            # Corners whose direction lies strictly inside this segment's wedge, in angular order.
            between = sorted(((t - angles[k]) % (2 * math.pi), x, y) for t, x, y in corners)
            between = [(x, y) for rel, x, y in between if 1e-9 < rel < step - 1e-9]
            chain = [self._top_vertex(x, y, rect) for x, y in [hits[k], *between, hits[n]]]
            for p, q in zip(chain, chain[1:], strict=False):
                self.top.append((inner[k], p, q))
            self.top.append((inner[k], chain[-1], inner[n]))
        self._stud(cx, cy, inner, angles)

    def _stud(self, cx: float, cy: float, inner: list[int], angles: list[float]) -> None:
        r = STUD_RADIUS_M
        cap_z = self.b.height_m
        outer = [self.mesh.vertex(cx + r * math.cos(t), cy + r * math.sin(t), cap_z) for t in angles]
        centre = self.mesh.vertex(cx, cy, cap_z)
        radial = [np.array([math.cos(t), math.sin(t), 0.0]) for t in angles]
        for k in range(STUD_SEGMENTS):
            n = (k + 1) % STUD_SEGMENTS
            # Radial corner normals make the 16-gon shade as a cylinder.
            self.mesh.triangle(inner[k], inner[n], outer[n], np.array([radial[k], radial[n], radial[n]]))
            self.mesh.triangle(inner[k], outer[n], outer[k], np.array([radial[k], radial[n], radial[k]]))
            self.mesh.triangle(centre, outer[k], outer[n])

    def _edge_chain(self, y: float, z: float) -> list[int]:
        """Vertices across the brick at (y, z), ordered by x: the cell points if a cell edge is there."""
        on_cell_edge = abs(z - self.top_z) < GRID_M and snap_m(y) in self.cell_edge
        if on_cell_edge:
            points = self.cell_edge[snap_m(y)]
            return [points[k] for k in sorted(points)]
        return [self.mesh.vertex(-self.half_x, y, z), self.mesh.vertex(self.half_x, y, z)]

    def _slopes(self) -> None:
        profile = top_profile_m(self.b)
        flat = self.b.flat_top_y_range_m()
        for (ya, za), (yb, zb) in zip(profile, profile[1:], strict=False):
            if (ya, yb) == flat and za == zb == self.top_z:
                continue
            self._zip(self._edge_chain(ya, za), self._edge_chain(yb, zb))

    def _zip(self, chain_a: list[int], chain_b: list[int]) -> None:
        """Triangulate the planar strip between two parallel chains, both ordered by x."""
        xa = [self.mesh.position_m(i)[0] for i in chain_a]
        xb = [self.mesh.position_m(i)[0] for i in chain_b]
        i = j = 0
        while i < len(chain_a) - 1 or j < len(chain_b) - 1:
            if j == len(chain_b) - 1 or (i < len(chain_a) - 1 and xa[i + 1] <= xb[j + 1]):
                self.top.append((chain_a[i], chain_a[i + 1], chain_b[j]))
                i += 1
            else:
                self.top.append((chain_a[i], chain_b[j + 1], chain_b[j]))
                j += 1

    def _on_perimeter(self, p: np.ndarray, q: np.ndarray) -> bool:
        for axis, half in ((0, self.half_x), (1, self.half_y)):
            for side in (-half, half):
                if snap_m(p[axis]) == snap_m(side) == snap_m(q[axis]):
                    return True
        return False

    def _walls_and_bottom(self) -> None:
        directed = {(a, b) for tri in self.top for a, b in zip(tri, tri[1:] + tri[:1], strict=True)}
        bottom_centre = self.mesh.vertex(0.0, 0.0, 0.0)
        for p, q in sorted(directed):
            if (q, p) in directed:
                continue
            if p in self.ring and q in self.ring:
                continue  # a stud hole; the stud's wall closes it
            pp, qp = self.mesh.position_m(p), self.mesh.position_m(q)
            if not self._on_perimeter(pp, qp):
                raise ValueError(f"{self.b.name}: open seam in the top surface at {pp}-{qp}")
            p0 = self.mesh.vertex(pp[0], pp[1], 0.0)
            q0 = self.mesh.vertex(qp[0], qp[1], 0.0)
            self.mesh.triangle(q, p, p0)
            self.mesh.triangle(q, p0, q0)
            self.mesh.triangle(bottom_centre, q0, p0)


def visual_mesh(b: BrickClass) -> TriangleMesh:
    """Closed visual mesh of a brick class: body, slope and 16-sided studs, metres, brick frame."""
    return _VisualBuilder(b).build()


def collision_points_m(b: BrickClass) -> np.ndarray:
    """Points whose convex hull is the collision shape: profile corners and 8-gon stud tops, metres."""
    half_x = b.size_x_m / 2
    half_y = b.size_y_m / 2
    outline = [(-half_y, 0.0), (half_y, 0.0)] + top_profile_m(b)
    points = [(x, y, z) for y, z in outline for x in (-half_x, half_x)]
    r = STUD_RADIUS_M
    angles = _ring_angles(COLLISION_STUD_SEGMENTS)
    for cx, cy in b.stud_centres_m():
        points += [(cx + r * math.cos(t), cy + r * math.sin(t), b.height_m) for t in angles]
    # Snap first, so the hull is convex for the very coordinates the OBJ file prints.
    return np.array([[snap_m(c) * GRID_M for c in p] for p in points])


def collision_mesh(b: BrickClass) -> TriangleMesh:
    """Convex collision mesh of a brick class (closed, outward normals), metres, brick frame.

    It is the hull of :func:`collision_points_m` shrunk by :data:`COLLISION_MARGIN_M`: Bullet
    inflates a convex hull by its margin, so the shape it collides with has the catalogue size
    (with edges rounded by the margin) and a standing brick rests with its bottom at z = 0.
    """
    return offset_inward(convex_hull(collision_points_m(b)), COLLISION_MARGIN_M)
