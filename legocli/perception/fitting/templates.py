"""What the upper camera should see of each brick class in each resting pose: top-view templates.

A brick on the floor rests in one of a few orientations (assignment 3): standing, lying on one of
its two long side faces (a quarter turn about its long axis y, the ``+x`` or the ``-x`` face
down), or upside down (a half turn about x, studs on the floor). The catalogue shapes are convex
collision hulls in the simulator, so an upside-down brick whose centre of mass is not well inside
its studs (chamfer and fillet classes) tips onto its slope; :func:`rest_rotation` finds that resting
orientation by rolling the hull about its support edge, as a quasi-static drop would.

For each (class, resting orientation) a :class:`Template` holds, in a frame centred on the
bounding box of the brick's vertical projection (its silhouette, u along the long side):

* the height of the top surface above the floor on a fine grid, rasterised from the visual mesh
  (the same mesh PyBullet renders), and its minimum and maximum over a small disc, which bound a
  measured height wherever the measured point may be off by a millimetre or sit on a wall;
* the silhouette's box and the stretches of each box side that the silhouette actually touches
  (the only places where the box side can be seen);
* the pose of the brick frame in the template frame, so a fit of the template gives the brick's
  full orientation and the centre of its catalogue bounding box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, cached_property

import cv2
import numpy as np

from legocli.assets.brick_mesh import collision_points_m, visual_mesh
from legocli.assets.mesh import TriangleMesh, mass_properties
from legocli.catalog import BRICK_MASS_KG, BRICKS, BrickClass
from legocli.geometry.transforms import rot_x, rot_y, rot_z

POSES = ("standing", "lying", "upside_down")
"""Pose labels, as in world files."""
RESTS = ("standing", "lying_px", "lying_mx", "upside_down")
"""Resting orientations: standing, lying on the +x face, lying on the -x face, upside down (on the
studs, or tipped onto the slope where the studs cannot hold it)."""
CELL_M = 0.0005
"""Grid step of the height maps, metres."""
MARGIN_M = 0.008
"""Floor kept around the silhouette box in the height maps, metres."""
TOLERANCE_RADIUS_M = 0.0015
"""Radius of the disc over which a template's height is bounded (pose error and pixel size), metres."""
TIP_MARGIN_M = 0.002
"""A centre of mass closer than this to the edge of the support tips in a drop: Bullet rounds hull
edges by its 1 mm collision margin, and the landing rocks the brick (the 2x2 fillet, 1.6 mm inside
its studs' edge, tipped in 30 drops out of 30 from 3 mm)."""
UPRIGHT_COS = 0.5
"""|z component| of the brick's z axis above which it counts as standing or upside down (60 deg)."""


def pose_of_rotation(R_world_brick: np.ndarray) -> str:
    """Pose label of a brick orientation: where its z axis (studs) points.

    Within 60 degrees of up it is ``standing``, of down ``upside_down``, else ``lying``. The wide
    cone keeps an upside-down sloped brick that tipped onto its slope (35-52 degrees off vertical)
    ``upside_down``.

    Args:
        R_world_brick: 3x3 rotation of the brick frame in the world.
    """
    z = float(np.asarray(R_world_brick)[2, 2])
    if z > UPRIGHT_COS:
        return "standing"
    if z < -UPRIGHT_COS:
        return "upside_down"
    return "lying"


@cache
def _visual_mesh(index: int) -> TriangleMesh:
    """The visual mesh of class ``index``, built once (every resting orientation of a class reads it)."""
    return visual_mesh(BRICKS[index])


@cache
def centre_of_mass_m(index: int) -> np.ndarray:
    """Centre of mass of a class in its brick frame, metres (as in its URDF)."""
    com, _ = mass_properties(_visual_mesh(index), BRICK_MASS_KG)
    return com


