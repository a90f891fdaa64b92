"""How far a stereo depth camera's readings stray: the RMS error of each pixel, growing with z squared.

A stereo camera measures disparity d = f b / z (f the focal length in pixels, b the baseline) to
``subpixel`` pixels RMS, so a depth z is known to (Intel's formula for the RealSense D400 cameras)

    sigma(z) = z^2 * subpixel / (f * b)

about 5.6 mm per pixel at 1.5 m for a 55 mm baseline, f = 579 px and subpixel 0.08. The estimator
takes each point's tolerance from this (``RgbdFrame.depth_std``, a map of it per pixel) instead
of fixed millimetres; a frame without it is exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["StereoDepthNoise"]


@dataclass(frozen=True)
class StereoDepthNoise:
    """A stereo depth camera's expected depth error: ``baseline`` (m) between its two imagers and the RMS
    ``subpixel`` error (pixels) of its disparity."""

    baseline: float
    subpixel: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.baseline) and self.baseline > 0):
            raise ValueError(f"baseline must be a positive length in m, got {self.baseline!r}")
        if not (math.isfinite(self.subpixel) and self.subpixel >= 0):
            raise ValueError(f"subpixel must be a non-negative RMS in pixels, got {self.subpixel!r}")

    def std(self, z: np.ndarray | float, focal_px: float) -> np.ndarray:
        """The RMS depth error (m) of readings at depth ``z`` (m) for a focal length of ``focal_px``."""
        return np.asarray(np.square(z) * (self.subpixel / (focal_px * self.baseline)))

    def std_map(self, depth: np.ndarray, focal_px: float) -> np.ndarray:
        """H x W float32: ``std`` at every pixel with a reading (0 where there is none)."""
        valid = np.isfinite(depth) & (depth > 0)
        return np.where(valid, self.std(np.where(valid, depth, 0.0), focal_px), 0.0).astype(np.float32)
