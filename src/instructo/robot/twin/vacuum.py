"""The vacuum gripper's grasp model (the paper's, section "Simulation environment").

With suction on, when the distance from the suction tip to the nearest
point on a brick's surface first falls below ``distance_threshold`` a timer
starts; if it stays below (on the same brick) for ``lock_time`` the brick is
grasped. With suction off for ``release_time`` the brick is released. This
system decides; ``GraspLock`` carries the decision out in the plant (the
twin's loop applies it after each control tick, because a system cannot
change another system's context).

Distances are exact for boxes and cylinders: the tip point expressed in the
object's frame against the box's half extents or the cylinder's radius and
half height (zero or negative inside). A mesh counts as its bounding box: exact
on a flat top face at the top of the mesh, what the suction cup presses on.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from instructo.robot.twin.scene import GraspSpec
from instructo.robot.twin.scene_objects import SceneObject

__all__ = ["VacuumGripper", "box_distance", "cylinder_distance"]

# Discrete state layout.
_SUCTION, _CANDIDATE, _SINCE, _HELD, _OFF_SINCE = range(5)
_NONE = -1.0


def box_distance(p_BQ: np.ndarray, half_extents: np.ndarray) -> float:
    """Signed distance from point Q to the surface of a box centred at B's origin (m)."""
    q = np.abs(p_BQ) - half_extents
    outside = float(np.linalg.norm(np.maximum(q, 0.0)))
    inside = float(min(np.max(q), 0.0))
    return outside + inside


def cylinder_distance(p_BQ: np.ndarray, radius: float, half_height: float) -> float:
    """Signed distance from point Q to the surface of a cylinder centred at B's origin, axis along B's z (m)."""
    q = np.array([float(np.hypot(p_BQ[0], p_BQ[1])) - radius, abs(float(p_BQ[2])) - half_height])
    outside = float(np.linalg.norm(np.maximum(q, 0.0)))
    inside = float(min(np.max(q), 0.0))
    return outside + inside


class VacuumGripper(LeafSystem):
    """Input ``body_poses`` (the plant's); state: suction, candidate brick, timer, held brick.

    Output ``state``: [suction (0/1), candidate index (-1: none), candidate since (s),
    held index (-1: none), suction off since (s, -1: on or never)]."""

    def __init__(
        self,
        grasp: GraspSpec,
        tip_body_index: int,
        X_HT: RigidTransform,
        brick_body_indices: Sequence[int],
        bricks: Sequence[SceneObject],
        period: float,
    ) -> None:
        super().__init__()
        self.set_name("vacuum_gripper")
        self._grasp = grasp
        self._hand = int(tip_body_index)
        self._X_HT = X_HT
        self._bricks = [int(i) for i in brick_body_indices]
        self._half = [np.asarray(brick.size, dtype=float) / 2.0 for brick in bricks]
        self._centre = [np.asarray(brick.centroid, dtype=float) for brick in bricks]
        self._cylinder = [brick.shape == "cylinder" for brick in bricks]
        self._poses_port = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        initial = np.array([0.0, _NONE, 0.0, _NONE, _NONE])
        self._state_index = self.DeclareDiscreteState(BasicVector(initial))  # type: ignore[arg-type]
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("state", self._state_index)

    # --- the loop's view -----------------------------------------------------------------

    def _values(self, context: Context) -> np.ndarray:
        values: np.ndarray = context.get_discrete_state(self._state_index).get_value()  # type: ignore[call-overload]
        return values

    def suction(self, context: Context) -> bool:
        return bool(self._values(context)[_SUCTION] > 0.5)

    def held(self, context: Context) -> int | None:
        value = int(self._values(context)[_HELD])
        return None if value < 0 else value

    def candidate(self, context: Context) -> int | None:
        value = int(self._values(context)[_CANDIDATE])
        return None if value < 0 else value

    def set_suction(self, context: Context, on: bool) -> None:
        """Switch the vacuum (the time it went off starts the release timer)."""
        state = context.get_mutable_discrete_state(self._state_index)  # type: ignore[call-overload]
        values = state.get_value().copy()
        if on and values[_SUCTION] < 0.5:
            values[_SUCTION], values[_OFF_SINCE] = 1.0, _NONE
        elif not on and values[_SUCTION] > 0.5:
            values[_SUCTION], values[_OFF_SINCE] = 0.0, context.get_time()
            values[_CANDIDATE] = _NONE
        state.set_value(values)

    def set_held(self, context: Context, held: int | None) -> None:
        """Set which brick is held (a world put back as recorded; the plant's lock follows)."""
        state = context.get_mutable_discrete_state(self._state_index)  # type: ignore[call-overload]
        values = state.get_value().copy()
        values[_HELD], values[_CANDIDATE] = (_NONE if held is None else float(held)), _NONE
        state.set_value(values)

    def distances(self, context: Context) -> np.ndarray:
        """Tip-to-surface distance of every brick (m), from the current body poses."""
        poses = self._poses_port.Eval(context)
        return self._distances(poses)  # type: ignore[arg-type]

    # --- the model -----------------------------------------------------------------------

    def _distances(self, poses: Sequence[RigidTransform]) -> np.ndarray:
        p_WT = (poses[self._hand] @ self._X_HT).translation()
        distances = []
        for body, half, centre, cylinder in zip(self._bricks, self._half, self._centre, self._cylinder, strict=True):
            p_BT = poses[body].inverse() @ p_WT - centre
            distances.append(cylinder_distance(p_BT, half[0], half[2]) if cylinder else box_distance(p_BT, half))
        return np.array(distances)

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        values = self._values(context).copy()
        now = context.get_time()
        suction = values[_SUCTION] > 0.5
        if values[_HELD] >= 0:
            release = self._grasp.release_time
            if not suction and values[_OFF_SINCE] >= 0 and now - values[_OFF_SINCE] >= release - 1e-9:
                values[_HELD], values[_OFF_SINCE] = _NONE, _NONE
        elif suction:
            distances = self._distances(self._poses_port.Eval(context))  # type: ignore[arg-type]
            nearest = int(np.argmin(distances))
            if distances[nearest] >= self._grasp.distance_threshold:
                values[_CANDIDATE] = _NONE
            elif values[_CANDIDATE] != nearest:
                values[_CANDIDATE], values[_SINCE] = nearest, now
            elif now - values[_SINCE] >= self._grasp.lock_time - 1e-9:
                values[_HELD], values[_CANDIDATE] = nearest, _NONE
        discrete_state.get_mutable_vector(self._state_index).set_value(values)  # type: ignore[arg-type]