def _roll_to_rest(points_m: np.ndarray, com_m: np.ndarray, R: np.ndarray, margin_m: float) -> np.ndarray:
    """Tip a shape about world x lines until its centre of mass is above its support.

    The shapes are symmetric in x and only turned about x or y, so the support varies along world
    y alone: while the centre of mass is not at least ``margin_m`` inside the support's y interval,
    the shape turns about the outermost support point until the next hull point touches the floor.
    """
    for _ in range(16):
        p = points_m @ R.T
        com = R @ com_m
        z0 = p[:, 2].min()
        support = p[p[:, 2] < z0 + 1e-7, 1]
        lo, hi = support.min(), support.max()
        if lo + margin_m - 1e-9 <= com[1] <= hi - margin_m + 1e-9:
            return R
        side = 1.0 if com[1] > (lo + hi) / 2 else -1.0
        pivot = hi if side > 0 else lo
        dy = side * (p[:, 1] - pivot)
        dz = p[:, 2] - z0
        ahead = dy > 1e-9
        angle = float(np.min(np.arctan2(dz[ahead], dy[ahead])))
        R = rot_x(-side * angle) @ R
    raise RuntimeError("rolling did not come to rest")


def rest_rotation(b: BrickClass, rest: str) -> np.ndarray:
    """Orientation (3x3) of the brick frame at rest, at yaw 0, for one of :data:`RESTS`."""
    start = {
        "standing": np.eye(3),
        "lying_px": rot_y(math.pi / 2),  # brick +x points down
        "lying_mx": rot_y(-math.pi / 2),
        "upside_down": rot_x(math.pi),
    }[rest]
    return _roll_to_rest(collision_points_m(b), centre_of_mass_m(b.index), start, TIP_MARGIN_M)


