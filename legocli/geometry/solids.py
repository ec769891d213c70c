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

_PARALLEL_EPS = 1e-6
"""Cross products of unit edge directions shorter than this (edges within 1 µrad of parallel) are no
axis: rounding would swamp their direction, and the face normals cover parallel edges."""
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


_NEXT = np.array([1, 2, 0])
_AFTER_NEXT = np.array([2, 0, 1])


def box_penetration_depth_m(a: Box, b: Box) -> float:
    """How deep two boxes interpenetrate, metres; zero or negative when they do not.

    Returns:
        The least overlap of the boxes' projections over the separating-axis candidates: the
        length of the shortest translation that separates them when positive; when negative, its
        magnitude is a lower bound on the distance between them (zero: touching).
    """
    depths = box_penetration_depths_m(
        a, np.asarray(b.centre_m)[None], np.asarray(b.R_world_box)[None], np.asarray(b.half_extents_m)[None]
    )
    return float(depths[0])


def box_penetration_depths_m(
    a: Box, centres_m: np.ndarray, R_world_boxes: np.ndarray, half_extents_m: np.ndarray
) -> np.ndarray:
    """:func:`box_penetration_depth_m` of box ``a`` and each of k boxes at once.

    The 15 axes in closed form, in the frame of ``a`` (Gottschalk et al.): with ``R = Ra^T Rb`` and
    ``t`` the centre of ``b`` in that frame, the axis ``A_i x B_j`` has length ``sqrt(1 - R_ij^2)``
    and ``t . (A_i x B_j) = t_i2 R_i1j - t_i1 R_i2j`` for (i, i1, i2) cyclic.

    Args:
        a: the box.
        centres_m: (k, 3) centres of the others, world frame, metres.
        R_world_boxes: (k, 3, 3) their rotations.
        half_extents_m: (k, 3) their half extents, metres.

    Returns:
        (k,) depths, metres.
    """
    Ra = np.asarray(a.R_world_box, dtype=float)
    R = Ra.T[None] @ np.asarray(R_world_boxes, dtype=float)  # R[k, i, j] = A_i . B_j
    absR = np.abs(R)
    t = (np.asarray(centres_m, dtype=float) - np.asarray(a.centre_m, dtype=float)) @ Ra  # (k, 3), in a's frame
    ha = np.asarray(a.half_extents_m, dtype=float)
    hb = np.asarray(half_extents_m, dtype=float)
    faces_a = ha + np.einsum("kij,kj->ki", absR, hb) - np.abs(t)
    faces_b = np.einsum("kij,i->kj", absR, ha) + hb - np.abs(np.einsum("kij,ki->kj", R, t))
    i1, i2 = _NEXT, _AFTER_NEXT
    reach_a = ha[i1][None, :, None] * absR[:, i2, :] + ha[i2][None, :, None] * absR[:, i1, :]
    reach_b = hb[:, None, i1] * absR[:, :, i2] + hb[:, None, i2] * absR[:, :, i1]
    centre_gap = np.abs(t[:, i2, None] * R[:, i1, :] - t[:, i1, None] * R[:, i2, :])
    lengths = np.sqrt(np.maximum(0.0, 1.0 - R * R))
    keep = lengths > _PARALLEL_EPS
    edges = np.where(keep, (reach_a + reach_b - centre_gap) / np.where(keep, lengths, 1.0), np.inf)
    return np.minimum(np.minimum(faces_a.min(axis=1), faces_b.min(axis=1)), edges.reshape(len(R), 9).min(axis=1))


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (..., 3) arrays (numpy's ``cross`` is slow on small arrays)."""
    x = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    y = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    z = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return np.stack([x, y, z], axis=-1)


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
    normals = _distinct(_cross(b - a, c - a), signed=True)
    edges = np.concatenate([b - a, c - b, a - c])
    return ConvexSolid(v, normals, _distinct(edges, signed=False))


def convex_penetration_depth_m(a: ConvexSolid, b: ConvexSolid) -> float:
    """How deep two convex solids interpenetrate, metres; zero or negative when they do not.

    Returns:
        As :func:`box_penetration_depth_m`: the least overlap of the projections over the face
        normals of both and the cross products of their edge directions.
    """
    cross = _cross(a.edge_directions[:, None, :], b.edge_directions[None, :, :]).reshape(-1, 3)
    lengths = np.linalg.norm(cross, axis=1)
    keep = lengths > _PARALLEL_EPS
    axes = np.concatenate([a.face_normals, b.face_normals, cross[keep] / lengths[keep, None]])
    pa = a.vertices_m @ axes.T
    pb = b.vertices_m @ axes.T
    overlaps = np.minimum(pa.max(axis=0) - pb.min(axis=0), pb.max(axis=0) - pa.min(axis=0))
    return float(overlaps.min())
