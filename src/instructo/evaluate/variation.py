"""Variation a real cell has, beyond where the objects stand: friction, mass, the camera's calibration.

    Variation(friction=0.3, mass=0.2, camera_offset=0.005, camera_turn=math.radians(1))
        --friction 30 --mass 20 --camera-pose-error 5,1
    scene_variation(variation, seed=3, index=4)  ->  SceneVariation(friction_scale=1.17, mass_scale=0.91, ...)

Scene ``i`` of seed ``s`` draws, from a generator seeded with ``(s, i, 1)`` alone (the positions use
``(s, i)``, the faults their own), in this order and always all of them, so that asking for one
factor leaves the others' draws as they were:

- ``friction_scale``: uniform in [1 - friction, 1 + friction]; every contact's static and dynamic
  friction coefficient is scaled by it (``TwinConfig.friction_scale``: each geometry's, so every
  pair's combined coefficient scales alike);
- ``mass_scale``: uniform in [1 - mass, 1 + mass]; every movable object's mass and inertia;
- the camera's calibration error (``TwinConfig.camera_pose_error``, X_CB: the camera pose the
  estimator believes, in the true camera's frame, while the camera renders from the true one): a
  translation of length uniform in [0, camera_offset] in a direction uniform on the sphere, then a
  turn by an angle uniform in [0, camera_turn] about an axis uniform on the sphere.

The camera-noise model (``--camera-noise``) is a ``TwinConfig`` field of its own: pass it in
``twin_options``; a per-scene seed for it belongs in ``SceneVariation.twin_fields``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from instructo.errors import ValidationError
from instructo.geometry import Pose

__all__ = ["SceneVariation", "Variation", "parse_camera_pose_error", "parse_percent", "scene_variation"]

_STREAM = 1  # the third word of the variation's seed: (seed, index, 1)


@dataclass(frozen=True)
class Variation:
    """How much the scenes vary beyond the positions: fractions (0.3 is 30%), m and rad."""

    friction: float = 0.0  # largest relative change of the friction coefficients
    mass: float = 0.0  # largest relative change of every movable object's mass
    camera_offset: float = 0.0  # m: largest translation of the camera's calibration error
    camera_turn: float = 0.0  # rad: largest turn of the camera's calibration error

    def __post_init__(self) -> None:
        for name in ("friction", "mass"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value < 1.0):
                raise ValidationError(f"the {name} variation must be a fraction in [0, 1) (0.3 for 30%), got {value!r}")
        for name in ("camera_offset", "camera_turn"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValidationError(f"the {name} variation must be finite and >= 0, got {value!r}")
        if self.camera_turn >= math.pi:
            raise ValidationError(f"the camera_turn variation must be below 180 degrees, got {self.camera_turn!r} rad")

    @property
    def any(self) -> bool:
        return any((self.friction, self.mass, self.camera_offset, self.camera_turn))

    def as_dict(self) -> dict[str, float]:
        return {
            "friction_pct": round(self.friction * 100, 4),
            "mass_pct": round(self.mass * 100, 4),
            "camera_offset_mm": round(self.camera_offset * 1000, 4),
            "camera_turn_deg": round(math.degrees(self.camera_turn), 4),
        }


@dataclass(frozen=True)
class SceneVariation:
    """One scene's draw: the scales and the camera's calibration error (translation m, rotation
    vector rad, both in the true camera frame C)."""

    friction_scale: float = 1.0
    mass_scale: float = 1.0
    camera_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    camera_rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def camera_error_m(self) -> float:
        return math.hypot(*self.camera_offset)

    @property
    def camera_error_rad(self) -> float:
        return math.hypot(*self.camera_rotation)

    def camera_pose_error(self) -> Pose | None:
        """X_CB, the believed camera frame B in the true one C; None when there is no error."""
        angle = self.camera_error_rad
        if angle == 0.0 and self.camera_error_m == 0.0:
            return None
        axis = np.asarray(self.camera_rotation) / angle if angle > 0 else np.zeros(3)
        x, y, z = (float(v) for v in axis * math.sin(angle / 2.0))
        return Pose(self.camera_offset, (x, y, z, math.cos(angle / 2.0)))

    def twin_fields(self) -> dict[str, Any]:
        """The ``TwinConfig`` fields this draw sets."""
        return {
            "friction_scale": self.friction_scale,
            "mass_scale": self.mass_scale,
            "camera_pose_error": self.camera_pose_error(),
        }

    def as_dict(self) -> dict[str, Any]:
        return {
            "friction_scale": round(self.friction_scale, 6),
            "mass_scale": round(self.mass_scale, 6),
            "camera_error_mm": round(self.camera_error_m * 1000, 4),
            "camera_error_deg": round(math.degrees(self.camera_error_rad), 4),
            "camera_offset_mm": [round(v * 1000, 4) for v in self.camera_offset],
            "camera_rotation_deg": [round(math.degrees(v), 4) for v in self.camera_rotation],
        }


def scene_variation(variation: Variation | None, *, seed: int, index: int) -> SceneVariation | None:
    """Scene ``index`` of ``seed``'s draw (see the module's docstring); None without variation."""
    if variation is None or not variation.any:
        return None
    rng = np.random.default_rng([seed, index, _STREAM])
    friction = 1.0 + float(rng.uniform(-variation.friction, variation.friction))
    mass = 1.0 + float(rng.uniform(-variation.mass, variation.mass))
    offset = _direction(rng) * variation.camera_offset * float(rng.uniform())
    rotation = _direction(rng) * variation.camera_turn * float(rng.uniform())
    return SceneVariation(
        friction_scale=friction,
        mass_scale=mass,
        camera_offset=tuple(float(v) for v in offset),  # type: ignore[arg-type]
        camera_rotation=tuple(float(v) for v in rotation),  # type: ignore[arg-type]
    )


def _direction(rng: np.random.Generator) -> np.ndarray:
    """A unit vector uniform on the sphere."""
    while True:
        v = rng.normal(size=3)
        n = float(np.linalg.norm(v))
        if n > 1e-9:
            return v / n


def parse_percent(text: str | float, flag: str) -> float:
    """``--friction 30`` -> 0.3: a percentage in [0, 100)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValidationError(f"{flag} takes a percentage in [0, 100), e.g. {flag} 30; got {text!r}") from None
    if not (math.isfinite(value) and 0.0 <= value < 100.0):
        raise ValidationError(f"{flag} takes a percentage in [0, 100), e.g. {flag} 30; got {text!r}")
    return value / 100.0


def parse_camera_pose_error(text: str) -> tuple[float, float]:
    """``--camera-pose-error 5,1`` -> (0.005 m, 1 degree in rad): the calibration error's largest
    translation (mm) and turn (degrees)."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        if len(parts) != 2:
            raise ValueError
        mm, deg = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValidationError(
            "--camera-pose-error takes MM,DEG (the largest translation in mm and turn in degrees), "
            f"e.g. 5,1; got {text!r}"
        ) from None
    if not (math.isfinite(mm) and mm >= 0 and math.isfinite(deg) and 0 <= deg < 180):
        raise ValidationError(f"--camera-pose-error takes MM >= 0 and DEG in [0, 180), got {text!r}")
    return mm / 1000.0, math.radians(deg)
