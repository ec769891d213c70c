"""Re-localization from landmarks at known map positions: the baskets' rims in a depth image.

A pose sensor with a bias of a centimetre and ten milliradians puts every brick the upper camera
sees up to two centimetres off (the yaw error times the camera's 0.9 m lever arm adds to the offset).
The baskets stand at positions the map gives, axis-aligned, their walls 10 cm high, so a depth
image that shows a rim tells where the camera really is. The rim's top is found by height alone
(a band around the wall height, which no brick on the floor reaches), back-projected through the
*estimated* camera pose; then a planar rigid correction ``(dx, dy, dyaw)`` of the estimated world
frame is fitted by Gauss-Newton so that those points lie on the walls' centre line, a square
(robustly: Huber weights, so that a brick piled to the rim does not pull). Corrected with it, the
camera and the base are where the rim says they are. Depth alone makes it blind to the lighting and
colour faults; the fit's information matrix gives its uncertainty, and a view that shows only one
wall (unconstrained along it) is refused rather than trusted.

A correction holds for the moment of the look. The pose sensor's bias is constant, or drifts slowly,
so corrections from several looks are fused into one bias estimate by
:class:`legocli.control.pose_bias.PoseBiasFilter`, which then corrects the estimate everywhere
(the areas show no landmark of their own). :func:`reproject_xy` moves what was seen from an
uncorrected pose to where it really was.

References: the point-to-model least squares is the planar case of Besl and McKay's ICP (1992)
with the model known; Huber weights as in Hartley and Zisserman, *Multiple View Geometry*, app. 6.8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from legocli.geometry.transforms import se3_from_se2
from legocli.perception.camera import CameraModel

HUBER_ONLY_ITERATIONS = 3
"""Gauss-Newton iterations with plain Huber weights, while the pose error still puts true rim points
centimetres off the walls; after them points farther than :data:`OUTLIER_HUBERS` are dropped."""
OUTLIER_HUBERS = 3.0


@dataclass(frozen=True)
class BoxLandmark:
    """An open box standing on the floor at a known place (a basket), square and axis-aligned.

    Attributes:
        centre_xy_m: centre of its footprint, world frame, metres (from the map).
        inner_half_m: half the inner side, metres.
        wall_thickness_m: thickness of its walls, metres.
        wall_height_m: height of its rim above the floor, metres.
        yaw_rad: its orientation about the vertical (0: walls along the world axes).
    """

    centre_xy_m: tuple[float, float]
    inner_half_m: float
    wall_thickness_m: float
    wall_height_m: float
    yaw_rad: float = 0.0

    @property
    def wall_centre_half_m(self) -> float:
        """Half side of the square through the middle of the walls, metres."""
        return self.inner_half_m + self.wall_thickness_m / 2.0


@dataclass(frozen=True)
class LandmarkSettings:
    """Settings of :func:`relocalize_from_boxes`.

    Attributes:
        band_below_m, band_above_m: points this far below or above the rim's height are rim.
        search_margin_m: points within the box's outer square grown by this (in the estimated frame,
            so more than the pose error) belong to it.
        min_points: fewer rim points than this: the box was not seen.
        huber_m: residual at which a point's weight starts to fall, metres (about the wall's half
            thickness plus the depth noise).
        iterations: Gauss-Newton iterations.
        min_extent_m: the points must spread over at least this along both sides of the box (two
            walls at a corner or two opposite walls); fewer leave the fit free along one wall.
        sigma_inflation: factor on the fit's standard deviations: neighbouring pixels' errors are
            correlated (blur, the same wall edge), so the plain least-squares covariance is too small.
    """

    band_below_m: float = 0.015
    band_above_m: float = 0.01
    search_margin_m: float = 0.06
    min_points: int = 150
    huber_m: float = 0.005
    iterations: int = 8
    min_extent_m: float = 0.15
    sigma_inflation: float = 1.0


@dataclass(frozen=True)
class PoseCorrection:
    """What one look at a landmark says about the base's pose.

    Attributes:
        found: a landmark was seen well enough to correct the pose.
        reason: why not, when not found (empty otherwise).
        landmark: index of the landmark used (-1 when none).
        estimated_pose: the base pose the image was taken at, as the robot estimated it (x, y, yaw).
        corrected_pose: the base pose the landmark says (x_m, y_m, yaw_rad); the estimate when not found.
        covariance: 3x3 covariance of ``corrected_pose`` (m^2, m rad, rad^2); infinite when not found.
        frame_correction: the rigid correction of the estimated world frame, ``(dx_m, dy_m, dyaw_rad)``
            about ``pivot_xy_m``: a point seen at ``p`` is at ``pivot + R(dyaw) (p - pivot) + d``.
        pivot_xy_m: the landmark's centre (the correction's pivot), metres.
        points: rim points used.
        rms_m: root-mean-square distance of the points from the walls' centre line after the fit, m.
    """

    found: bool
    reason: str
    landmark: int
    estimated_pose: tuple[float, float, float]
    corrected_pose: tuple[float, float, float]
    covariance: np.ndarray
    frame_correction: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pivot_xy_m: tuple[float, float] = (0.0, 0.0)
    points: int = 0
    rms_m: float = math.nan

    @property
    def offset(self) -> tuple[float, float, float]:
        """``estimated - corrected`` pose (x_m, y_m, yaw_rad): the pose error this look measured."""
        e, c = self.estimated_pose, self.corrected_pose
        return (e[0] - c[0], e[1] - c[1], math.remainder(e[2] - c[2], 2.0 * math.pi))


def _not_found(est_pose, reason: str, landmark: int = -1, points: int = 0) -> PoseCorrection:
    return PoseCorrection(
        False, reason, landmark, tuple(est_pose), tuple(est_pose), np.full((3, 3), np.inf), points=points
    )


def image_points(depth_m: np.ndarray, camera: CameraModel, T_world_camera_est: np.ndarray) -> np.ndarray:
    """World points (estimated frame) of every pixel with depth, shape (N, 3).

    Pixels without depth (zero, the "no data" of depth cameras, or not finite) are left out.
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    u, v = camera.pixel_grid()
    valid = np.isfinite(depth) & (depth > 0.0)
    return camera.backproject_pixels(u[valid], v[valid], depth[valid], T_world_camera_est)


