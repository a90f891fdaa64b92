"""What the estimator knows of an object before it looks: its color, its box and its affordance points.

An ``ObjectModel`` is made from the object's node in the knowledge graph (``ObjectRecord``) or the
robot's ``ObjectSpec``: the same Table I attributes, its ``shape`` among them ("box", "cylinder":
its axis along O's z, radius ``size[0] / 2``; a mesh is fitted as its bounding box). What the
segmentation looks for is the object's own ``rgba`` when it has one (the scene file's, stored on
the node); its color *name* is for people, and only an object without an rgba falls back to
``color_rgb`` of it (a ``#rrggbb`` string works too). The box is the axis-aligned bounding box of
the mesh points in O (its extents must agree with ``size``), or ``size`` centred on O when there
are no mesh points.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from instructo.geometry import Pose, Vector3, as_vector3

__all__ = ["NAMED_COLORS", "SHAPES", "ObjectModel", "color_rgb", "key_point", "pose_matrix"]

#: The shapes the estimator fits (a scene's mesh is fitted as its bounding box).
SHAPES = ("box", "cylinder")
_OUTLINE_RIM_POINTS = 48

#: Nominal sRGB (0..1) of the color names objects carry in the graph: the bricks of the paper's scene.
NAMED_COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.10, 0.10),
    "green": (0.10, 0.70, 0.15),
    "blue": (0.10, 0.25, 0.90),
    "yellow": (0.95, 0.85, 0.10),
    "orange": (0.95, 0.50, 0.05),
    "purple": (0.55, 0.15, 0.70),
    "cyan": (0.10, 0.80, 0.85),
    "magenta": (0.90, 0.10, 0.70),
}


def color_rgb(color: str) -> tuple[float, float, float]:
    """The nominal RGB (0..1) of a color name or ``#rrggbb``; ValueError lists the known names."""
    text = color.strip().lower()
    if text in NAMED_COLORS:
        return NAMED_COLORS[text]
    if len(text) == 7 and text.startswith("#"):
        try:
            r, g, b = (int(text[i : i + 2], 16) / 255.0 for i in (1, 3, 5))
        except ValueError:
            pass
        else:
            return (r, g, b)
    raise ValueError(f"unknown color {color!r}; known: {', '.join(sorted(NAMED_COLORS))} or #rrggbb")


def key_point(affordances_W: tuple[Vector3, ...]) -> Vector3:
    """The highest affordance (largest z in W); the first listed wins a tie (within 1e-9 m)."""
    if not affordances_W:
        raise ValueError("an object needs at least one affordance point")
    best = affordances_W[0]
    for point in affordances_W[1:]:
        if point[2] > best[2] + 1e-9:
            best = point
    return best


def pose_matrix(X_AB: Pose) -> tuple[np.ndarray, np.ndarray]:
    """R_AB (3 x 3) and p_AB (3) of a pose, with SciPy (the estimator does not need Drake)."""
    return Rotation.from_quat(X_AB.orientation).as_matrix(), np.asarray(X_AB.translation, dtype=float)


class _ObjectAttributes(Protocol):
    """Table I as both ``ObjectRecord`` (graph) and ``ObjectSpec`` (robot) carry it."""

    @property
    def name(self) -> str: ...
    @property
    def color(self) -> str: ...
    @property
    def size(self) -> Vector3: ...
    @property
    def affordances(self) -> tuple[Vector3, ...]: ...
    @property
    def mesh(self) -> tuple[Vector3, ...]: ...
    @property
    def rgba(self) -> tuple[float, ...]: ...
    @property
    def shape(self) -> str: ...


