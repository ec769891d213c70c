"""Triangle meshes for generated assets: building, checking, mass properties and OBJ text.

Vertices are snapped to a 1 µm grid as they are added, and OBJ files print them with 6 decimals,
so a file read back gives the very floats the generator used: checks and mass properties computed
here hold for the committed files too.

Mass properties use the divergence theorem over the signed tetrahedra (origin, a, b, c) of a closed
mesh; the covariance of one tetrahedron is ``det(A) A C0 A^T`` with ``C0`` the covariance of the
unit tetrahedron (Blow & Binstock, "How to find the inertia tensor (or other mass properties) of a
3D solid body represented by a triangle mesh", 2004).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

GRID_M = 1e-6
"""Vertex grid, metres; matches the 6 decimals printed in OBJ files."""

_UNIT_TET_COVARIANCE = np.array([[2.0, 1.0, 1.0], [1.0, 2.0, 1.0], [1.0, 1.0, 2.0]]) / 120.0


def snap_m(value_m: float) -> int:
    """Grid index (integer micrometres) of a coordinate in metres."""
    return int(round(value_m / GRID_M))


@dataclass(frozen=True)
class TriangleMesh:
    """An indexed triangle mesh.

    Attributes:
        vertices_m: (N, 3) vertex positions, metres.
        triangles: (M, 3) vertex indices, counter-clockwise seen from outside.
        corner_normals: (M, 3, 3) unit normal at each corner of each triangle, or None.
    """

    vertices_m: np.ndarray
    triangles: np.ndarray
    corner_normals: np.ndarray | None = None


class MeshBuilder:
    """Collects vertices (merged on the 1 µm grid) and triangles."""

    def __init__(self) -> None:
        self._index: dict[tuple[int, int, int], int] = {}
        self._keys: list[tuple[int, int, int]] = []
        self._triangles: list[tuple[int, int, int]] = []
        self._normals: list[np.ndarray | None] = []

    def vertex(self, x_m: float, y_m: float, z_m: float) -> int:
        """Index of the vertex at this position, added if new."""
        key = (snap_m(x_m), snap_m(y_m), snap_m(z_m))
        if key not in self._index:
            self._index[key] = len(self._keys)
            self._keys.append(key)
        return self._index[key]

    def position_m(self, index: int) -> np.ndarray:
        """Snapped position of a vertex, metres."""
        return np.array(self._keys[index], dtype=float) * GRID_M

    def triangle(self, a: int, b: int, c: int, corner_normals: np.ndarray | None = None) -> None:
        """Add triangle (a, b, c); ``corner_normals`` (3, 3) overrides the flat face normal."""
        if len({a, b, c}) != 3:
            raise ValueError(f"degenerate triangle {(a, b, c)}")
        self._triangles.append((a, b, c))
        self._normals.append(None if corner_normals is None else np.asarray(corner_normals, dtype=float))

    def quad(self, a: int, b: int, c: int, d: int) -> None:
        """Add the planar quad (a, b, c, d) as two triangles sharing the diagonal a-c."""
        self.triangle(a, b, c)
        self.triangle(a, c, d)

    def build(self) -> TriangleMesh:
        """The mesh; flat face normals wherever no corner normals were given."""
        vertices = np.array(self._keys, dtype=float).reshape(-1, 3) * GRID_M
        triangles = np.array(self._triangles, dtype=np.int64).reshape(-1, 3)
        face = face_normals(vertices, triangles)
        normals = np.repeat(face[:, None, :], 3, axis=1)
        for i, given in enumerate(self._normals):
            if given is not None:
                normals[i] = given
        return TriangleMesh(vertices, triangles, normals)


def face_normals(vertices_m: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unit normals (M, 3) of the triangles, by the right-hand rule."""
    a, b, c = (vertices_m[triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def directed_edge_counts(triangles: np.ndarray) -> Counter:
    """How often each directed edge (i, j) occurs."""
    counts: Counter = Counter()
    for a, b, c in triangles.tolist():
        counts.update(((a, b), (b, c), (c, a)))
    return counts


def is_closed_and_consistent(triangles: np.ndarray) -> bool:
    """True when every edge is shared by exactly two triangles that traverse it in opposite directions."""
    counts = directed_edge_counts(triangles)
    return all(n == 1 and counts.get((j, i), 0) == 1 for (i, j), n in counts.items())


def signed_volume_m3(mesh: TriangleMesh) -> float:
    """Signed volume, cubic metres; positive for a closed mesh with outward normals."""
    v = mesh.vertices_m[mesh.triangles]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def mass_properties(mesh: TriangleMesh, mass_kg: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass and inertia tensor of a solid of uniform density.

    Args:
        mesh: closed mesh with outward normals, metres.
        mass_kg: total mass.

    Returns:
        (com_m, inertia_kgm2): centre of mass (3,) in the mesh frame, and the (3, 3) inertia
        tensor about the centre of mass, axes of the mesh frame.
    """
    v = mesh.vertices_m[mesh.triangles]  # (M, 3 corners, 3 coords)
    det = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2]))
    volume = det.sum() / 6.0
    com = (det[:, None] * v.sum(axis=1)).sum(axis=0) / (24.0 * volume)
    # Covariance (second moment) of each tetrahedron (0, a, b, c): det * A C0 A^T, A = [a b c].
    a_mat = np.transpose(v, (0, 2, 1))
    cov = np.einsum("m,mij,jk,mlk->il", det, a_mat, _UNIT_TET_COVARIANCE, a_mat)
    density = mass_kg / volume
    cov_com = density * cov - mass_kg * np.outer(com, com)
    inertia = np.trace(cov_com) * np.eye(3) - cov_com
    return com, inertia


def _fmt(value: float) -> str:
    text = f"{value:.6f}"
    return "0.000000" if text == "-0.000000" else text


def to_obj(mesh: TriangleMesh, comment: str, with_normals: bool) -> str:
    """OBJ text: ``v`` lines, then (optionally) de-duplicated ``vn`` lines, then ``f`` lines.

    Args:
        mesh: the mesh.
        comment: first-line comment (no newline).
        with_normals: write normals (for rendering); collision meshes do without.
    """
    lines = [f"# {comment}"]
    lines += [f"v {_fmt(x)} {_fmt(y)} {_fmt(z)}" for x, y, z in mesh.vertices_m.tolist()]
    if not with_normals or mesh.corner_normals is None:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.triangles.tolist()]
        return "\n".join(lines) + "\n"
    normal_index: dict[str, int] = {}
    normal_lines: list[str] = []
    face_lines: list[str] = []
    for tri, normals in zip(mesh.triangles.tolist(), mesh.corner_normals.tolist(), strict=True):
        corners = []
        for vertex, normal in zip(tri, normals, strict=True):
            text = " ".join(_fmt(c) for c in normal)
            if text not in normal_index:
                normal_index[text] = len(normal_lines) + 1
                normal_lines.append(f"vn {text}")
            corners.append(f"{vertex + 1}//{normal_index[text]}")
        face_lines.append("f " + " ".join(corners))
    return "\n".join(lines + normal_lines + face_lines) + "\n"


def parse_obj(text: str) -> TriangleMesh:
    """Read the vertices and triangles of OBJ text written by :func:`to_obj` (normals ignored)."""
    vertices: list[list[float]] = []
    triangles: list[list[int]] = []
    for line in text.splitlines():
        fields = line.split()
        if not fields:
            continue
        if fields[0] == "v":
            vertices.append([float(f) for f in fields[1:4]])
        elif fields[0] == "f":
            triangles.append([int(f.split("/")[0]) - 1 for f in fields[1:4]])
    return TriangleMesh(np.array(vertices, dtype=float), np.array(triangles, dtype=np.int64))
