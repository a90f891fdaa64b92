"""Averaging a few frames of a static scene, as the RealSense temporal filter does: less depth noise.

    frames (N, one camera, nothing moving) --per pixel: median of the readings, drop those farther than
        ``outlier`` x their RMS from it (a flying pixel), mean of the rest--> one frame
    a pixel keeps a reading when at least ``persistence`` of the N frames had one near the median

The mean of n readings strays sqrt(n) times less: the frame's ``depth_std`` is each pixel's RMS over
the square root of how many readings it averaged (frames without ``depth_std`` are exact and averaged
as they are). Colours are averaged too (sensor noise drops the same way). librealsense's temporal
filter is an exponential moving average with a ``delta`` threshold and a "persistency" rule for
holes; for a static scene this is the same idea without the lag.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from instructo.perception.backprojection import valid_depth
from instructo.perception.frame import RgbdFrame

__all__ = ["average_frames"]


def average_frames(frames: Sequence[RgbdFrame], *, outlier: float = 3.0, persistence: int | None = None) -> RgbdFrame:
    """One frame from ``frames`` of one camera at one pose (a static scene). ``persistence``: how many frames
    must have a reading at a pixel near the others' (default: more than half of them)."""
    if not frames:
        raise ValueError("average_frames needs at least one frame")
    first = frames[0]
    if len(frames) == 1:
        return first
    for frame in frames[1:]:
        if frame.intrinsics != first.intrinsics or not np.allclose(frame.X_WC, first.X_WC):
            raise ValueError("average_frames takes frames of one camera at one pose")
    n = len(frames)
    need = persistence if persistence is not None else n // 2 + 1
    if not 1 <= need <= n:
        raise ValueError(f"persistence must be between 1 and the {n} frames, got {need}")
    depth = np.stack([f.depth for f in frames]).astype(np.float32)
    valid = np.stack([valid_depth(f.depth) for f in frames])
    median = _median(np.where(valid, depth, np.float32(np.inf)), valid.sum(axis=0))
    if first.depth_std is not None:
        std = np.stack([f.depth_std if f.depth_std is not None else np.zeros_like(first.depth_std) for f in frames])
        spread = outlier * np.max(np.where(valid, std, 0.0), axis=0)
    else:
        std, spread = None, np.zeros_like(median)
    near = valid & (np.abs(depth - median) <= np.maximum(spread, 1e-6))
    count = near.sum(axis=0)
    kept = count >= need
    total = np.where(near, depth, 0.0).sum(axis=0)
    mean = np.where(kept, total / np.maximum(count, 1), 0.0).astype(np.float32)
    depth_std = None
    if std is not None:
        rms = np.sqrt(np.where(near, np.square(std), 0.0).sum(axis=0) / np.maximum(count, 1))
        depth_std = np.where(kept, rms / np.sqrt(np.maximum(count, 1)), 0.0).astype(np.float32)
    color = np.rint(np.mean(np.stack([f.color for f in frames]).astype(np.float32), axis=0)).astype(np.uint8)
    return RgbdFrame(
        color=color,
        depth=mean,
        intrinsics=first.intrinsics,
        X_WC=first.X_WC,
        time=max(f.time for f in frames),
        depth_std=depth_std,
    )


def _median(values: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Per pixel, the median of the first ``count`` of ``values`` (N x H x W) once sorted: the readings, the
    missing ones set to +inf so that they sort last (0 where there is none)."""
    ordered = np.sort(values, axis=0)
    low = np.take_along_axis(ordered, np.maximum((count - 1) // 2, 0)[None], axis=0)[0]
    high = np.take_along_axis(ordered, np.maximum(count // 2, 0).clip(max=len(values) - 1)[None], axis=0)[0]
    return np.where(count > 0, (low + high) / 2, 0.0).astype(np.float32)
