"""3-D convex hulls of small point sets on the 1 µm grid, with exact predicates (pure numpy/stdlib).

Insertion follows the textbook method (de Berg et al., "Computational Geometry", ch. 11): start from
a tetrahedron, then for each point remove the faces it sees and connect their horizon to it.
Points are snapped to the integer-micrometre grid of :mod:`legocli.assets.mesh` and every
orientation test is an exact integer determinant, so the result is convex for the very
coordinates an OBJ file prints, and coplanar points (rows of studs, flat sides) need no
tolerance. Quadratic time, which is fine for the few dozen points of a brick.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from legocli.assets.mesh import GRID_M, TriangleMesh

Point = tuple[int, int, int]


def _sub(a: Point, b: Point) -> Point:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(u: Point, v: Point) -> Point:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _dot(u: Point, v: Point) -> int:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _norm2(u: Point) -> int:
    return _dot(u, u)


def _side(pts: list[Point], face: tuple[int, int, int], q: Point) -> int:
    """Exact sign of q against the face's plane: > 0 in front (outside), 0 on it, < 0 behind."""
    a, b, c = (pts[i] for i in face)
    return _dot(_cross(_sub(b, a), _sub(c, a)), _sub(q, a))


def _initial_tetrahedron(pts: list[Point]) -> list[int]:
    i0 = min(range(len(pts)), key=lambda i: pts[i])
    i1 = max(range(len(pts)), key=lambda i: _norm2(_sub(pts[i], pts[i0])))
    line = _sub(pts[i1], pts[i0])
    i2 = max(range(len(pts)), key=lambda i: _norm2(_cross(line, _sub(pts[i], pts[i0]))))
    i3 = max(range(len(pts)), key=lambda i: abs(_side(pts, (i0, i1, i2), pts[i])))
    if _side(pts, (i0, i1, i2), pts[i3]) == 0:
        raise ValueError("points are coplanar; a 3-D hull needs volume")
    return [i0, i1, i2, i3]


def _incremental_hull(pts: list[Point]) -> list[tuple[int, int, int]]:
    tet = _initial_tetrahedron(pts)
    faces: list[tuple[int, int, int]] = []
    for k in range(4):
        face = tuple(tet[j] for j in range(4) if j != k)
        faces.append(face if _side(pts, face, pts[tet[k]]) < 0 else (face[0], face[2], face[1]))
    for p in range(len(pts)):
        if p in tet:
            continue
        visible = {i for i, f in enumerate(faces) if _side(pts, f, pts[p]) > 0}
        if not visible:
            continue
        visible_edges = set()
        for i in visible:
            a, b, c = faces[i]
            visible_edges.update(((a, b), (b, c), (c, a)))
        horizon = [e for e in sorted(visible_edges) if (e[1], e[0]) not in visible_edges]
        faces = [f for i, f in enumerate(faces) if i not in visible] + [(a, b, p) for a, b in horizon]
    return faces


def convex_hull(points_m: np.ndarray) -> TriangleMesh:
    """Convex hull of points as a closed triangle mesh with outward normals.

    Args:
        points_m: (N, 3) points, metres, N >= 4, not all coplanar; snapped to the 1 µm grid.

    Returns:
        The hull; its vertices are the input points that are hull corners (no point that merely
        lies on a face or an edge), in input order.

    Raises:
        ValueError: when the points span no volume.
    """
    grid = np.round(np.asarray(points_m, dtype=float) / GRID_M).astype(np.int64)
    pts = list(dict.fromkeys(tuple(int(c) for c in row) for row in grid))
    faces = _incremental_hull(pts)
    # Insertion keeps a point that a later point turns into a mere point of a facet or an edge;
    # drop each vertex that the hull of the remaining ones already holds. Dropping such a point
    # leaves the hull as it is, so one pass suffices.
    corners = sorted({i for f in faces for i in f})
    for v in list(corners):
        others = [pts[i] for i in corners if i != v]
        sub_faces = _incremental_hull(others)
        if all(_side(others, f, pts[v]) <= 0 for f in sub_faces):
            keep = [i for i in corners if i != v]
            corners, faces = keep, [tuple(keep[i] for i in f) for f in sub_faces]
    used = sorted({i for f in faces for i in f})
    remap = {old: new for new, old in enumerate(used)}
    vertices = np.array([pts[i] for i in used], dtype=float) * GRID_M
    triangles = np.array([[remap[i] for i in f] for f in faces], dtype=np.int64)
    return TriangleMesh(vertices, triangles)


def _facet_planes(hull: TriangleMesh) -> np.ndarray:
    """Distinct face planes ``n . x <= d`` of a convex mesh on the grid, rows (nx, ny, nz, d)."""
    grid = [tuple(int(c) for c in row) for row in np.round(hull.vertices_m / GRID_M).astype(np.int64)]
    planes: set[tuple[int, int, int, int]] = set()
    for face in hull.triangles.tolist():
        a, b, c = (grid[i] for i in face)
        n = _cross(_sub(b, a), _sub(c, a))
        g = math.gcd(*n)
        n = (n[0] // g, n[1] // g, n[2] // g)
        # Integer normals reduced by their gcd name each facet exactly once, however triangulated.
        planes.add((*n, _dot(n, a)))
    rows = np.array(sorted(planes), dtype=float)
    norms = np.linalg.norm(rows[:, :3], axis=1, keepdims=True)
    return np.hstack([rows[:, :3] / norms, rows[:, 3:] * GRID_M / norms])


def offset_inward(hull: TriangleMesh, distance_m: float) -> TriangleMesh:
    """The convex polytope whose every face plane is moved ``distance_m`` inward.

    Its corners are the points where three moved planes meet and that no moved plane cuts off
    (faces that shrink to nothing drop out); brute force over plane triples is fine for a
    brick's few dozen facets.

    Args:
        hull: a closed convex mesh with outward normals, vertices on the 1 µm grid, metres.
        distance_m: inward offset, smaller than the polytope's inradius.

    Returns:
        The offset polytope as a convex mesh, vertices on the 1 µm grid.

    Raises:
        ValueError: when the offset leaves no volume.
    """
    planes = _facet_planes(hull)
    normals, offsets = planes[:, :3], planes[:, 3] - distance_m
    corners = []
    for i, j, k in itertools.combinations(range(len(planes)), 3):
        a = normals[[i, j, k]]
        if abs(np.linalg.det(a)) < 1e-9:
            continue
        x = np.linalg.solve(a, offsets[[i, j, k]])
        if np.all(normals @ x <= offsets + 1e-9):
            corners.append(x)
    if len(corners) < 4:
        raise ValueError(f"an inward offset of {distance_m} m leaves no volume")
    return convex_hull(np.array(corners))