def rim_points(points: np.ndarray, rim_height_m: float, s: LandmarkSettings) -> np.ndarray:
    """The points of :func:`image_points` at a rim's height."""
    z = points[:, 2]
    return points[(z >= rim_height_m - s.band_below_m) & (z <= rim_height_m + s.band_above_m)]


def relocalize_from_boxes(
    depth_m: np.ndarray,
    camera: CameraModel,
    T_base_camera: np.ndarray,
    est_pose: tuple[float, float, float],
    landmarks: list[BoxLandmark],
    settings: LandmarkSettings | None = None,
) -> PoseCorrection:
    """Correct the base's pose estimate from a box landmark seen in a depth image.

    Args:
        depth_m: (H, W) depth along the optical axis, metres.
        camera: the camera's intrinsics.
        T_base_camera: the camera's optical frame in the base frame (its mount, from the URDF).
        est_pose: the base's estimated pose when the image was taken (x_m, y_m, yaw_rad).
        landmarks: the boxes at their known map positions.
        settings: thresholds.

    Returns:
        The correction from the landmark with the most rim points; ``found`` False (with the reason)
        when none was seen well enough.
    """
    s = settings or LandmarkSettings()
    points = image_points(depth_m, camera, se3_from_se2(*est_pose) @ T_base_camera)
    best: tuple[int, np.ndarray] | None = None
    bands: dict[float, np.ndarray] = {}  # the rim-height points, once per wall height (all baskets alike)
    for k, box in enumerate(landmarks):
        if box.wall_height_m not in bands:
            bands[box.wall_height_m] = rim_points(points, box.wall_height_m, s)
        pts = bands[box.wall_height_m]
        local = _to_box(pts[:, :2], box)
        reach = box.inner_half_m + box.wall_thickness_m + s.search_margin_m
        near = pts[np.max(np.abs(local), axis=1) <= reach, :2]
        if best is None or len(near) > len(best[1]):
            best = (k, near)
    if best is None or len(best[1]) < s.min_points:
        return _not_found(est_pose, "no landmark's rim in view", points=0 if best is None else len(best[1]))
    k, pts = best
    box = landmarks[k]
    extent = np.ptp(_to_box(pts, box), axis=0)
    if extent.min() < s.min_extent_m:
        return _not_found(est_pose, "landmark's rim seen along one wall only", k, len(pts))
    dx, dy, dyaw, info, rms = _fit(pts, box, s)
    pivot = np.asarray(box.centre_xy_m, dtype=float)
    corrected = _apply_correction((dx, dy, dyaw), pivot, est_pose)
    # Covariance of (dx, dy, dyaw), then of the corrected base pose: J = d(corrected)/d(dx, dy, dyaw).
    cov_fit = np.linalg.inv(info) * (rms * s.sigma_inflation) ** 2
    r = np.array(corrected[:2]) - pivot
    J = np.array([[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]])
    return PoseCorrection(
        True,
        "",
        k,
        tuple(float(v) for v in est_pose),
        corrected,
        J @ cov_fit @ J.T,
        (dx, dy, dyaw),
        (float(pivot[0]), float(pivot[1])),
        len(pts),
        rms,
    )


