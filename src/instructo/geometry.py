"""Poses as plain data that cross every boundary (graph, robot, API).

Monogram notation: ``X_WT`` is the pose of frame T (the suction tip) in frame W
(the world: robot base at the origin, x forward, y left, z up, table top at z = 0).
Translations are in metres, quaternions are ``(qx, qy, qz, qw)``, unit norm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pydrake.math import RigidTransform

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]

IDENTITY_QUATERNION: Quaternion = (0.0, 0.0, 0.0, 1.0)


def as_vector3(values: Sequence[float]) -> Vector3:
    if type(values) is tuple and len(values) == 3 and all(type(v) is float for v in values):
        return values  # already three floats
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def normalized_quaternion(values: Sequence[float]) -> Quaternion:
    """A unit quaternion (qx, qy, qz, qw) with qw >= 0, so equal rotations compare equal."""
    if type(values) is tuple and len(values) == 4 and all(type(v) is float for v in values):
        # the common case (every Pose the twin makes, 100 times a second): plain floats, no NumPy
        x, y, z, w = values
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        if math.isfinite(norm) and norm >= 1e-9:
            if w < 0:
                norm = -norm
            return (x / norm, y / norm, z / norm, w / norm)
    q = np.asarray(values, dtype=float)
    if q.shape != (4,):
        raise ValueError(f"a quaternion has 4 components (qx, qy, qz, qw), got {q.shape}")
    norm = float(np.linalg.norm(q))
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"quaternion {tuple(values)} has no direction")
    q = q / norm
    if q[3] < 0:
        q = -q
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


@dataclass(frozen=True)
class Pose:
    """A rigid transform: ``translation`` in metres and ``orientation`` as (qx, qy, qz, qw)."""

    translation: Vector3 = (0.0, 0.0, 0.0)
    orientation: Quaternion = IDENTITY_QUATERNION

    def __post_init__(self) -> None:
        object.__setattr__(self, "translation", as_vector3(self.translation))
        object.__setattr__(self, "orientation", normalized_quaternion(self.orientation))

    def to_rigid_transform(self) -> RigidTransform:
        """This pose as Drake's RigidTransform."""
        from pydrake.common.eigen_geometry import Quaternion as DrakeQuaternion
        from pydrake.math import RigidTransform, RotationMatrix

        x, y, z, w = self.orientation
        p = np.array(self.translation)
        return RigidTransform(RotationMatrix(DrakeQuaternion(w, x, y, z)), p)  # type: ignore[arg-type]  # pydrake stubs

    @classmethod
    def from_rigid_transform(cls, X: RigidTransform) -> Pose:
        q = X.rotation().ToQuaternion()
        x, y, z = X.translation().tolist()
        return cls((x, y, z), (q.x(), q.y(), q.z(), q.w()))

    def transform_point(self, p_B: Sequence[float]) -> Vector3:
        """p_A = X_AB * p_B."""
        return as_vector3(self.to_rigid_transform() @ np.asarray(p_B, dtype=float))

    def distance_to(self, other: Pose) -> float:
        """Translational distance in metres."""
        return math.dist(self.translation, other.translation)

    def angle_to(self, other: Pose) -> float:
        """Rotation angle in radians between the two orientations."""
        a, b = self.orientation, other.orientation
        dot = abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
        return 2.0 * math.acos(min(1.0, dot))

    def to_dict(self) -> dict[str, list[float]]:
        return {"translation": list(self.translation), "orientation": list(self.orientation)}
