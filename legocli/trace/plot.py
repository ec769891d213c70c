"""``replay --plot``: a top-down map of the run drawn with OpenCV, from the trace alone.

The main view shows the route graph, areas and baskets (numbered: areas 1-4, each basket by the
class of bricks it takes, as in the report's figures), the planned paths, the true and estimated base
paths and the bricks (where they started, outlined, and where they ended, filled); a column of insets
magnifies each area so that localization errors of a few millimetres between a true brick (its
footprint, in its colour) and the robot's estimates (crosses, one per look) can be seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from legocli.catalog import brick
from legocli.geometry.transforms import quat_to_matrix
from legocli.trace.reader import Trace

WHITE = (255, 255, 255)
GRID = (232, 232, 232)
EDGE = (170, 170, 170)
TEXT = (40, 40, 40)
AREA = (235, 170, 90)  # BGR
BASKET = (90, 170, 60)
PLAN = (0, 165, 255)
TRUE_PATH = (180, 90, 20)
EST_PATH = (200, 60, 200)
ESTIMATE = (0, 0, 220)
FONT = cv2.FONT_HERSHEY_SIMPLEX
MIN_SIZE_PX = (400, 300)
"""Smallest plot the layout fits in."""


@dataclass(frozen=True)
class _View:
    """World (x, y) metres to pixels: ``scale`` px/m, world point ``centre`` at pixel ``origin``."""

    centre: tuple[float, float]
    scale: float
    origin: tuple[int, int]

    def px(self, xy) -> np.ndarray:
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        u = self.origin[0] + (xy[:, 0] - self.centre[0]) * self.scale
        v = self.origin[1] - (xy[:, 1] - self.centre[1]) * self.scale
        return np.rint(np.column_stack([u, v])).astype(np.int32)


@dataclass(frozen=True)
class _Layers:
    """Everything drawn, in world coordinates."""

    nodes: list[tuple[float, float]]
    edges: list[tuple[int, int]]
    areas: list[tuple[float, float]]
    area_radius_m: float
    baskets: list[tuple[float, float]]
    basket_half_m: float
    plans: list[list[tuple[float, float]]]
    true_path: np.ndarray
    est_path: np.ndarray
    bricks: list[tuple[np.ndarray, tuple[int, int, int]]]
    initial_bricks: list[tuple[np.ndarray, tuple[int, int, int]]]
    estimates: list[tuple[float, float, str]]


def _footprint(spec_b, position_m, quat_xyzw) -> np.ndarray:
    """World (x, y) corners (4, 2) of a brick's footprint."""
    hx, hy = spec_b.size_x_m / 2, spec_b.size_y_m / 2
    corners = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]])
    return (corners @ quat_to_matrix(quat_xyzw).T + np.asarray(position_m, dtype=float))[:, :2]


def _layers(trace: Trace) -> _Layers:
    spec = trace.map_spec()
    world = trace.world()
    bricks, initial = [], []
    for i, b in enumerate(world.bricks):
        spec_b = brick(b.brick_class)
        bgr = tuple(int(255 * c) for c in (b.colour_rgba[2], b.colour_rgba[1], b.colour_rgba[0]))
        initial.append((_footprint(spec_b, b.position_m, b.orientation_xyzw), bgr))
        rows = trace.brick_poses.get(f"brick_{i}")
        if rows is not None and len(rows):
            # The last recorded pose: where the brick ended up.
            bricks.append((_footprint(spec_b, rows[-1, 1:4], rows[-1, 4:8]), bgr))
        else:
            bricks.append(initial[-1])
    estimates = [(x, y, label) for _, x, y, label in trace.estimates]
    return _Layers(
        list(spec.nodes_xy),
        list(spec.edges),
        list(spec.areas_xy),
        world.area_radius_m,
        list(spec.baskets_xy),
        trace.config.get("baskets", {}).get("inner_size_m", 0.3) / 2,
        trace.plans,
        trace.base_true[:, 1:3],
        trace.base_estimate[:, 1:3],
        bricks,
        initial,
        estimates,
    )