@dataclass(frozen=True, eq=False)
class HeightMap:
    """Heights above the floor on a grid of the template frame (0 on the floor), metres.

    Attributes:
        origin_uv_m: (u, v) of the centre of cell [0, 0], metres.
        top_m: (n_u, n_v) height of the top surface.
        low_m: minimum of ``top_m`` over a disc of :data:`TOLERANCE_RADIUS_M`.
        high_m: maximum of ``top_m`` over that disc.
    """

    origin_uv_m: tuple[float, float]
    top_m: np.ndarray
    low_m: np.ndarray
    high_m: np.ndarray

    def cells(self, uv_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cell indices of points (N, 2) and whether they fall on the grid."""
        iu = np.floor((uv_m[:, 0] - self.origin_uv_m[0]) / CELL_M + 0.5).astype(np.int64)
        iv = np.floor((uv_m[:, 1] - self.origin_uv_m[1]) / CELL_M + 0.5).astype(np.int64)
        on = (iu >= 0) & (iu < self.top_m.shape[0]) & (iv >= 0) & (iv < self.top_m.shape[1])
        return np.clip(iu, 0, self.top_m.shape[0] - 1), np.clip(iv, 0, self.top_m.shape[1] - 1), on

    @cached_property
    def bordered_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``low_m`` and ``high_m`` in a border of zero cells (off the grid is floor), flattened: cell
        [i, j] is at ``(i + 1) * (n_v + 2) + j + 1``, so indices clipped to [-1, n] need no test."""
        return tuple(np.pad(a, 1).ravel() for a in (self.low_m, self.high_m))


@dataclass(frozen=True, eq=False)
class Template:
    """One class in one resting orientation, as seen from straight above.

    The template frame has its origin on the floor at the centre of the silhouette's box, u along
    the box's long side, v = z x u, z up.

    Attributes:
        brick: the class.
        rest: one of :data:`RESTS`.
        pose: its label, one of :data:`POSES`.
        R_frame_brick: 3x3 orientation of the brick frame in the template frame.
        t_frame_brick_m: position of the brick frame's origin in the template frame, metres.
        size_long_m: silhouette box along u, metres.
        size_short_m: silhouette box along v, metres.
        top_m: highest point above the floor, metres.
        centre_uv_m: (u, v) of the centre of the brick's catalogue bounding box, metres.
        spans_m: for each box side, keyed (axis, sign) with axis 0 = u and 1 = v, the intervals
            of the other coordinate where the silhouette reaches that side, metres.
        rectangular: the silhouette fills its box (standing, flat upside down).
        turn_symmetric: a half turn about z maps the template onto itself.
        heights: the height maps.
        triangles_m: (M, 3, 3) the visual mesh's triangles in the template frame, metres.
    """

    brick: BrickClass
    rest: str
    pose: str
    R_frame_brick: np.ndarray
    t_frame_brick_m: np.ndarray
    size_long_m: float
    size_short_m: float
    top_m: float
    centre_uv_m: tuple[float, float]
    spans_m: dict
    rectangular: bool
    turn_symmetric: bool
    heights: HeightMap
    triangles_m: np.ndarray

    @property
    def walls_reach_floor(self) -> bool:
        """The silhouette's walls go down to the floor, so no ray passes under the brick's edge.

        Upside down, the bottom overhangs the studs (and a tipped brick touches the floor along one
        edge only), so a ray that just missed the top edge can reach the floor inside the silhouette.
        """
        return self.pose != "upside_down"

    @property
    def square(self) -> bool:
        """The silhouette box is square to within 2 mm, so a quarter turn may fit it too."""
        return self.size_long_m - self.size_short_m < 0.002


def _rasterise_top(vertices_m: np.ndarray, triangles: np.ndarray, origin: np.ndarray, shape) -> np.ndarray:
    """Height of the highest upward-facing triangle over every grid cell centre (0 where none).

    Every (triangle, cell of its bounding box) pair is one element of flat arrays, so the whole mesh
    is rasterised by a few array operations; the arithmetic per pair is that of a loop over the
    triangles, and a maximum does not depend on the order it is taken in.
    """
    top = np.zeros(shape)
    tri = vertices_m[triangles]
    normal_z = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2]
    tri = tri[normal_z > 1e-12]  # walls and downward faces are never the first surface seen from above
    lo = np.maximum(np.floor((tri[:, :, :2].min(axis=1) - origin) / CELL_M).astype(int), 0)
    hi = np.minimum(np.ceil((tri[:, :, :2].max(axis=1) - origin) / CELL_M).astype(int), np.array(shape) - 1)
    n_u, n_v = np.maximum(hi - lo + 1, 0).T
    counts = n_u * n_v
    owner = np.repeat(np.arange(len(tri)), counts)  # the triangle of each pair
    k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)  # the pair's cell in its box
    iu = lo[owner, 0] + k // n_v[owner]
    iv = lo[owner, 1] + k % n_v[owner]
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = (tri[:, corner].T for corner in range(3))
    # Barycentric coordinates in the xy projection; a small tolerance closes seams between triangles.
    # The factors of each triangle are computed once and gathered: the same values as per pair.
    d = (b1 - c1) * (a0 - c0) + (c0 - b0) * (a1 - c1)
    du = (origin[0] + iu * CELL_M) - c0[owner]
    dv = (origin[1] + iv * CELL_M) - c1[owner]
    w0 = ((b1 - c1)[owner] * du + (c0 - b0)[owner] * dv) / d[owner]
    w1 = ((c1 - a1)[owner] * du + (a0 - c0)[owner] * dv) / d[owner]
    w2 = 1.0 - w0 - w1
    inside = (w0 >= -1e-6) & (w1 >= -1e-6) & (w2 >= -1e-6)
    z = w0 * a2[owner] + w1 * b2[owner] + w2 * c2[owner]
    np.maximum.at(top, (iu[inside], iv[inside]), z[inside])
    return top


def _spans(mask: np.ndarray, origin: np.ndarray, half: np.ndarray) -> dict:
    """Intervals of the other coordinate where the silhouette reaches each side of its box."""
    spans = {}
    for axis in (0, 1):
        coords = origin[axis] + np.arange(mask.shape[axis]) * CELL_M
        other_coords = origin[1 - axis] + np.arange(mask.shape[1 - axis]) * CELL_M
        for sign in (1.0, -1.0):
            edge = sign * coords > half[axis] - 2 * CELL_M
            cells = mask[edge].any(axis=0) if axis == 0 else mask[:, edge].any(axis=1)
            intervals = []
            run_start = None
            for k, on in enumerate(np.r_[cells, False]):
                if on and run_start is None:
                    run_start = k
                elif not on and run_start is not None:
                    intervals.append((float(other_coords[run_start]), float(other_coords[k - 1])))
                    run_start = None
            spans[(axis, sign)] = tuple(intervals)
    return spans


