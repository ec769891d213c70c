"""Image degradations for fault injection: sensor noise, blur, a change of lighting.

What a faulty camera does to the images the simulator renders (its one user is
:meth:`legocli.sim.faults.FaultInjector.perturb_image`), so it lives with the simulator, not with the
perception that has to cope with it. Pure array functions (numpy, OpenCV); the random draws come
from a ``numpy.random.Generator`` the caller passes in. RGB images are uint8 arrays (H, W, 3);
depth images are float32 (H, W) in metres along the optical axis.

Lighting is changed in image space, as a first-order model of what a different light does to a
matte scene: a coloured light scales each channel (a per-channel gain), and a light from another
direction makes one side of the view brighter than the other (a linear brightness ramp across
the image). The black floor stays black under both, as it would under any light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Lighting:
    """A lighting change applied to an RGB image.

    Attributes:
        gain_rgb: multiplier of each channel (red, green, blue); 1 is unchanged.
        gradient: relative brightness change from the image centre to its corners along
            ``direction_rad`` (0.2: corners 20 % brighter on one side, 20 % darker on the other).
        direction_rad: direction of increasing brightness in the image, from the +column axis
            towards the +row axis (image right, then down).
    """

    gain_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    gradient: float = 0.0
    direction_rad: float = 0.0


def sample_lighting(rng: np.random.Generator, colour_range: float, gradient: float) -> Lighting:
    """A random lighting change: each gain uniform in 1 +- ``colour_range``, a ramp of up to ``gradient``.

    Args:
        rng: the generator to draw from (three gains, one gradient size, one direction).
        colour_range: half-width of the gain interval, a fraction below 1.
        gradient: largest ramp size, a fraction below 1.
    """
    gains = rng.uniform(1.0 - colour_range, 1.0 + colour_range, size=3)
    size = float(rng.uniform(0.0, gradient))
    direction = float(rng.uniform(-math.pi, math.pi))
    return Lighting((float(gains[0]), float(gains[1]), float(gains[2])), size, direction)


def relight(rgb: np.ndarray, lighting: Lighting) -> np.ndarray:
    """``rgb`` under another light (see :class:`Lighting`); values are clipped to 0-255."""
    h, w = rgb.shape[:2]
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float32)
    half_diag = max(1.0, math.hypot((w - 1) / 2.0, (h - 1) / 2.0))
    along = ((cols - (w - 1) / 2.0) * math.cos(lighting.direction_rad)) + (
        (rows - (h - 1) / 2.0) * math.sin(lighting.direction_rad)
    )
    ramp = 1.0 + lighting.gradient * along / half_diag
    scale = ramp[:, :, None] * np.asarray(lighting.gain_rgb, dtype=np.float32)[None, None, :]
    return np.clip(np.rint(rgb.astype(np.float32) * scale), 0, 255).astype(np.uint8)


def blur(rgb: np.ndarray, kernel_px: int) -> np.ndarray:
    """Gaussian blur with an odd square kernel (sigma from the kernel size, OpenCV's rule); 0 or 1: a copy."""
    if kernel_px <= 1:
        return rgb.copy()
    if kernel_px % 2 == 0:
        raise ValueError(f"blur kernel must be odd, got {kernel_px}")
    return cv2.GaussianBlur(rgb, (kernel_px, kernel_px), 0)


def add_intensity_noise(rgb: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Additive Gaussian noise of ``sigma`` intensity levels on every channel, rounded, clipped to 0-255."""
    if sigma <= 0:
        return rgb.copy()
    noisy = rgb.astype(np.float32) + rng.normal(0.0, sigma, size=rgb.shape).astype(np.float32)
    return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)


def add_depth_noise(depth_m: np.ndarray, sigma_m: float, rng: np.random.Generator) -> np.ndarray:
    """Additive Gaussian noise of ``sigma_m`` metres on a depth image (float32, never below 0)."""
    if sigma_m <= 0:
        return depth_m.copy()
    noisy = depth_m.astype(np.float32) + rng.normal(0.0, sigma_m, size=depth_m.shape).astype(np.float32)
    return np.maximum(noisy, 0.0).astype(np.float32)
