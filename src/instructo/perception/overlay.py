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


def segmentation_image(frame: RgbdFrame, models: Sequence[ObjectModel], scale: int = 3, margin: int = 40) -> np.ndarray:
    """The frame (scaled up ``scale`` times, RGB uint8) with each located object's pixels tinted, its fitted
    box drawn, its key point marked and a label (name, residual, share of the outline seen), cropped to the
    objects located plus ``margin`` pixels; the reasons for those not located are written at the top."""
    located: list[tuple[ObjectModel, Estimate]] = []
    failures: list[tuple[ObjectModel, PerceptionError]] = []
    for model in models:
        try:
            located.append((model, locate(frame, model)))
        except PerceptionError as exc:
            failures.append((model, exc))
    used: np.ndarray = np.zeros(frame.color.shape[:2], dtype=bool)
    for _, estimate in located:
        used |= estimate.mask
    image = np.where(used[..., None], frame.color, (frame.color * 0.55).astype(np.uint8))
    image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    for model, estimate in located:
        big_mask = cv2.resize(estimate.mask.astype(np.uint8), None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        contours, _ = cv2.findContours(big_mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(image, contours, -1, (255, 255, 255), 1)
        R_WO, p_WO = pose_matrix(estimate.pose)
        uv = _image_points(frame, model.corners_O @ R_WO.T + p_WO) * scale
        for a, b in _EDGES:
            cv2.line(image, _pixel(uv[a]), _pixel(uv[b]), (20, 20, 20), 1, cv2.LINE_AA)
        key = _image_points(frame, np.array([estimate.key_point]))[0] * scale
        cv2.drawMarker(image, _pixel(key), (255, 255, 255), cv2.MARKER_CROSS, 12, 2)
        label = f"{model.name} {estimate.residual * 1000:.2f} mm, {estimate.visible_fraction:.0%} seen"
        corner = uv.min(axis=0)
        cv2.putText(
            image, label, _pixel(corner - (10, 8)), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA
        )
    if used.any():
        rows, cols = np.nonzero(used)
        top, left = max(int(rows.min()) - margin, 0) * scale, max(int(cols.min()) - margin, 0) * scale
        height, width = used.shape[0], used.shape[1]
        bottom = (min(int(rows.max()) + margin, height - 1) + 1) * scale
        right = (min(int(cols.max()) + margin, width - 1) + 1) * scale
        image = np.ascontiguousarray(image[top:bottom, left:right])
    for row, (failed, error) in enumerate(failures):
        red, green, blue = (int(255 * c) for c in failed.color)
        where = (8, 20 + 20 * row)
        cv2.putText(image, str(error)[:100], where, cv2.FONT_HERSHEY_SIMPLEX, 0.5, (red, green, blue), 1, cv2.LINE_AA)
    return image


def draw_segmentation(frame: RgbdFrame, models: Sequence[ObjectModel], path: Path | str, scale: int = 3) -> Path:
    """Write ``segmentation_image`` as a PNG at ``path``."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(segmentation_image(frame, models, scale), cv2.COLOR_RGB2BGR))
    return out


def _pixel(uv: np.ndarray) -> tuple[int, int]:
    return (round(float(uv[0])), round(float(uv[1])))


def _image_points(frame: RgbdFrame, points_W: np.ndarray) -> np.ndarray:
    R_WC, p_WC = frame.X_WC[:3, :3], frame.X_WC[:3, 3]
    return frame.intrinsics.project((np.asarray(points_W) - p_WC) @ R_WC)
