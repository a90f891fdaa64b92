"""Minimum-jerk motion in Cartesian space (Flash and Hogan, 1985), position and orientation.

The path scale is the quintic ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` of
normalised time ``tau = (t - t0) / T``: its first and second derivatives are
zero at both ends, so velocity and acceleration are zero at start and goal.
Position moves on the straight line, orientation on the great arc (slerp),
both by ``s``. Times in s, positions in m, angles in rad, quaternions (x, y, z, w).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from pydrake.common.eigen_geometry import Quaternion as DrakeQuaternion
from pydrake.math import RigidTransform, RotationMatrix

from instructo.geometry import Pose

__all__ = ["MinimumJerkPath", "MinimumJerkPose", "PosePath", "min_jerk_scale", "move_duration", "slerp"]


def min_jerk_scale(tau: float) -> tuple[float, float, float]:
    """``(s, ds/dtau, d2s/dtau2)`` at ``tau``, clamped to [0, 1]."""
    t = min(max(tau, 0.0), 1.0)
    s = t**3 * (10.0 - 15.0 * t + 6.0 * t * t)
    ds = 30.0 * t * t * (1.0 - t) ** 2
    dds = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t)
    return s, ds, dds


# Above this dot product the two orientations are within 3e-5 rad: a normalised lerp between them is
# off the great arc by less than 1e-14 rad (at 0.9995, the old threshold, it was off by 1e-6 rad).
_LERP_ABOVE = 1.0 - 1e-10


def slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    """Spherical interpolation of unit quaternions (x, y, z, w) along the shorter arc."""
    q0 = np.asarray(q0, dtype=float)
    q1 = np.asarray(q1, dtype=float)
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > _LERP_ABOVE:  # nearly equal (sin(theta) would lose its precision): normalised lerp
        q = q0 + s * (q1 - q0)
        unit: np.ndarray = q / np.linalg.norm(q)
        return unit
    theta = math.acos(dot)
    arc: np.ndarray = (math.sin((1.0 - s) * theta) * q0 + math.sin(s * theta) * q1) / math.sin(theta)
    return arc


def move_duration(start: Pose, goal: Pose, speed: float, angular_speed: float, minimum: float = 0.1) -> float:
    """The move's duration in s: the slower of translation at ``speed`` (m/s, average) and rotation at
    ``angular_speed`` (rad/s, average), at least ``minimum``."""
    return max(start.distance_to(goal) / speed, start.angle_to(goal) / angular_speed, minimum)


@dataclass(frozen=True)
class MinimumJerkPose:
    """X_WT(t) from ``start`` at ``t0`` to ``goal`` at ``t0 + duration``; constant outside."""

    start: Pose
    goal: Pose
    t0: float
    duration: float

    @classmethod
    def hold(cls, pose: Pose, t: float) -> MinimumJerkPose:
        return cls(pose, pose, t, 0.0)

    @property
    def t_end(self) -> float:
        return self.t0 + self.duration

    def progress(self, t: float) -> float:
        """Normalised time in [0, 1]."""
        if self.duration <= 0.0:
            return 1.0
        return min(max((t - self.t0) / self.duration, 0.0), 1.0)

    # The path is sampled every control period (the pose source, the goal's checks): what does not
    # depend on t is computed once per path, and the per-sample arithmetic is on plain floats (the
    # same operations as ``slerp`` and the straight line, without NumPy's per-call cost on 3 or 4 numbers).

    @cached_property
    def _line(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Start translation and goal minus start."""
        p0, p1 = self.start.translation, self.goal.translation
        return p0, tuple(b - a for a, b in zip(p0, p1, strict=True))

    @cached_property
    def _arc(self) -> tuple[tuple[float, ...], tuple[float, ...], float]:
        """``slerp``'s constants: q0, q1 on q0's side of the sphere, and the angle between them (0: lerp)."""
        q0 = np.asarray(self.start.orientation, dtype=float)
        q1 = np.asarray(self.goal.orientation, dtype=float)
        dot = float(np.dot(q0, q1))
        if dot < 0.0:
            q1, dot = -q1, -dot
        theta = 0.0 if dot > _LERP_ABOVE else math.acos(dot)
        return tuple(q0.tolist()), tuple(q1.tolist()), theta

    @cached_property
    def _final(self) -> RigidTransform:
        """X_WT at and after the end (and throughout a hold)."""
        return self._rigid_transform(self.t_end)

    def _scale(self, t: float) -> float:
        if self.duration <= 0.0:
            return 1.0
        return min_jerk_scale((t - self.t0) / self.duration)[0]

    def _position(self, s: float) -> tuple[float, float, float]:
        (x, y, z), (dx, dy, dz) = self._line
        return (x + s * dx, y + s * dy, z + s * dz)

    def _orientation(self, s: float) -> tuple[float, float, float, float]:
        q0, q1, theta = self._arc
        if theta == 0.0:  # nearly equal: normalised lerp
            q = [a + s * (b - a) for a, b in zip(q0, q1, strict=True)]
            norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
            return (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm)
        w0, w1, sin = math.sin((1.0 - s) * theta), math.sin(s * theta), math.sin(theta)
        a, b, c, d = ((w0 * a + w1 * b) / sin for a, b in zip(q0, q1, strict=True))
        return (a, b, c, d)

    def position(self, t: float) -> np.ndarray:
        return np.array(self._position(self._scale(t)))

    def orientation(self, t: float) -> np.ndarray:
        return np.array(self._orientation(self._scale(t)))

    def pose(self, t: float) -> Pose:
        s = self._scale(t)
        return Pose(self._position(s), self._orientation(s))

    def rigid_transform(self, t: float) -> RigidTransform:
        """X_WT(t) as Drake's RigidTransform (what the controller samples 100 times a second)."""
        if t >= self.t_end:  # the same value every time: computed once
            return RigidTransform(self._final)
        return self._rigid_transform(t)

    def _rigid_transform(self, t: float) -> RigidTransform:
        s = self._scale(t)
        x, y, z, w = self._orientation(s)
        return RigidTransform(RotationMatrix(DrakeQuaternion(w, x, y, z)), np.array(self._position(s)))  # type: ignore[arg-type]


