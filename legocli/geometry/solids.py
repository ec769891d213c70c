"""Convex solids in 3-D (boxes, convex hulls): how deep two of them interpenetrate.

The test is the separating axis theorem: two convex polyhedra are disjoint iff their projections on
one of these axes do not overlap: the face normals of each, and the cross products of an edge
direction of one with an edge direction of the other (S. Gottschalk, M. C. Lin and D. Manocha,
"OBBTree", SIGGRAPH 1996, for boxes: 15 axes). For overlapping ones the shortest translation that
separates them lies along one of those axes, and no direction shows less overlap than that
translation's length, so the least overlap over the axes is the penetration depth, exactly (extra
axes do no harm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_PARALLEL_EPS = 1e-9
"""Cross products of (nearly) parallel edges shorter than this are no axis: the face normals cover them."""
_DIRECTION_DECIMALS = 9
"""Unit directions equal to this many decimals are one direction."""


@dataclass(frozen=True)
class Box:
    """An oriented box.

    Attributes:
        centre_m: centre (3,) in the world frame, metres.
        R_world_box: rotation (3, 3); column k is the box's k-th axis in the world frame.
        half_extents_m: half the side (3,) along each of the box's axes, metres.
    """

    centre_m: np.ndarray
    R_world_box: np.ndarray
    half_extents_m: np.ndarray

    @property
    def bounding_radius_m(self) -> float:
        """Radius of the sphere about the centre that holds the box, metres."""
        return float(np.linalg.norm(self.half_extents_m))


def _box_axes(a: Box, b: Box) -> np.ndarray:
    """The unit separating-axis candidates (k, 3) of two boxes."""
    axes = [a.R_world_box[:, i] for i in range(3)] + [b.R_world_box[:, j] for j in range(3)]
    for i in range(3):
        for j in range(3):
            c = np.cross(a.R_world_box[:, i], b.R_world_box[:, j])
            n = float(np.linalg.norm(c))
            if n > _PARALLEL_EPS:
                axes.append(c / n)
    return np.asarray(axes)


def box_penetration_depth_m(a: Box, b: Box) -> float:
    """How deep two boxes interpenetrate, metres; zero or negative when they do not.

    Returns:
        The least overlap of the boxes' projections over the separating-axis candidates: the
        length of the shortest translation that separates them when positive; when negative, its
        magnitude is a lower bound on the distance between them (zero: touching).
    """
    axes = _box_axes(a, b)
    d = np.asarray(b.centre_m, dtype=float) - np.asarray(a.centre_m, dtype=float)
    reach_a = np.abs(axes @ a.R_world_box) @ np.asarray(a.half_extents_m, dtype=float)
    reach_b = np.abs(axes @ b.R_world_box) @ np.asarray(b.half_extents_m, dtype=float)
    overlaps = reach_a + reach_b - np.abs(axes @ d)
    return float(overlaps.min())


@dataclass(frozen=True)
class ConvexSolid:
    """A convex polyhedron by its corners and the directions the separating-axis test needs.

    Attributes:
        vertices_m: corners (n, 3), metres.
        face_normals: distinct unit face normals (f, 3).
        edge_directions: distinct unit edge directions (e, 3), one sign each.
    """

    vertices_m: np.ndarray
    face_normals: np.ndarray
    edge_directions: np.ndarray

    def moved(self, R: np.ndarray, t_m: np.ndarray) -> ConvexSolid:
        """The solid rotated by ``R`` (3, 3), then translated by ``t_m`` (3,)."""
        R = np.asarray(R, dtype=float)
        return ConvexSolid(
            self.vertices_m @ R.T + np.asarray(t_m, dtype=float), self.face_normals @ R.T, self.edge_directions @ R.T
        )


def _distinct(directions: np.ndarray, signed: bool) -> np.ndarray:
    """Unit rows of ``directions``, each direction once (and, unless ``signed``, with one sign)."""
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    if not signed:
        # The sign that makes the first clearly non-zero component positive.
        lead = np.argmax(np.abs(unit) > 1e-6, axis=1)
        unit = unit * np.sign(unit[np.arange(len(unit)), lead])[:, None]
    rounded = np.round(unit, _DIRECTION_DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0
    _, first = np.unique(rounded, axis=0, return_index=True)
    return unit[np.sort(first)]


def solid_from_triangles(vertices_m: np.ndarray, triangles: np.ndarray) -> ConvexSolid:
    """The :class:`ConvexSolid` of a closed convex triangle mesh.

    Args:
        vertices_m: (n, 3) corners, metres.
        triangles: (m, 3) vertex indices, counter-clockwise seen from outside.
    """
    v = np.asarray(vertices_m, dtype=float)
    tri = np.asarray(triangles, dtype=np.int64)
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    normals = _distinct(np.cross(b - a, c - a), signed=True)
    edges = np.concatenate([b - a, c - b, a - c])
    return ConvexSolid(v, normals, _distinct(edges, signed=False))


def convex_penetration_depth_m(a: ConvexSolid, b: ConvexSolid) -> float:
    """How deep two convex solids interpenetrate, metres; zero or negative when they do not.

    Returns:
        As :func:`box_penetration_depth_m`: the least overlap of the projections over the face
        normals of both and the cross products of their edge directions.
    """
    cross = np.cross(a.edge_directions[:, None, :], b.edge_directions[None, :, :]).reshape(-1, 3)
    lengths = np.linalg.norm(cross, axis=1)
    keep = lengths > _PARALLEL_EPS
    axes = np.concatenate([a.face_normals, b.face_normals, cross[keep] / lengths[keep, None]])
    pa = a.vertices_m @ axes.T
    pb = b.vertices_m @ axes.T
    overlaps = np.minimum(pa.max(axis=0) - pb.min(axis=0), pb.max(axis=0) - pa.min(axis=0))
    return float(overlaps.min())
