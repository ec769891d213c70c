"""The pose sensor's bias, estimated from looks at known places and taken off its readings.

A biased pose sensor reads ``true + b``, with ``b = (bx_m, by_m, byaw_rad)`` constant over a run
(or drifting slowly). Every look at a landmark (:func:`legocli.perception.landmarks.relocalize_from_boxes`)
measures ``b`` at that moment: the raw estimate the robot had when it looked, minus the pose the
landmark says. :class:`PoseBiasFilter` fuses those measurements as a Kalman filter of a constant
(plus, optionally, a random walk of ``drift_sigma`` per square-root second), refusing one that is
too far from the others to be the same bias (a landmark mistaken for another, a frame taken while
the base was still moving). :meth:`PoseBiasFilter.correct` then takes the estimated bias off any
raw pose, also where no landmark is in view (the areas), but only once the estimate is significant:
while the hypothesis "no bias" explains the looks (a chi-square test at 1 %), nothing is taken off,
since an unbiased sensor corrected by an estimate of nothing gains only that estimate's noise.

The bias is additive in ``(x, y, yaw)``, as the sensor's error is; pass raw poses (estimates from
the uncorrected sensor), never already-corrected ones. Reference: Thrun, Burgard and Fox,
*Probabilistic Robotics*, ch. 3.2 (the Kalman filter).
"""

from __future__ import annotations

import math

import numpy as np


class PoseBiasFilter:
    """Kalman filter of the pose sensor's constant bias ``(bx_m, by_m, byaw_rad)``.

    Args:
        prior_sigma: standard deviations of the bias before any measurement (x_m, y_m, yaw_rad):
            what the sensor's specification allows.
        gate_sigma: a measurement farther than this many standard deviations (Mahalanobis) from
            the estimate is refused.
        significance_chi2: the estimate is taken off the readings once its squared Mahalanobis
            distance from zero exceeds this (and from then on): 11.34 is the 99th percentile of the
            chi-square distribution with 3 degrees of freedom.
        drift_sigma: random-walk growth of the bias per square-root second (x_m, y_m, yaw_rad);
            zeros for a constant bias.
    """

    def __init__(
        self,
        prior_sigma: tuple[float, float, float] = (0.03, 0.03, 0.03),
        gate_sigma: float = 4.0,
        drift_sigma: tuple[float, float, float] = (0.0, 0.0, 0.0),
        significance_chi2: float = 11.34,
    ) -> None:
        self.bias = np.zeros(3)
        self.covariance = np.diag(np.square(np.asarray(prior_sigma, dtype=float)))
        self.gate_sigma = gate_sigma
        self.significance_chi2 = significance_chi2
        self.significant = False
        self._drift = np.square(np.asarray(drift_sigma, dtype=float))
        self._time_s: float | None = None
        self.accepted = 0
        self.refused = 0
        self._applied: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._applied_for: np.ndarray | None = None
        self._applied_significant: bool | None = None

    def update(
        self,
        raw_pose: tuple[float, float, float],
        known_pose: tuple[float, float, float],
        covariance: np.ndarray,
        time_s: float | None = None,
    ) -> bool:
        """Fuse one measurement of the bias: the raw estimate and the pose a landmark says.

        Args:
            raw_pose: the base's estimate from the uncorrected sensor at the look (x_m, y_m, yaw_rad).
            known_pose: where the landmark (or a known start) says the base was.
            covariance: 3x3 covariance of that measurement (the landmark's, plus the raw
                estimate's own noise).
            time_s: when, for the drift; None to ignore it.

        Returns:
            Whether it was accepted (False: refused by the gate; the estimate is unchanged).
        """
        self._predict(time_s)
        z = np.array([raw_pose[0] - known_pose[0], raw_pose[1] - known_pose[1], raw_pose[2] - known_pose[2]])
        z[2] = math.remainder(z[2], 2.0 * math.pi)
        innovation = z - self.bias
        S = self.covariance + np.asarray(covariance, dtype=float)
        if not np.all(np.isfinite(S)) or float(innovation @ np.linalg.solve(S, innovation)) > self.gate_sigma**2:
            self.refused += 1
            return False
        K = self.covariance @ np.linalg.inv(S)
        self.bias = self.bias + K @ innovation
        self.covariance = (np.eye(3) - K) @ self.covariance
        self.covariance = (self.covariance + self.covariance.T) / 2.0
        self.accepted += 1
        chi2 = float(self.bias @ np.linalg.solve(self.covariance, self.bias))
        self.significant = self.significant or chi2 > self.significance_chi2
        return True

    def _predict(self, time_s: float | None) -> None:
        if time_s is None:
            return
        if self._time_s is not None and time_s > self._time_s:
            self.covariance = self.covariance + np.diag(self._drift * (time_s - self._time_s))
        self._time_s = time_s

    @property
    def applied(self) -> tuple[float, float, float]:
        """The bias :meth:`correct` takes off (x_m, y_m, yaw_rad): the estimate once significant, else zeros."""
        # Asked at every control step: the floats are kept until the estimate or its significance
        # is replaced (update() rebinds ``bias``; it never changes the array in place).
        if self._applied_for is not self.bias or self._applied_significant is not self.significant:
            self._applied = tuple(float(v) for v in self.bias) if self.significant else (0.0, 0.0, 0.0)
            self._applied_for, self._applied_significant = self.bias, self.significant
        return self._applied

    def correct(self, raw_pose: tuple[float, float, float]) -> tuple[float, float, float]:
        """A raw pose with the :attr:`applied` bias taken off."""
        bx, by, byaw = self.applied
        return (raw_pose[0] - bx, raw_pose[1] - by, raw_pose[2] - byaw)

    @property
    def sigma(self) -> tuple[float, float, float]:
        """Standard deviations of the bias estimate (x_m, y_m, yaw_rad)."""
        return tuple(float(v) for v in np.sqrt(np.diag(self.covariance)))


class BiasCorrectedSensor:
    """A pose sensor whose readings have a :class:`PoseBiasFilter`'s current estimate taken off.

    Args:
        sensor: anything with ``read() -> (x_m, y_m, yaw_rad)``, the raw sensor.
        bias: the filter; its estimate may change between readings (the next one uses it).
    """

    def __init__(self, sensor, bias: PoseBiasFilter) -> None:
        self._sensor = sensor
        self.bias = bias

    def read(self) -> tuple[float, float, float]:
        """One reading (x_m, y_m, yaw_rad) with the estimated bias taken off."""
        return self.bias.correct(self._sensor.read())