@dataclass(frozen=True)
class MinimumJerkPath:
    """X_WT(t) through ``legs``, each a ``MinimumJerkPose`` starting where and when the one before
    ends; the same interface as one leg (``progress`` runs over the whole path's time)."""

    legs: tuple[MinimumJerkPose, ...]

    @classmethod
    def through(
        cls, poses: tuple[Pose, ...], t0: float, speed: float, angular_speed: float
    ) -> MinimumJerkPath:
        """Straight minimum-jerk legs between consecutive ``poses``, each timed by ``move_duration``."""
        legs, t = [], t0
        for start, goal in itertools.pairwise(poses):
            duration = move_duration(start, goal, speed, angular_speed)
            legs.append(MinimumJerkPose(start, goal, t, duration))
            t += duration
        return cls(tuple(legs))

    @property
    def start(self) -> Pose:
        return self.legs[0].start

    @property
    def goal(self) -> Pose:
        return self.legs[-1].goal

    @property
    def t0(self) -> float:
        return self.legs[0].t0

    @property
    def duration(self) -> float:
        return self.legs[-1].t_end - self.legs[0].t0

    @property
    def t_end(self) -> float:
        return self.legs[-1].t_end

    def progress(self, t: float) -> float:
        if self.duration <= 0.0:
            return 1.0
        return min(max((t - self.t0) / self.duration, 0.0), 1.0)

    def leg(self, t: float) -> MinimumJerkPose:
        for leg in self.legs:
            if t < leg.t_end:
                return leg
        return self.legs[-1]

    def position(self, t: float) -> np.ndarray:
        return self.leg(t).position(t)

    def orientation(self, t: float) -> np.ndarray:
        return self.leg(t).orientation(t)

    def pose(self, t: float) -> Pose:
        return self.leg(t).pose(t)

    def rigid_transform(self, t: float) -> RigidTransform:
        return self.leg(t).rigid_transform(t)


PosePath = MinimumJerkPose | MinimumJerkPath