@dataclass(frozen=True)
class ObjectModel:
    """An object the camera looks for: ``color`` nominal RGB 0..1, ``size`` extents along O's axes (m),
    ``mesh`` surface points and ``affordances`` in O (m); ``shape`` "box" (a mesh is fitted as its
    bounding box) or "cylinder" (axis along O's z, radius ``size[0] / 2``, height ``size[2]``)."""

    name: str
    color: tuple[float, float, float]
    size: Vector3
    affordances: tuple[Vector3, ...]
    mesh: tuple[Vector3, ...] = ()
    shape: str = "box"

    def __post_init__(self) -> None:
        if len(self.size) != 3 or min(self.size) <= 0:
            raise ValueError(f"object {self.name!r}: size must be three positive extents, got {self.size}")
        if not self.affordances:
            raise ValueError(f"object {self.name!r} needs at least one affordance point")
        if len(self.color) != 3 or not all(0.0 <= c <= 1.0 for c in self.color):
            raise ValueError(f"object {self.name!r}: color must be RGB in 0..1, got {self.color}")
        if self.shape not in SHAPES:
            raise ValueError(f"object {self.name!r}: unknown shape {self.shape!r}; known: {', '.join(SHAPES)}")
        if self.shape == "cylinder" and not math.isclose(self.size[0], self.size[1], abs_tol=1e-6):
            raise ValueError(f"object {self.name!r}: a cylinder's size must be [2 r, 2 r, height], got {self.size}")
        if self.mesh:
            extent = np.ptp(np.asarray(self.mesh, dtype=float), axis=0)
            if not np.allclose(extent, self.size, atol=1e-4):
                raise ValueError(f"object {self.name!r}: mesh points span {tuple(extent)}, not its size {self.size}")

    @classmethod
    def from_attributes(cls, attributes: _ObjectAttributes) -> ObjectModel:
        """From an ``ObjectRecord`` (the graph's Object node) or an ``ObjectSpec``: the color is the
        object's own ``rgba`` (its name's nominal color when it has none)."""
        rgba = tuple(attributes.rgba)
        return cls(
            name=attributes.name,
            color=(rgba[0], rgba[1], rgba[2]) if len(rgba) >= 3 else color_rgb(attributes.color),
            size=as_vector3(attributes.size),
            affordances=tuple(as_vector3(p) for p in attributes.affordances),
            mesh=tuple(as_vector3(p) for p in attributes.mesh),
            shape="cylinder" if attributes.shape == "cylinder" else "box",
        )

    @property
    def radius(self) -> float:
        """A cylinder's radius (m): half its extent along O's x."""
        return float(self.size[0]) / 2.0

    def looks_like(self, other: ObjectModel, same_hue: Callable[[tuple[float, ...], tuple[float, ...]], bool]) -> bool:
        """Would the camera take ``other`` for this object: the same shape and size (within 1 mm) and a
        colour ``same_hue`` (a ``ColorWindow``'s) does not tell apart?"""
        return (
            self.shape == other.shape
            and bool(np.allclose(self.size, other.size, atol=1e-3))
            and same_hue(self.color, other.color)
        )

    @property
    def box_center_O(self) -> np.ndarray:
        """The box's centre in O."""
        if not self.mesh:
            return np.zeros(3)
        points = np.asarray(self.mesh, dtype=float)
        return np.asarray((points.min(axis=0) + points.max(axis=0)) / 2.0)

    @property
    def half_size(self) -> np.ndarray:
        half: np.ndarray = np.asarray(self.size, dtype=float) / 2.0
        return half

    @property
    def corners_O(self) -> np.ndarray:
        """The box's 8 corners in O (8 x 3)."""
        signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
        return np.asarray(self.box_center_O + signs * self.half_size)

    @property
    def outline_points_O(self) -> np.ndarray:
        """Points in O whose convex hull is the object's hull: a box's corners, or 48 points on each of a
        cylinder's two rims (the convex hull of their images is the cylinder's silhouette)."""
        if self.shape != "cylinder":
            return self.corners_O
        angles = np.linspace(0.0, 2.0 * math.pi, _OUTLINE_RIM_POINTS, endpoint=False)
        ring = np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)]) * self.radius
        h = self.half_size[2]
        up = np.array([0.0, 0.0, h])
        return np.asarray(self.box_center_O + np.concatenate([ring + up, ring - up]))

    @property
    def diagonal(self) -> float:
        return float(np.linalg.norm(self.size))

    def symmetries(self) -> tuple[np.ndarray, ...]:
        """The rotations S (3 x 3, in O) that map the box onto itself: R_WO and R_WO S look the same.
        A cylinder has these and every turn about its axis besides (its yaw is undefined)."""
        return _box_symmetries(tuple(float(s) for s in self.size))


@functools.lru_cache(maxsize=64)
def _box_symmetries(size: tuple[float, ...]) -> tuple[np.ndarray, ...]:
    """Signed permutation matrices with determinant 1 that keep the extents (cached per size; read only)."""
    found = []
    h = np.asarray(size) / 2.0
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((-1.0, 1.0), repeat=3):
            S = np.zeros((3, 3))
            for row, col in enumerate(perm):
                S[row, col] = signs[row]
            if np.linalg.det(S) > 0 and np.allclose(np.abs(S) @ h, h, atol=1e-6):
                found.append(S)
    return tuple(found)
