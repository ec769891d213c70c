"""Classification of a brick in any resting pose from its measured geometry (report ch. 5.2).

The 11 classes differ in quantised dimensions (footprint sides of 1-4 studs, height Z1 or Z2) and in
the top's profile along the long axis: flat with studs, a planar chamfer or a concave fillet on one
end, or fillets at both ends. A brick may stand, lie on a long side face or lie upside down
(assignment 3), so every class enters in each of its resting orientations as a top-view template
(:mod:`legocli.perception.fitting.templates`). A detection is scored against each template laid on its
measured box in every orientation the box allows (:mod:`legocli.perception.fitting.match`): a chi-square of
the box, the top height and the surface. Rectangular templates (standing, flat upside down) are laid
on the footprint fit of the detection, the others on bounding boxes of everything seen
(:mod:`legocli.perception.fitting.hypotheses`); all but standing placements are then sharpened with the
rays that hit and missed the brick (:mod:`legocli.perception.fitting.posefit`). The best
placement of the winning class gives the pose, the brick's full orientation (which end of a sloped
brick is high) and what a grasp needs: the centre of the brick's bounding box, the width across
which to close and the height of the top.

Two templates can explain the samples equally well; then the exact views of both are ray-cast
(:mod:`legocli.perception.fitting.verify`) and compared with the measured depth pixel by pixel. This
separates an upside-down X1_Y2_Z2 from an upside-down X1_Y2_Z2_TWINFILLET, whose flat bottoms are
the same and which differ only in the side walls seen off the optical axis.

A detection without samples (made by hand) is classified as a standing brick from its footprint,
height and body-top profile alone, as before assignment 3.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from legocli.assets.brick_mesh import top_profile_m
from legocli.catalog import BRICKS, NUM_CLASSES, BrickClass
from legocli.geometry.transforms import matrix_to_quat, quat_to_matrix
from legocli.perception.detection.localize import PROFILE_BIN_M, Detection, HeightProfile
from legocli.perception.fitting.footprint import Footprint, wrap_half_turn
from legocli.perception.fitting.hypotheses import best_per_class
from legocli.perception.fitting.match import Placement
from legocli.perception.fitting.verify import TIE_CHI2, refine_view, view_misfit

SIZE_SIGMA_M = 0.005
"""Tolerance of a measured footprint side, metres (sides are 32 mm apart)."""
HEIGHT_SIGMA_M = 0.005
"""Tolerance of the measured height, metres (Z1 and Z2 are 19 mm apart)."""
PROFILE_SIGMA_M = 0.004
"""Tolerance of one bin of the body-top profile, metres."""
PROFILE_CORRELATION_M = 0.008
"""Bins closer than this are not independent evidence (a stud shadows ~8 mm of body top)."""
PROFILE_END_MARGIN_M = 0.004
"""Bins this close to an end of the footprint are left out (outline pixels, lip walls)."""
PLAUSIBLE_CHI2 = 20.0
"""Largest misfit of a detection that is taken as one whole brick of its class."""
HUBER_K = 2.5
"""Residuals (in sigmas) beyond which a profile bin's loss grows linearly, not quadratically."""
MIN_BIN_POINTS = 3


_NAN2 = (math.nan, math.nan)


