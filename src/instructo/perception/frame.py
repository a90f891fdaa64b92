"""The estimator's camera inputs: pinhole intrinsics and one registered color + depth frame.

Conventions (those of Drake's ``RgbdSensor`` and of a RealSense with depth aligned to color):

- Camera frame C: +z out of the lens, +x to the image's right, +y down the image.
- Pixel (u, v) is column u, row v; pixel centres are at integer coordinates, so a point
  p_C = (x, y, z) images at u = fx x / z + cx, v = fy y / z + cy.
- ``depth[v, u]`` is the z coordinate in C (metres) of the surface seen at that pixel, not the
  range along the ray; 0, NaN and +inf mean "no reading".
- ``color[v, u]`` is that pixel's RGB (uint8), registered to the depth image (same intrinsics).

From a RealSense (pyrealsense2), with depth aligned to color by ``rs.align(rs.stream.color)``:
``CameraIntrinsics(i.width, i.height, i.fx, i.fy, i.ppx, i.ppy)`` from the color stream's
``rs.intrinsics`` ``i``; ``depth = np.asarray(depth_frame.get_data()) * depth_scale`` as float32;
``color`` from the color frame in RGB order; ``X_WC`` from the camera's extrinsic calibration;
``depth_std`` from ``StereoDepthNoise(baseline, subpixel).std_map(depth, i.fx)`` (the RMS error of each
reading; frames averaged by ``average_frames`` carry less).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["CameraIntrinsics", "RgbdFrame"]


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera without distortion: image size in pixels, focal lengths and principal point in
    pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size must be positive, got {self.width} x {self.height}")
        if not (math.isfinite(self.fx) and math.isfinite(self.fy) and self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")

    @classmethod
    def from_fov_y(cls, width: int, height: int, fov_y: float) -> CameraIntrinsics:
        """Square pixels, principal point at the image centre, vertical field of view ``fov_y`` (rad): the
        intrinsics Drake's ``CameraInfo(width, height, fov_y)`` makes."""
        f = height / 2.0 / math.tan(fov_y / 2.0)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def K(self) -> np.ndarray:
        """The 3 x 3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, p_C: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N x 2, u then v) of points p_C (N x 3, in C, z > 0)."""
        p = np.atleast_2d(np.asarray(p_C, dtype=float))
        return np.column_stack([self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy])


@dataclass(frozen=True, eq=False)
class RgbdFrame:
    """One registered frame of the fixed camera: ``color`` H x W x 3 uint8 RGB, ``depth`` H x W float32
    metres (z in C), the ``intrinsics`` of both and the camera's pose ``X_WC`` (4 x 4, world from camera)."""

    color: np.ndarray
    depth: np.ndarray
    intrinsics: CameraIntrinsics
    X_WC: np.ndarray
    time: float = 0.0  # s, when it was taken (the robot clock on the twin)
    # H x W float32 m: the expected RMS error of each depth reading (a stereo camera's grows with z squared,
    # ``StereoDepthNoise.std_map``; an average of frames has less); None: the depth is exact
    depth_std: np.ndarray | None = None

    def __post_init__(self) -> None:
        size = (self.intrinsics.height, self.intrinsics.width)
        if self.color.shape != (*size, 3) or self.color.dtype != np.uint8:
            raise ValueError(
                f"color must be {size[0]} x {size[1]} x 3 uint8, got {self.color.shape} {self.color.dtype}"
            )
        if self.depth.shape != size or self.depth.dtype != np.float32:
            raise ValueError(
                f"depth must be {size[0]} x {size[1]} float32 m, got {self.depth.shape} {self.depth.dtype}"
            )
        X = np.asarray(self.X_WC, dtype=float)
        if X.shape != (4, 4) or not np.allclose(X[3], (0, 0, 0, 1)):
            raise ValueError("X_WC must be a 4 x 4 homogeneous transform")
        R = X[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ValueError("X_WC's rotation must be orthonormal and right-handed")
        object.__setattr__(self, "X_WC", X)
        if self.depth_std is not None and (self.depth_std.shape != size or self.depth_std.dtype != np.float32):
            raise ValueError(
                f"depth_std must be {size[0]} x {size[1]} float32 m, got {self.depth_std.shape} {self.depth_std.dtype}"
            )

    def crop(self, left: int, top: int, width: int, height: int) -> RgbdFrame:
        """The window of ``width`` x ``height`` pixels at (``left``, ``top``), as a frame of its own: the same
        camera with its principal point moved (the images are views, not copies)."""
        k = self.intrinsics
        if not (0 <= left < left + width <= k.width and 0 <= top < top + height <= k.height):
            raise ValueError(
                f"crop {width} x {height} at ({left}, {top}) is not inside the {k.width} x {k.height} image"
            )
        window = CameraIntrinsics(width, height, k.fx, k.fy, k.cx - left, k.cy - top)
        rows, cols = slice(top, top + height), slice(left, left + width)
        std = None if self.depth_std is None else self.depth_std[rows, cols]
        return RgbdFrame(self.color[rows, cols], self.depth[rows, cols], window, self.X_WC, self.time, std)

    @property
    def camera_position_W(self) -> np.ndarray:
        """The lens centre in W."""
        return np.asarray(self.X_WC[:3, 3])
