"""The minimum-jerk pose source: the desired tool pose X_WT(t) for differential IK.

The current ``MinimumJerkPose`` (or ``MinimumJerkPath`` through waypoints) lives in the context's abstract state, so a
context snapshot carries the motion in progress too. The output is only
evaluated when differential IK samples it (once per control period).

Differential IK integrates towards the pose it sampled at the *start* of a
period, so its command trails the path by one period (1.9 mm at 0.19 m/s,
a 10 cm/s move's peak). The source therefore looks ``lookahead`` ahead
(one control period), which removes that lag; the endpoint is unchanged.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, LeafSystem

from instructo.geometry import Pose
from instructo.robot.twin.trajectory import MinimumJerkPose, PosePath

__all__ = ["MinimumJerkPoseSource"]


class MinimumJerkPoseSource(LeafSystem):
    """Output ``X_WT_desired`` (RigidTransform) along the trajectory held in its state."""

    def __init__(self, initial: Pose, lookahead: float = 0.0) -> None:
        super().__init__()
        self._lookahead = lookahead
        self.set_name("minimum_jerk_pose_source")
        self._state = self.DeclareAbstractState(AbstractValue.Make(MinimumJerkPose.hold(initial, 0.0)))
        self.DeclareAbstractOutputPort(
            "X_WT_desired",
            lambda: AbstractValue.Make(RigidTransform()),
            self._calc,  # type: ignore[arg-type]
            prerequisites_of_calc={self.abstract_state_ticket(self._state), self.time_ticket()},
        )

    def trajectory(self, context: Context) -> PosePath:
        trajectory: PosePath = context.get_abstract_state(self._state).get_value()  # type: ignore[call-overload]
        return trajectory

    def set_trajectory(self, context: Context, trajectory: PosePath) -> None:
        context.get_mutable_abstract_state(self._state).set_value(trajectory)  # type: ignore[call-overload]

    def hold(self, context: Context, pose: Pose) -> None:
        """Stay at ``pose`` from now on."""
        self.set_trajectory(context, MinimumJerkPose.hold(pose, context.get_time()))

    def _calc(self, context: Context, output: AbstractValue) -> None:
        t = context.get_time() + self._lookahead
        output.set_value(self.trajectory(context).rigid_transform(t))
