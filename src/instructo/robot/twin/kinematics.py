"""The arm's kinematic model: a plant holding only the Panda and its tool frame.

It serves the differential-IK controller (which needs a plant whose
positions are exactly the seven arm joints), the home-configuration IK, and
the feasibility check that runs before a Cartesian goal is accepted: the same
differential IK the controller uses, integrated along the whole planned
minimum-jerk path from the current joint positions. If that dry run cannot
reach the goal (joint limits, reach), the controller could not either, so the
goal is rejected before the arm moves.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
    InverseKinematics,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.solvers import Solve

from instructo.geometry import Pose
from instructo.robot.twin.panda_model import add_panda
from instructo.robot.twin.scene import ToolSpec
from instructo.robot.twin.trajectory import PosePath

__all__ = ["READY_POSITIONS", "ArmKinematics", "DryRun"]

# The Panda's usual "ready" posture, a seed for IK and the posture differential IK stays near.
READY_POSITIONS = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


@dataclass(frozen=True)
class DryRun:
    """The outcome of following a path with differential IK, kinematically."""

    positions: np.ndarray  # final joint positions, rad
    position_error: float  # m, final tip position error
    angle_error: float  # rad, final tip orientation error
    stuck: bool  # differential IK reported it could not make progress at some point


class ArmKinematics:
    """The Panda and its tool frame T in a plant of its own (no bricks, no dynamics used)."""

    def __init__(self, panda_urdf: Path, tool: ToolSpec, period: float) -> None:
        self.plant = MultibodyPlant(0.0)
        parts = add_panda(self.plant, panda_urdf, tool, with_tool_geometry=False)
        self.plant.Finalize()
        self.tip_frame: Frame = parts.tip_frame
        self.context = self.plant.CreateDefaultContext()
        self.period = period
        self.params = self._diff_ik_parameters(period)

    def _diff_ik_parameters(self, period: float) -> DifferentialInverseKinematicsParameters:
        plant = self.plant
        params = DifferentialInverseKinematicsParameters(plant.num_positions(), plant.num_velocities())
        params.set_time_step(period)
        params.set_joint_position_limits((plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()))
        params.set_joint_velocity_limits((plant.GetVelocityLowerLimits(), plant.GetVelocityUpperLimits()))
        params.set_nominal_joint_position(READY_POSITIONS)  # type: ignore[arg-type]
        params.set_joint_centering_gain(0.1 * np.eye(plant.num_positions()))  # type: ignore[arg-type]
        return params

    def tip_pose(self, q: np.ndarray) -> RigidTransform:
        """X_WT at joint positions ``q``."""
        self.plant.SetPositions(self.context, q)  # type: ignore[arg-type]
        return self.tip_frame.CalcPoseInWorld(self.context)

    def solve_ik(self, X_WT: RigidTransform, seed: np.ndarray = READY_POSITIONS) -> np.ndarray | None:
        """Joint positions within limits that put T at ``X_WT`` (1e-7 m, 1e-6 rad), or None."""
        ik = InverseKinematics(self.plant)
        world = self.plant.world_frame()
        p = X_WT.translation()
        ik.AddPositionConstraint(self.tip_frame, np.zeros(3), world, p - 1e-7, p + 1e-7)  # type: ignore[call-overload, operator]
        ik.AddOrientationConstraint(self.tip_frame, RotationMatrix(), world, X_WT.rotation(), 1e-6)
        q = ik.q()
        prog = ik.get_mutable_prog()
        prog.AddQuadraticErrorCost(np.eye(len(seed)), seed, q)  # type: ignore[arg-type]
        prog.SetInitialGuess(q, seed)  # type: ignore[arg-type]
        result = Solve(prog)
        return result.GetSolution(q) if result.is_success() else None  # type: ignore[return-value]

    def dry_run(self, q0: np.ndarray, path: PosePath, settle_steps: int = 20) -> DryRun:
        """Integrate differential IK along ``path`` from ``q0`` at the controller's period."""
        return self.joint_path(q0, path, settle_steps)[1]

    def joint_path(self, q0: np.ndarray, path: PosePath, settle_steps: int = 20) -> tuple[np.ndarray, DryRun]:
        """The dry run, and the joint positions at every period of it (``q0`` first; steps + 1 x 7)."""
        q = np.array(q0, dtype=float)
        steps = int(np.ceil(path.duration / self.period)) + settle_steps
        stuck = False
        qs = [q]
        for k in range(1, steps + 1):
            X_desired = path.rigid_transform(path.t0 + k * self.period)  # what the pose source feeds the controller
            self.plant.SetPositions(self.context, q)  # type: ignore[arg-type]
            result = DoDifferentialInverseKinematics(self.plant, self.context, X_desired, self.tip_frame, self.params)  # type: ignore[no-untyped-call]
            if result.status == DifferentialInverseKinematicsStatus.kSolutionFound:
                q = q + self.period * result.joint_velocities
            else:
                stuck = True
            qs.append(q)
        reached = Pose.from_rigid_transform(self.tip_pose(q))
        return np.array(qs), DryRun(q, reached.distance_to(path.goal), reached.angle_to(path.goal), stuck)