def _build(b: BrickClass, rest: str) -> Template:
    R_rest = rest_rotation(b, rest)
    mesh = _visual_mesh(b.index)
    posed = mesh.vertices_m @ R_rest.T
    floor_z = float((collision_points_m(b) @ R_rest.T)[:, 2].min())
    lo, hi = posed[:, :2].min(axis=0), posed[:, :2].max(axis=0)
    centre = (lo + hi) / 2
    extent = hi - lo
    # The template's u axis is the long side of the silhouette box.
    R_frame_rest = rot_z(0.0) if extent[0] >= extent[1] else rot_z(-math.pi / 2)
    t_rest = np.array([-centre[0], -centre[1], -floor_z])
    R_frame_brick = R_frame_rest @ R_rest
    t_frame_brick = R_frame_rest @ t_rest
    vertices = mesh.vertices_m @ R_frame_brick.T + t_frame_brick
    size_long, size_short = float(max(extent)), float(min(extent))
    half = np.array([size_long, size_short]) / 2
    n = np.ceil((half + MARGIN_M) / CELL_M).astype(int)
    origin = -n * CELL_M
    shape = (2 * n[0] + 1, 2 * n[1] + 1)
    top = _rasterise_top(vertices, mesh.triangles, origin, shape)
    radius_cells = int(round(TOLERANCE_RADIUS_M / CELL_M))
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius_cells + 1, 2 * radius_cells + 1))
    top32 = top.astype(np.float32)
    low = cv2.erode(top32, disc, borderType=cv2.BORDER_CONSTANT, borderValue=0.0).astype(np.float64)
    high = cv2.dilate(top32, disc, borderType=cv2.BORDER_CONSTANT, borderValue=0.0).astype(np.float64)
    mask = top > 1e-4
    box_cells = np.zeros_like(mask)
    inner = np.ceil((half - CELL_M) / CELL_M).astype(int)
    box_cells[n[0] - inner[0] : n[0] + inner[0] + 1, n[1] - inner[1] : n[1] + inner[1] + 1] = True
    centre_brick = R_frame_brick @ np.array([0.0, 0.0, b.height_m / 2]) + t_frame_brick
    return Template(
        brick=b,
        rest=rest,
        pose=pose_of_rotation(R_rest),
        R_frame_brick=R_frame_brick,
        t_frame_brick_m=t_frame_brick,
        size_long_m=size_long,
        size_short_m=size_short,
        top_m=float(vertices[:, 2].max()),
        centre_uv_m=(float(centre_brick[0]), float(centre_brick[1])),
        spans_m=_spans(mask, origin, half),
        rectangular=bool(np.count_nonzero(mask & box_cells) >= 0.97 * np.count_nonzero(box_cells)),
        turn_symmetric=bool(np.allclose(top, top[::-1, ::-1], atol=1e-3)),
        heights=HeightMap((float(origin[0]), float(origin[1])), top, low, high),
        triangles_m=vertices[mesh.triangles],
    )


@cache
def template(index: int, rest: str) -> Template:
    """The template of class ``index`` in resting orientation ``rest`` (built once, then cached)."""
    return _build(BRICKS[index], rest)


def build_all_templates() -> tuple[Template, ...]:
    """Every class in every resting orientation, except exact repeats (built here; a run reads them
    through :func:`legocli.perception.fitting.template_cache.all_templates`, which keeps them on disk).

    A class symmetric about its x-z plane (no slope, or a slope at both ends) looks the same lying
    on either long face, so only ``lying_px`` is kept for it.
    """
    return tuple(
        template(b.index, rest)
        for b in BRICKS
        for rest in RESTS
        if not (rest == "lying_mx" and b.slope in ("none", "twinfillet"))
    )