def _fit(points: np.ndarray, width_px: int, height_px: int, margin_m: float) -> _View:
    lo, hi = points.min(axis=0) - margin_m, points.max(axis=0) + margin_m
    scale = min(width_px / (hi[0] - lo[0]), height_px / (hi[1] - lo[1]))
    return _View(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2), scale, (width_px // 2, height_px // 2))


def _draw(img: np.ndarray, view: _View, layers: _Layers, detail: bool) -> None:
    thin = 1 if not detail else 2
    for i, j in layers.edges:
        a, b = view.px([layers.nodes[i], layers.nodes[j]])
        cv2.line(img, tuple(a), tuple(b), EDGE, 1, cv2.LINE_AA)
    radius = max(2, int(round(layers.area_radius_m * view.scale)))
    for c in view.px(layers.areas):
        cv2.circle(img, tuple(c), radius, (250, 225, 200), -1, cv2.LINE_AA)
        cv2.circle(img, tuple(c), radius, AREA, thin, cv2.LINE_AA)
    half = max(3, int(round(layers.basket_half_m * view.scale)))
    for c in view.px(layers.baskets):
        cv2.rectangle(img, tuple(c - half), tuple(c + half), BASKET, thin, cv2.LINE_AA)
    for plan in layers.plans:
        if len(plan) >= 2:
            cv2.polylines(img, [view.px(plan)], False, PLAN, thin, cv2.LINE_AA)
    if len(layers.true_path) >= 2:
        cv2.polylines(img, [view.px(layers.true_path)], False, TRUE_PATH, 2, cv2.LINE_AA)
    if len(layers.est_path) >= 2:
        cv2.polylines(img, [view.px(layers.est_path)], False, EST_PATH, 1, cv2.LINE_AA)
    for corners, bgr in layers.initial_bricks:
        cv2.polylines(img, [view.px(corners)], True, bgr, 1, cv2.LINE_AA)
    for corners, bgr in layers.bricks:
        poly = view.px(corners)
        if np.ptp(poly[:, 0]) < 3 and np.ptp(poly[:, 1]) < 3:
            cv2.circle(img, tuple(poly.mean(axis=0).astype(int)), 2, bgr, -1, cv2.LINE_AA)
        else:
            cv2.fillPoly(img, [poly], bgr, cv2.LINE_AA)
            cv2.polylines(img, [poly], True, TEXT, 1, cv2.LINE_AA)
    arm = 4 if not detail else 7
    for x, y, label in layers.estimates:
        c = view.px([(x, y)])[0]
        cv2.line(img, tuple(c - arm), tuple(c + arm), ESTIMATE, thin, cv2.LINE_AA)
        cv2.line(img, (c[0] - arm, c[1] + arm), (c[0] + arm, c[1] - arm), ESTIMATE, thin, cv2.LINE_AA)
        if detail:
            cv2.putText(img, label, (c[0] + 8, c[1] - 8), FONT, 0.35, ESTIMATE, 1, cv2.LINE_AA)


def _label(img: np.ndarray, text: str, centre, colour, scale: float = 0.5, thickness: int = 1) -> None:
    """Text centred on a pixel, on a white halo so that it reads over paths and grid lines."""
    (w, h), _ = cv2.getTextSize(text, FONT, scale, thickness)
    org = (int(centre[0] - w / 2), int(centre[1] + h / 2))
    cv2.putText(img, text, org, FONT, scale, WHITE, thickness + 3, cv2.LINE_AA)
    cv2.putText(img, text, org, FONT, scale, colour, thickness, cv2.LINE_AA)


def _numbers(img: np.ndarray, view: _View, layers: _Layers) -> None:
    """Number the map as the report's figures do: areas 1-4 above their circles, each basket below
    its box with the class it takes (0-10), and the start."""
    radius = max(2, int(round(layers.area_radius_m * view.scale)))
    for k, c in enumerate(view.px(layers.areas), start=1):
        _label(img, str(k), (c[0], c[1] - radius - 10), AREA, 0.6, 2)
    half = max(3, int(round(layers.basket_half_m * view.scale)))
    for cls, c in enumerate(view.px(layers.baskets)):
        _label(img, str(cls), (c[0], c[1] + half + 10), BASKET, 0.5, 1)
    if layers.nodes:
        c = view.px([layers.nodes[0]])[0]
        cv2.circle(img, tuple(c), 4, TEXT, -1, cv2.LINE_AA)
        _label(img, "start", (c[0], c[1] + 14), TEXT, 0.45, 1)


def _grid(img: np.ndarray, view: _View, width_px: int, height_px: int) -> None:
    x0 = view.centre[0] - view.origin[0] / view.scale
    y0 = view.centre[1] - (height_px - view.origin[1]) / view.scale
    for gx in range(int(np.floor(x0)), int(np.ceil(x0 + width_px / view.scale)) + 1):
        u = int(view.px([(gx, 0)])[0, 0])
        cv2.line(img, (u, 0), (u, height_px), GRID, 1)
        cv2.putText(img, f"{gx}", (u + 2, height_px - 6), FONT, 0.35, EDGE, 1, cv2.LINE_AA)
    for gy in range(int(np.floor(y0)), int(np.ceil(y0 + height_px / view.scale)) + 1):
        v = int(view.px([(0, gy)])[0, 1])
        cv2.line(img, (0, v), (width_px, v), GRID, 1)
        cv2.putText(img, f"{gy}", (4, v - 3), FONT, 0.35, EDGE, 1, cv2.LINE_AA)


def _legend(img: np.ndarray, x: int, y: int) -> None:
    items = [
        (TRUE_PATH, "base path (true)"),
        (EST_PATH, "base path (estimated)"),
        (PLAN, "planned path"),
        (AREA, "area (numbered 1-4)"),
        (BASKET, "basket (numbered by the class it takes)"),
        (ESTIMATE, "brick estimate (x)"),
        (TEXT, "brick: start (outline), end (filled)"),
    ]
    for k, (bgr, label) in enumerate(items):
        yy = y + 16 * k
        cv2.line(img, (x, yy), (x + 18, yy), bgr, 2, cv2.LINE_AA)
        cv2.putText(img, label, (x + 24, yy + 4), FONT, 0.4, TEXT, 1, cv2.LINE_AA)


def draw_map(trace: Trace, width_px: int = 1200, height_px: int = 900) -> np.ndarray:
    """The plot as a BGR image (height_px, width_px, 3), uint8.

    Raises:
        ValueError: for a size below :data:`MIN_SIZE_PX`.
    """
    if width_px < MIN_SIZE_PX[0] or height_px < MIN_SIZE_PX[1]:
        raise ValueError(f"plot size must be at least {MIN_SIZE_PX[0]}x{MIN_SIZE_PX[1]} px")
    layers = _layers(trace)
    img = np.full((height_px, width_px, 3), WHITE, dtype=np.uint8)
    inset = min(height_px // max(1, len(layers.areas)), width_px // 4)
    main_w = width_px - inset
    pts = [np.asarray(layers.nodes)]
    pts += [p for p in (layers.true_path, layers.est_path) if len(p)]
    main = _fit(np.vstack(pts), main_w, height_px, margin_m=0.8)
    _grid(img[:, :main_w], main, main_w, height_px)
    _draw(img[:, :main_w], main, layers, detail=False)
    _numbers(img[:, :main_w], main, layers)
    for k, (x, y) in enumerate(layers.areas, start=1):
        view = _View((x, y), inset / (2 * layers.area_radius_m + 0.25), (inset // 2, inset // 2))
        tile = img[(k - 1) * inset : k * inset, main_w : main_w + inset]
        tile[:] = WHITE
        _draw(tile, view, layers, detail=True)
        cv2.rectangle(tile, (0, 0), (inset - 1, inset - 1), EDGE, 1)
        cv2.putText(tile, f"area {k}", (6, 16), FONT, 0.45, TEXT, 1, cv2.LINE_AA)
    m = trace.metadata
    title = f"assignment {m['assignment']}, seed {m['seed']}: {trace.duration_s:.1f} s simulated"
    cv2.putText(img, title, (10, 22), FONT, 0.6, TEXT, 1, cv2.LINE_AA)
    _legend(img, 12, 44)
    return img


def save_plot(trace: Trace, path, width_px: int = 1200, height_px: int = 900) -> None:
    """Write :func:`draw_map` as an image file (format from the extension, e.g. ``.png``).

    Raises:
        OSError: when OpenCV cannot write the file.
    """
    if not cv2.imwrite(str(path), draw_map(trace, width_px, height_px)):
        raise OSError(f"cannot write the image {path}")
