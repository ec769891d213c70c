"""Classification of a standing brick from its measured geometry (report ch. 5.2).

The 11 classes differ in quantised dimensions (footprint sides of 1-4 studs, height Z1 or Z2) and in
the top's profile along the long axis: flat with studs, a planar chamfer or a concave fillet on one
end, or fillets at both ends. Every class is a template from the catalogue (and the body profile the
brick meshes are built from); a detection is scored against each one by a chi-square of its
footprint, its height and its body-top profile, over every orientation the footprint allows (the
two ends of the long axis; both axes of a square). The best orientation of the winning class also
says which end of the brick is high, which grasping needs.

Only standing bricks are modelled. Lying or upside-down poses would enter as further templates
(other footprints and profiles) in :func:`_hypotheses`; the scores stay a softmax over them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from legocli.assets.brick_mesh import top_profile_m
from legocli.catalog import BRICKS, NUM_CLASSES, BrickClass
from legocli.perception.footprint import wrap_half_turn
from legocli.perception.localize import PROFILE_BIN_M, Detection, HeightProfile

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
"""Largest misfit of a detection that is taken as one whole standing brick of its class."""
HUBER_K = 2.5
"""Residuals (in sigmas) beyond which a profile bin's loss grows linearly, not quadratically."""
MIN_BIN_POINTS = 3


@dataclass(frozen=True)
class Classification:
    """The class of a detection and the orientation of the brick.

    Attributes:
        class_index: catalogue index 0-10 of the best class.
        confidence: score of the best class, in (0, 1].
        scores: 11 scores (one per class, summing to 1).
        axis_yaw_rad: direction of the brick's y axis (its long axis; the slope axis of a square
            fillet brick) in the world, modulo pi, in [-pi/2, pi/2).
        slope_direction_sign: +1 if the slope goes down towards the end at
            ``(cos axis_yaw_rad, sin axis_yaw_rad)`` (that end is the low lip; the studs are at the
            other end), -1 for the opposite end, 0 for classes without a single slope direction.
        chi2: misfit of the best class (footprint, height and profile), dimensionless; small
            (< ~10) for a standing brick seen whole.
        pose: ``"standing"`` (the only pose modelled so far).
    """

    class_index: int
    confidence: float
    scores: tuple[float, ...]
    axis_yaw_rad: float
    slope_direction_sign: int
    chi2: float
    pose: str = "standing"

    @property
    def plausible(self) -> bool:
        """False when even the best class fits badly: merged bricks, a cut-off or lying brick."""
        return self.chi2 <= PLAUSIBLE_CHI2

    @property
    def brick(self) -> BrickClass:
        """The catalogue entry of the best class."""
        return BRICKS[self.class_index]

    @property
    def brick_yaw_rad(self) -> float:
        """Yaw of the catalogue brick frame in the world, radians in [-pi, pi).

        The brick frame's y axis points from the stud end to the slope's lip; for classes with a
        symmetry this is one of the equivalent yaws (see :attr:`yaw_period_rad`).
        """
        y_axis = self.axis_yaw_rad + (math.pi if self.slope_direction_sign < 0 else 0.0)
        return (y_axis - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi

    @property
    def yaw_period_rad(self) -> float:
        """Smallest rotation about z that maps the brick onto itself: 2 pi, pi or pi/2."""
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


def classify_geometry(detection: Detection) -> Classification:
    """Class of a standing brick from its footprint, height and top profile.

    Args:
        detection: a brick measured by :func:`legocli.perception.localize.detect_bricks`.

    Returns:
        The classification; ``scores`` is a softmax of ``-chi2 / 2`` over the classes, each class
        taking its best orientation.
    """
    best = [min(_hypotheses(b, detection), key=lambda h: h.chi2) for b in BRICKS]
    chi2 = np.array([h.chi2 for h in best])
    finite = np.isfinite(chi2)
    if not finite.any():
        scores = np.full(NUM_CLASSES, 1.0 / NUM_CLASSES)
    else:
        logit = np.where(finite, -0.5 * (chi2 - chi2[finite].min()), -np.inf)
        weights = np.exp(logit)
        scores = weights / weights.sum()
    k = int(np.argmax(scores)) if finite.any() else int(np.argmin(chi2))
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
    )
