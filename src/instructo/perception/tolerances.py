"""Each point's scales in a box's or cylinder's fit, from the expected RMS error of its depth.

On exact depth (the twin's renders) the fits use fixed millimetres, set on such frames; on a
stereo camera's depth, whose error grows with z squared (``RgbdFrame.depth_std``), every tolerance
grows with the point's own expected error, so a point is judged by what its camera can do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FIT_POINTS", "FREE_SPACE_STEP", "NOISE_INLIER", "NOISY_FIT_POINTS", "ROBUST_SCALE", "NoiseScales"]

FREE_SPACE_STEP = 0.004  # m towards the camera from each point: must be outside the object
ROBUST_SCALE = 0.0015  # m: residuals beyond this count less and less (soft L1)
FIT_POINTS = 300  # a fit uses at most this many points (evenly spread); the checks use them all
NOISY_FIT_POINTS = 600  # ... or this many when the depth is noisy
NOISE_INLIER = 3.0  # an inlier lies within this many times its expected RMS error of the surface


@dataclass(frozen=True, eq=False)
class NoiseScales:
    """Each point's scales in a fit, from the expected RMS ``std`` (m) of its depth (a stereo camera's grows
    with z squared): on exact depth (``std`` None) the fixed ones of before.

    - ``tolerance``: an inlier lies within sqrt(inlier_distance^2 + (3 std)^2) of the surface;
    - ``scale``: residuals are divided by sqrt(1.5 mm^2 + std^2) (a weighted fit: noisier points count
      less) and the robust soft-L1 loss bends beyond one such unit;
    - ``free_space_step``: the free-space point lies max(4 mm, 3 std) in front of each point (a noisy
      point a few millimetres deep must not push the box away);
    - ``fit_points``: noisy points are many and each says less: the fit takes up to 4 times as many.
    """

    std: np.ndarray | None
    tolerance: np.ndarray | float
    scale: np.ndarray | None
    free_space_step: np.ndarray | float
    fit_points: int

    @classmethod
    def of(cls, std: np.ndarray | None, n: int, inlier_distance: float) -> NoiseScales:
        if std is None:
            return cls(None, inlier_distance, None, FREE_SPACE_STEP, FIT_POINTS)
        sigma = np.asarray(std, dtype=float).reshape(-1)
        if len(sigma) != n:
            raise ValueError(f"point_std has {len(sigma)} values for {n} points")
        tolerance = np.sqrt(inlier_distance**2 + (NOISE_INLIER * sigma) ** 2)
        scale = np.sqrt(ROBUST_SCALE**2 + sigma**2)
        step = np.maximum(FREE_SPACE_STEP, NOISE_INLIER * sigma)[:, None]
        return cls(sigma, tolerance, scale, step, NOISY_FIT_POINTS)

    @property
    def exact(self) -> bool:
        return self.std is None

    def every(self, step: int) -> NoiseScales:
        """The scales of every ``step``-th point."""
        return self.subset(slice(None, None, step))

    def subset(self, index: slice | np.ndarray) -> NoiseScales:
        if self.std is None:
            return self
        assert self.scale is not None and isinstance(self.tolerance, np.ndarray)
        step = self.free_space_step
        assert isinstance(step, np.ndarray)
        return NoiseScales(self.std[index], self.tolerance[index], self.scale[index], step[index], self.fit_points)

    def rms_of(self, inliers: np.ndarray) -> float:
        """The RMS of the expected noise at the ``inliers`` (0 on exact depth)."""
        if self.std is None or not inliers.any():
            return 0.0
        return float(np.sqrt(np.mean(self.std[inliers] ** 2)))