@dataclass(frozen=True)
class Classification:
    """The class of a detection, the pose of the brick and what a grasp needs.

    Attributes:
        class_index: catalogue index 0-10 of the best class.
        confidence: score of the best class, in (0, 1].
        scores: 11 scores (one per class, summing to 1).
        axis_yaw_rad: direction of the brick's y axis (its long axis; the slope axis of a square
            fillet brick) in the world, modulo pi, in [-pi/2, pi/2).
        slope_direction_sign: +1 if the slope goes down towards the end at
            ``(cos axis_yaw_rad, sin axis_yaw_rad)`` (that end is the low lip; the studs are at the
            other end), -1 for the opposite end, 0 for classes without a single slope direction.
        chi2: misfit of the best class (box, height and surface), dimensionless; small (< ~10)
            for a brick seen whole.
        pose: ``"standing"``, ``"lying"`` or ``"upside_down"`` (see
            :func:`legocli.perception.fitting.templates.pose_of_rotation`).
        rest: the resting orientation, one of :data:`legocli.perception.fitting.templates.RESTS`
            (``lying_px``: lying on the brick's +x face, ``lying_mx`` on its -x face).
        centre_xy_world_m: centre of the brick's catalogue bounding box, projected on the floor,
            world metres.
        grasp_yaw_rad: world direction along which the gripper's fingers close, in
            [-pi/2, pi/2): across the short side of the brick's box seen from above.
        grasp_width_m: the brick's extent along ``grasp_yaw_rad``, metres (at most 0.063 m, within
            the 85 mm gripper for every class and pose).
        grasp_height_m: height of the brick's top above the floor, metres (catalogue value of the
            class in its pose).
        quat_world_brick_xyzw: orientation of the catalogue brick frame in the world, xyzw; for
            symmetric classes one of the equivalent orientations.
    """

    class_index: int
    confidence: float
    scores: tuple[float, ...]
    axis_yaw_rad: float
    slope_direction_sign: int
    chi2: float
    pose: str = "standing"
    rest: str = "standing"
    centre_xy_world_m: tuple[float, float] = _NAN2
    grasp_yaw_rad: float = math.nan
    grasp_width_m: float = math.nan
    grasp_height_m: float = math.nan
    quat_world_brick_xyzw: tuple[float, float, float, float] = (math.nan,) * 4

    @property
    def plausible(self) -> bool:
        """False when even the best class fits badly: merged bricks, a cut-off brick."""
        return self.chi2 <= PLAUSIBLE_CHI2

    @property
    def R_world_brick(self) -> np.ndarray:
        """3x3 orientation of the brick frame in the world (NaN when not estimated)."""
        return quat_to_matrix(self.quat_world_brick_xyzw)

    @property
    def brick(self) -> BrickClass:
        """The catalogue entry of the best class."""
        return BRICKS[self.class_index]

    @property
    def brick_yaw_rad(self) -> float:
        """Yaw of the catalogue brick frame in the world, radians in [-pi, pi).

        The brick frame's y axis points from the stud end to the slope's lip; for classes with a
        symmetry this is one of the equivalent yaws (see :attr:`yaw_period_rad`). It describes a
        standing brick; for the other poses use :attr:`quat_world_brick_xyzw`.
        """
        y_axis = self.axis_yaw_rad + (math.pi if self.slope_direction_sign < 0 else 0.0)
        return (y_axis - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi

    @property
    def yaw_period_rad(self) -> float:
        """Smallest rotation about z that maps a standing brick onto itself: 2 pi, pi or pi/2."""
        b = self.brick
        if b.slope in ("chamfer", "fillet"):
            return 2 * math.pi
        if b.slope == "none" and b.studs_x == b.studs_y:
            return math.pi / 2
        return math.pi


@cache
def _body_profile(index: int) -> tuple[np.ndarray, np.ndarray]:
    """Body top (y, z) polyline of a class along its y axis, metres (from the mesh generator)."""
    profile = top_profile_m(BRICKS[index])
    y = np.array([p[0] for p in profile])
    z = np.array([p[1] for p in profile])
    return y, z


def expected_body_top_m(b: BrickClass, y_m: np.ndarray) -> np.ndarray:
    """Height of the body's top surface (studs excluded) at positions along the brick's y axis, metres."""
    y, z = _body_profile(b.index)
    return np.interp(np.asarray(y_m, dtype=np.float64), y, z)


def _profile_chi2(b: BrickClass, profile: HeightProfile, flip: float) -> float:
    """Chi-square of a measured profile against a class, brick +y along ``flip`` * the profile axis."""
    positions, low, _high, counts = profile.as_arrays()
    if positions.size == 0:
        return math.inf
    half = b.size_y_m / 2 - PROFILE_END_MARGIN_M
    use = (np.abs(positions) < half) & (counts >= MIN_BIN_POINTS)
    if not np.any(use):
        return math.inf
    residual = np.abs(low[use] - expected_body_top_m(b, flip * positions[use])) / PROFILE_SIGMA_M
    # Huber loss: a few bins spoiled by a neighbour's pixels or a stud cannot outvote the rest.
    loss = np.where(residual < HUBER_K, residual**2, 2.0 * HUBER_K * residual - HUBER_K**2)
    return float(loss.sum()) * min(1.0, PROFILE_BIN_M / PROFILE_CORRELATION_M)


@dataclass(frozen=True)
class _Hypothesis:
    """One orientation of one class: brick +y along ``flip`` times the axis at ``profile_yaw_rad``."""

    chi2: float
    profile_yaw_rad: float
    flip: int

    def axis_and_sign(self) -> tuple[float, int]:
        """The brick's y axis wrapped to [-pi/2, pi/2), and ``flip`` re-expressed along that axis."""
        axis = wrap_half_turn(self.profile_yaw_rad)
        turned = math.cos(axis - self.profile_yaw_rad) < 0.0  # wrapping reversed the axis
        return axis, -self.flip if turned else self.flip


def _hypotheses(b: BrickClass, det: Detection) -> list[_Hypothesis]:
    """Every orientation of a standing brick of class ``b`` that fits the detection's footprint."""
    size_chi2 = ((det.size_short_m - b.size_x_m) / SIZE_SIGMA_M) ** 2
    size_chi2 += ((det.size_long_m - b.size_y_m) / SIZE_SIGMA_M) ** 2
    height_chi2 = ((det.height_m - b.height_m) / HEIGHT_SIGMA_M) ** 2
    axes = [(det.profile, det.yaw_rad)]
    if b.studs_x == b.studs_y:
        axes.append((det.cross_profile, det.yaw_rad + math.pi / 2))
    out = []
    for profile, yaw in axes:
        for flip in (1, -1):
            chi2 = size_chi2 + height_chi2 + _profile_chi2(b, profile, float(flip))
            out.append(_Hypothesis(chi2, yaw, flip))
    return out


def _scores(chi2: np.ndarray) -> np.ndarray:
    """Softmax of ``-chi2 / 2`` over the classes (uniform when no class is finite)."""
    finite = np.isfinite(chi2)
    if not finite.any():
        return np.full(NUM_CLASSES, 1.0 / NUM_CLASSES)
    weights = np.exp(np.where(finite, -0.5 * (chi2 - chi2[finite].min()), -np.inf))
    return weights / weights.sum()


def _classify_standing(detection: Detection) -> Classification:
    """Class of a standing brick from its footprint, height and top profile (no samples needed)."""
    best = [min(_hypotheses(b, detection), key=lambda h: h.chi2) for b in BRICKS]
    chi2 = np.array([h.chi2 for h in best])
    scores = _scores(chi2)
    k = int(np.argmax(scores)) if np.isfinite(chi2).any() else int(np.argmin(chi2))
    axis_yaw_rad, sign = best[k].axis_and_sign()
    if BRICKS[k].slope not in ("chamfer", "fillet"):
        sign = 0
    return Classification(
        class_index=k,
        confidence=float(scores[k]),
        scores=tuple(float(s) for s in scores),
        axis_yaw_rad=axis_yaw_rad,
        slope_direction_sign=int(sign),
        chi2=float(chi2[k]),
        centre_xy_world_m=detection.xy_world_m,
    )


def _settle_ties(best: list[tuple[float, Placement]], detection: Detection) -> list[tuple[float, Placement]]:
    """Add the ray-cast view misfit to classes that tie with the best one (see module docstring).

    Each tied class's placement is refined on its view; as the search can stall on the misfit's
    plateaus, it is also started from the other tied classes' refined placements (tied templates
    share their box), and the best result is kept. The tied classes keep these placements, a
    fraction of a pixel sharp.
    """
    lowest = min(chi2 for chi2, _ in best)
    tied = [i for i, (chi2, _) in enumerate(best) if chi2 <= lowest + TIE_CHI2]
    if len(tied) < 2:
        return best
    samples = detection.samples
    refined = [refine_view(best[i][1], samples) for i in tied]
    settled = []
    for i, own in zip(tied, refined, strict=True):
        template = best[i][1].template
        others = [dataclasses.replace(placement, template=template) for _, placement in refined]
        start = min(others, key=lambda p: view_misfit(p, samples))
        settled.append(min(own, refine_view(start, samples), key=lambda r: r[0]))
    lowest_misfit = min(misfit for misfit, _ in settled)
    out = list(best)
    for i, (misfit, placement) in zip(tied, settled, strict=True):
        out[i] = (best[i][0] + misfit - lowest_misfit, placement)
    return out


def _axis_and_sign(placement: Placement) -> tuple[float, int]:
    """Direction of the brick's y axis seen from above (modulo pi) and where +y points along it."""
    y_axis = placement.R_world_brick()[:, 1]
    axis = wrap_half_turn(math.atan2(y_axis[1], y_axis[0]))
    along = y_axis[0] * math.cos(axis) + y_axis[1] * math.sin(axis)
    return axis, (1 if along > 0 else -1)


def classify_geometry(detection: Detection) -> Classification:
    """Class and pose of a brick from its measured box, height and surface.

    Args:
        detection: a brick measured by :func:`legocli.perception.detection.localize.detect_bricks`.

    Returns:
        The classification; ``scores`` is a softmax of ``-chi2 / 2`` over the classes, each class
        taking its best resting orientation and placement.
    """
    if detection.samples is None:
        return _classify_standing(detection)
    footprint = Footprint(detection.xy_world_m, detection.yaw_rad, detection.size_short_m, detection.size_long_m)
    best = best_per_class(footprint, detection.height_m, detection.samples)
    best = _settle_ties(best, detection)
    chi2 = np.full(NUM_CLASSES, math.inf)
    for value, placement in best:
        chi2[placement.template.brick.index] = value
    scores = _scores(chi2)
    k = int(np.argmin(chi2))
    placement = next(p for _, p in best if p.template.brick.index == k)
    template = placement.template
    axis_yaw_rad, sign = _axis_and_sign(placement)
    if template.brick.slope not in ("chamfer", "fillet"):
        sign = 0
    return Classification(
        class_index=k,
        confidence=float(scores[k]),
        scores=tuple(float(s) for s in scores),
        axis_yaw_rad=axis_yaw_rad,
        slope_direction_sign=sign,
        chi2=float(chi2[k]),
        pose=template.pose,
        rest=template.rest,
        centre_xy_world_m=placement.brick_centre_xy_m(),
        grasp_yaw_rad=wrap_half_turn(placement.yaw_rad + math.pi / 2),
        grasp_width_m=template.size_short_m,
        grasp_height_m=template.top_m,
        quat_world_brick_xyzw=tuple(float(q) for q in matrix_to_quat(placement.R_world_brick())),
    )
