"""Segmentation by color: the pixels whose hue is the object's, split into connected regions.

Shading scales a surface's RGB and a white highlight adds to all three channels; neither moves
its hue much, so the mask is a window of hue around the object's nominal color, with enough
saturation (a grey or brown table, a white robot, the sky are out) and value (no black shadows).
OpenCV does the work: ``cvtColor`` to HSV (full 0..255 hue range), ``inRange``, a morphological
opening against isolated pixels, ``connectedComponentsWithStats``.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["ColorWindow", "Region", "color_mask", "regions"]


@dataclass(frozen=True)
class ColorWindow:
    """Which pixels count as a color: hue within ``hue_tolerance`` (degrees) of the nominal hue, saturation
    and value (0..1) at least ``min_saturation`` and ``min_value``."""

    hue_tolerance: float = 10.0
    min_saturation: float = 0.45
    min_value: float = 0.12

    def hue_of(self, rgb: tuple[float, float, float]) -> float:
        """The nominal hue in degrees; ValueError for a color too grey or too dark to segment by hue."""
        problem = self.unsegmentable(rgb)
        if problem:
            raise ValueError(f"color {tuple(rgb)}: {problem}")
        return colorsys.rgb_to_hsv(*rgb)[0] * 360.0

    def unsegmentable(self, rgb: tuple[float, float, float] | tuple[float, ...]) -> str | None:
        """Why pixels of this color (RGB 0..1) would not pass the window, or None when they do."""
        r, g, b = (float(c) for c in rgb[:3])
        _, s, v = colorsys.rgb_to_hsv(r, g, b)
        if s < self.min_saturation:
            return f"too unsaturated (saturation {s:.2f}, below {self.min_saturation:g}) to segment by hue"
        if v < self.min_value:
            return f"too dark (value {v:.2f}, below {self.min_value:g}) to segment"
        return None

    def same_hue(self, a: tuple[float, ...], b: tuple[float, ...]) -> bool:
        """Would the window of color ``a`` take pixels of color ``b`` (hues within the tolerance)?"""
        ha, hb = (colorsys.rgb_to_hsv(*(float(c) for c in x[:3]))[0] * 360.0 for x in (a, b))
        gap = abs(ha - hb) % 360.0
        return min(gap, 360.0 - gap) <= self.hue_tolerance


@dataclass(frozen=True)
class Region:
    """One connected region of the mask: its pixels and where it is in the image."""

    mask: np.ndarray  # H x W bool, this region only
    area: int  # pixels
    bbox: tuple[int, int, int, int]  # x, y, width, height (pixels)
    centroid: tuple[float, float]  # u, v (pixels)


def color_mask(color: np.ndarray, rgb: tuple[float, float, float], window: ColorWindow) -> np.ndarray:
    """H x W bool: the pixels of ``color`` (H x W x 3 uint8 RGB) that are of the color ``rgb``."""
    hsv = cv2.cvtColor(color, cv2.COLOR_RGB2HSV_FULL)  # hue 0..255 for 0..360 degrees
    hue = window.hue_of(rgb) * 256.0 / 360.0
    tol = window.hue_tolerance * 256.0 / 360.0
    s_min, v_min = int(np.ceil(window.min_saturation * 255)), int(np.ceil(window.min_value * 255))
    lo, hi = hue - tol, hue + tol
    spans = [(max(lo, 0.0), min(hi, 255.0))]
    if lo < 0:  # the window wraps around red
        spans.append((lo + 256.0, 255.0))
    if hi > 255:
        spans.append((0.0, hi - 256.0))
    mask: np.ndarray = np.zeros(color.shape[:2], dtype=np.uint8)
    for a, b in spans:
        lower = np.array([int(np.ceil(a)), s_min, v_min], dtype=np.uint8)
        upper = np.array([int(np.floor(b)), 255, 255], dtype=np.uint8)
        mask = np.bitwise_or(mask, np.asarray(cv2.inRange(hsv, lower, upper), dtype=np.uint8))
    opened = cv2.morphologyEx(mask, cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3)))
    return np.asarray(opened).astype(bool)


def regions(mask: np.ndarray, min_area: int) -> list[Region]:
    """The 8-connected regions of ``mask`` with at least ``min_area`` pixels, largest first."""
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    found = []
    for label in range(1, count):
        area = int(stats[label, cv2.CC_STAT_AREA])
        if area < min_area:
            continue
        x, y, w, h = (
            int(stats[label, k]) for k in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT)
        )
        found.append(
            Region(labels == label, area, (x, y, w, h), (float(centroids[label, 0]), float(centroids[label, 1])))
        )
    return sorted(found, key=lambda r: -r.area)
