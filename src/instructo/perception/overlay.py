"""A picture of what the estimator saw: each object's pixels, its fitted box and key point over the frame."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from instructo.errors import PerceptionError
from instructo.perception.frame import RgbdFrame
from instructo.perception.locate import Estimate, locate
from instructo.perception.model import ObjectModel, pose_matrix

__all__ = ["draw_segmentation", "segmentation_image"]

_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]  # corner index bits


def segmentation_image(frame: RgbdFrame, models: Sequence[ObjectModel], scale: int = 2) -> np.ndarray:
    """The frame (scaled up ``scale`` times, RGB uint8) with each located object's pixels tinted, its fitted
    box drawn, its key point marked and a label (name, residual, share of the outline seen), or the reason
    it could not be located."""
    image = frame.color.copy()
    dimmed = (image * 0.55).astype(np.uint8)
    results: list[tuple[ObjectModel, Estimate | PerceptionError]] = []
    for model in models:
        try:
            results.append((model, locate(frame, model)))
        except PerceptionError as exc:
            results.append((model, exc))
    used = np.zeros(image.shape[:2], dtype=bool)
    for _, result in results:
        if isinstance(result, Estimate):
            used |= result.mask
    image = np.where(used[..., None], image, dimmed)
    image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    failed_row = 0
    for model, result in results:
        rgb = tuple(int(255 * c) for c in model.color)
        if isinstance(result, PerceptionError):
            cv2.putText(
                image, str(result)[:90], (8, 20 + 18 * failed_row), cv2.FONT_HERSHEY_SIMPLEX, 0.45, rgb, 1, cv2.LINE_AA
            )
            failed_row += 1
            continue
        contours, _ = cv2.findContours(
            cv2.resize(result.mask.astype(np.uint8), None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST),
            cv2.RETR_EXTERNAL,
            cv2.CHAIN_APPROX_NONE,
        )
        cv2.drawContours(image, contours, -1, (255, 255, 255), 1)
        R_WO, p_WO = pose_matrix(result.pose)
        corners_W = model.corners_O @ R_WO.T + p_WO
        uv = _image_points(frame, corners_W) * scale
        for a, b in _EDGES:
            cv2.line(image, tuple(int(v) for v in uv[a]), tuple(int(v) for v in uv[b]), (20, 20, 20), 1, cv2.LINE_AA)
        key = _image_points(frame, np.array([result.key_point]))[0] * scale
        cv2.drawMarker(image, (int(key[0]), int(key[1])), (255, 255, 255), cv2.MARKER_CROSS, 10, 2)
        label = f"{model.name} {result.residual * 1000:.2f} mm {result.visible_fraction:.0%}"
        top_left = uv.min(axis=0)
        cv2.putText(
            image,
            label,
            (int(top_left[0]) - 10, int(top_left[1]) - 6),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.42,
            (255, 255, 255),
            1,
            cv2.LINE_AA,
        )
    return image


def draw_segmentation(frame: RgbdFrame, models: Sequence[ObjectModel], path: Path | str, scale: int = 2) -> Path:
    """Write ``segmentation_image`` as a PNG at ``path``."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(segmentation_image(frame, models, scale), cv2.COLOR_RGB2BGR))
    return out


def _image_points(frame: RgbdFrame, points_W: np.ndarray) -> np.ndarray:
    R_WC, p_WC = frame.X_WC[:3, :3], frame.X_WC[:3, 3]
    return frame.intrinsics.project((np.asarray(points_W) - p_WC) @ R_WC)
