"""Landmark re-localization in the mission: the baskets' rims correct a biased pose sensor.

The pose sensor may read ``true + b`` with a constant bias ``b`` (the ``default`` fault profile: 1 cm
in a random direction and 10 mrad), which puts every brick the upper camera sees up to 2 cm off:
the yaw error times the camera's 0.9 m lever arm adds to the offset. The baskets stand at the map's
positions, so whenever an upper-camera depth image shows a basket's rim (the drop check's "before"
image at every basket stop; an area look that happens to show one),
:func:`legocli.perception.landmarks.relocalize_from_boxes` fits where the base really was, and the
raw estimate minus that pose measures ``b``. :class:`legocli.control.pose_bias.PoseBiasFilter`
fuses those measurements; once its estimate is significant (an unbiased sensor is left alone: an
estimate of nothing would only add its own noise), the rig's
:class:`~legocli.control.pose_bias.BiasCorrectedSensor` takes it off every reading, so every decision
and every projection of what the cameras see uses the corrected pose. When the estimate changes,
the control loop's estimate is moved by the change at once (it would otherwise take the estimator's
time constant to follow), and the brick reports made so far are re-projected: each was placed
through the pose estimated at its look, which, with the bias known better now, is moved to
``raw - b_new`` (the reports made before the first basket stop end as accurate as the later ones).

Only the robot's own signals are read: the upper camera's depth, the map, its pose estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from legocli.mission.log import MissionLog
from legocli.mission.results import BrickReport
from legocli.mission.rig import Rig
from legocli.mission.task import BrickTask
from legocli.perception.landmarks import BoxLandmark, relocalize_from_boxes, reproject_xy

ESTIMATE_NOISE_FACTOR = 2.0
"""The averaged pose estimate a look is taken at is trusted to this many times the noise the
sensor's specification gives it (``sigma / sqrt(readings)``): a degraded sensor is noisier than its
datasheet, and the gate must not refuse its honest measurements."""


@dataclass(frozen=True)
class LookFrame:
    """The frame a look placed what it saw in.

    Attributes:
        est_pose: the base's estimated pose at the look (x_m, y_m, yaw_rad).
        bias: the bias estimate then taken off the sensor's readings (x_m, y_m, yaw_rad).
    """

    est_pose: tuple[float, float, float]
    bias: tuple[float, float, float]

    @property
    def raw_pose(self) -> tuple[float, float, float]:
        """The pose the uncorrected sensor gave (the estimate with the bias put back)."""
        return tuple(e + b for e, b in zip(self.est_pose, self.bias, strict=True))


class Relocalizer:
    """Updates the rig's bias estimate from basket rims and keeps the reports in the corrected frame.

    Inactive (every call a no-op) when the rig has no bias filter: no baskets, or
    ``base.landmark_relocalization`` off.

    Args:
        rig: the run's rig.
        log: the mission's log ("relocalized" and "landmark_refused" events).
    """

    def __init__(self, rig: Rig, log: MissionLog) -> None:
        self.rig, self.log = rig, log
        self.filter = rig.pose_bias
        b = rig.cfg.baskets
        half, wall = b.inner_size_m / 2.0, b.wall_thickness_m
        boxes = [BoxLandmark((float(x), float(y)), half, wall, b.wall_height_m) for x, y in rig.map.baskets_xy]
        self.boxes = boxes if self.filter is not None else []
        self._tracked: list[tuple[BrickTask, BrickReport, LookFrame]] = []

    @property
    def active(self) -> bool:
        """Whether looks at the baskets correct the pose."""
        return self.filter is not None

    def frame(self, est_pose: tuple[float, float, float]) -> LookFrame:
        """The frame of a look taken now at ``est_pose``."""
        bias = (0.0, 0.0, 0.0) if self.filter is None else self.filter.applied
        return LookFrame(tuple(float(v) for v in est_pose), bias)

    def observe(
        self, depth_m: np.ndarray, est_pose: tuple[float, float, float], averaged_s: float
    ) -> tuple[float, float, float]:
        """Correct the pose from a basket's rim in an upper-camera depth image, if it shows one.

        Args:
            depth_m: the upper camera's depth image (metres), taken standing still at ``est_pose``.
            est_pose: the loop's estimate when it was taken (x_m, y_m, yaw_rad).
            averaged_s: how long the pose readings were averaged into that estimate, seconds.

        Returns:
            The estimated pose now: ``est_pose`` moved by the change of the bias estimate (the
            control loop's estimate is moved alike), or ``est_pose`` when nothing changed.
        """
        if self.filter is None:
            return est_pose
        eyes = self.rig.eyes
        c = relocalize_from_boxes(depth_m, eyes.upper_model, eyes.T_base_upper, est_pose, self.boxes)
        if not c.found:
            return est_pose
        before = np.array(self.filter.applied)
        covariance = c.covariance + np.diag(np.square(self._estimate_sigma(averaged_s)))
        dx, dy, dyaw = c.offset
        seen = f"rim of the basket of class {c.landmark} ({c.points} points): "
        seen += f"pose off by ({1000 * dx:+.1f}, {1000 * dy:+.1f}) mm {1000 * dyaw:+.1f} mrad"
        loop = self.rig.loop
        if not self.filter.update(self.frame(est_pose).raw_pose, c.corrected_pose, covariance, loop.mission_time_s):
            self.log.event("landmark_refused", f"{seen}: too far from the bias estimate, not used")
            return est_pose
        delta = np.array(self.filter.applied) - before
        if delta.any():
            p = loop.pose
            loop.estimator.reset(p.x_m - delta[0], p.y_m - delta[1], p.yaw_rad - delta[2])
            for task, report, frame in self._tracked:
                task.report = self._in_current_frame(report, frame)
        bx, by, byaw = (1000 * float(v) for v in self.filter.bias)
        sx, _, syaw = (1000 * v for v in self.filter.sigma)
        used = "taken off" if self.filter.significant else "not significant: not taken off"
        bias = f"sensor bias ({bx:+.1f}, {by:+.1f}) mm {byaw:+.1f} mrad, sigma {sx:.1f} mm {syaw:.1f} mrad"
        self.log.event("relocalized", f"{seen}; {bias}, {used}")
        return (est_pose[0] - float(delta[0]), est_pose[1] - float(delta[1]), est_pose[2] - float(delta[2]))

    def track(self, task: BrickTask, frame: LookFrame | None) -> None:
        """Keep a new report in the corrected frame from now on; ``frame``: its look's (None: now)."""
        if self.filter is None:
            return
        frame = frame or self.frame(self.rig.estimated_pose())
        self._tracked.append((task, task.report, frame))
        task.report = self._in_current_frame(task.report, frame)

    def _in_current_frame(self, report: BrickReport, frame: LookFrame) -> BrickReport:
        """A report made at a look, moved to where the current bias estimate says the base was then."""
        now = self.frame(frame.est_pose).bias
        if now == frame.bias:
            return report
        corrected = tuple(r - b for r, b in zip(frame.raw_pose, now, strict=True))
        dyaw = corrected[2] - frame.est_pose[2]
        grasp_yaw = report.grasp_yaw_rad
        return replace(
            report,
            estimated_xy_m=reproject_xy(report.estimated_xy_m, frame.est_pose, corrected),
            estimated_yaw_rad=report.estimated_yaw_rad + dyaw,
            grasp_yaw_rad=None if grasp_yaw is None else grasp_yaw + dyaw,
        )

    def _estimate_sigma(self, averaged_s: float) -> np.ndarray:
        """Standard deviations of a pose estimate averaged over ``averaged_s`` (x_m, y_m, yaw_rad)."""
        base = self.rig.cfg.base
        readings = max(1, round(averaged_s / self.rig.loop.control_dt_s))
        sigma = np.array([base.pose_noise_xy_m, base.pose_noise_xy_m, base.pose_noise_yaw_rad])
        return ESTIMATE_NOISE_FACTOR * sigma / math.sqrt(readings)
