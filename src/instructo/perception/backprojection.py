"""Back-projection: masked depth pixels to 3-D points in the camera frame C and the world frame W."""

from __future__ import annotations

import numpy as np

from instructo.perception.frame import RgbdFrame

__all__ = ["back_project", "depth_std_at", "valid_depth"]


def valid_depth(depth: np.ndarray) -> np.ndarray:
    """H x W bool: pixels with a depth reading (finite and positive)."""
    valid: np.ndarray = np.isfinite(depth) & (depth > 0)
    return valid


def back_project(frame: RgbdFrame, mask: np.ndarray) -> np.ndarray:
    """The points (N x 3, W, metres) seen at the pixels of ``mask`` that have a depth reading."""
    v, u = np.nonzero(mask & valid_depth(frame.depth))
    z = frame.depth[v, u].astype(float)
    k = frame.intrinsics
    p_C = np.column_stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z])
    return np.asarray(p_C @ frame.X_WC[:3, :3].T + frame.X_WC[:3, 3])


def depth_std_at(frame: RgbdFrame, mask: np.ndarray) -> np.ndarray | None:
    """The expected RMS depth error (m) at the same pixels as ``back_project``'s points, in its order; None
    when the frame's depth is exact."""
    if frame.depth_std is None:
        return None
    v, u = np.nonzero(mask & valid_depth(frame.depth))
    return np.asarray(frame.depth_std[v, u], dtype=float)