def _to_box(xy: np.ndarray, box: BoxLandmark) -> np.ndarray:
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    d = xy - np.asarray(box.centre_xy_m)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def _residuals(q: np.ndarray, box: BoxLandmark) -> tuple[np.ndarray, np.ndarray]:
    """Distance of points from the walls' centre line, and its gradient (world frame)."""
    local = _to_box(q, box)
    ax = np.abs(local)
    along_x = ax[:, 0] >= ax[:, 1]  # nearest wall is one of the two across x
    r = np.where(along_x, ax[:, 0], ax[:, 1]) - box.wall_centre_half_m
    g_local = np.zeros_like(local)
    g_local[along_x, 0] = np.sign(local[along_x, 0])
    g_local[~along_x, 1] = np.sign(local[~along_x, 1])
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    grad = np.stack([c * g_local[:, 0] - s * g_local[:, 1], s * g_local[:, 0] + c * g_local[:, 1]], axis=1)
    return r, grad


def _fit(pts: np.ndarray, box: BoxLandmark, s: LandmarkSettings):
    """Gauss-Newton for the rigid correction about the box's centre; returns (dx, dy, dyaw, info, rms)."""
    pivot = np.asarray(box.centre_xy_m, dtype=float)
    rel = pts - pivot
    x = np.zeros(3)
    for k in range(s.iterations):
        c, sn = math.cos(x[2]), math.sin(x[2])
        rot = rel @ np.array([[c, sn], [-sn, c]])  # R(dyaw) applied to each row
        q = pivot + rot + x[:2]
        r, g = _residuals(q, box)
        w = np.minimum(1.0, s.huber_m / np.maximum(np.abs(r), 1e-12))
        if k >= HUBER_ONLY_ITERATIONS:
            # Near the answer: what is still far from the walls is clutter (a brick piled to the
            # rim), which Huber's bounded pull would let bias the fit; it gets no weight at all.
            w[np.abs(r) > OUTLIER_HUBERS * s.huber_m] = 0.0
        perp = np.stack([-rot[:, 1], rot[:, 0]], axis=1)
        J = np.column_stack([g, np.sum(g * perp, axis=1)])
        H = J.T @ (J * w[:, None])
        step = np.linalg.solve(H, -(J.T @ (w * r)))
        x += step
        if np.max(np.abs(step)) < 1e-7:
            break
    c, sn = math.cos(x[2]), math.sin(x[2])
    r, _ = _residuals(pivot + rel @ np.array([[c, sn], [-sn, c]]) + x[:2], box)
    inliers = np.abs(r) <= 3.0 * s.huber_m
    rms = float(np.sqrt(np.mean(r[inliers] ** 2))) if inliers.any() else math.inf
    return float(x[0]), float(x[1]), float(x[2]), H, rms


def _apply_correction(correction, pivot: np.ndarray, pose) -> tuple[float, float, float]:
    dx, dy, dyaw = correction
    c, s = math.cos(dyaw), math.sin(dyaw)
    px, py = pose[0] - pivot[0], pose[1] - pivot[1]
    return (
        float(pivot[0] + c * px - s * py + dx),
        float(pivot[1] + s * px + c * py + dy),
        float(pose[2] + dyaw),
    )


def reproject_xy(
    xy_world_m: tuple[float, float], est_pose: tuple[float, float, float], true_pose: tuple[float, float, float]
) -> tuple[float, float]:
    """Where a point seen from a pose estimated as ``est_pose`` really is, the pose being ``true_pose``.

    A point measured by a camera on the base and placed in the world through the estimate moves
    with the base frame: ``T(true) T(est)^-1`` applied to it.
    """
    x, y, yaw = est_pose
    dx, dy = xy_world_m[0] - x, xy_world_m[1] - y
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = c * dx + s * dy, -s * dx + c * dy  # in the base frame
    tx, ty, tyaw = true_pose
    c, s = math.cos(tyaw), math.sin(tyaw)
    return (tx + c * bx - s * by, ty + s * bx + c * by)
