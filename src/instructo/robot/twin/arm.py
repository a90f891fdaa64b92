"""The Panda's arm for the path check before acting: its links' convex pieces, and where they go.

    AgentSpec.arm = PandaArm(urdf, tool, period)
    link_path(q, tip poses, speeds) ──► the dry run (differential IK along the minimum-jerk legs,
                                        as the controller follows them) ──► each link's pose X_WL
                                        at every step, with the tip's travel so far

The dry run is the one a Cartesian goal gets before it starts (``ArmKinematics.dry_run``), with
its own plant and context (the check runs on the controller's thread, not the twin's) and at
``SWEEP_PERIOD`` instead of the 10 ms control period: the same path to within millimetres at a
fifth of the cost (``tests/robot/twin/test_arm.py`` measures the difference). The hulls are the
converted model's own collision pieces (``panda_model.link_hull``), in each link's frame.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np

from instructo.geometry import Pose
from instructo.robot.interface import ArmLink, ArmPath
from instructo.robot.twin.kinematics import ArmKinematics
from instructo.robot.twin.panda_model import ARM_LINK_LABELS, ARM_LINKS, link_hull
from instructo.robot.twin.scene import ToolSpec
from instructo.robot.twin.trajectory import MinimumJerkPath, MinimumJerkPose, PosePath, move_duration

__all__ = ["SWEEP_PERIOD", "PandaArm"]

SWEEP_PERIOD = 0.05  # s: the check's dry-run step (the controller's is 10 ms)


class PandaArm:
    """``ArmModel`` for the twin's Panda (and a real Panda: the same links and controller)."""

    def __init__(self, panda_urdf: Path, tool: ToolSpec, period: float = SWEEP_PERIOD) -> None:
        self.kinematics = ArmKinematics(panda_urdf, tool, period)
        plant = self.kinematics.plant
        self._bodies = [plant.GetBodyByName(name) for name in ARM_LINKS]
        self._links = tuple(
            ArmLink(name, f"{ARM_LINK_LABELS[name]} ({name})", tuple(map(tuple, link_hull(panda_urdf, name))))
            for name in ARM_LINKS
        )
        self._lock = threading.Lock()  # one plant context: one caller at a time

    @property
    def links(self) -> tuple[ArmLink, ...]:
        return self._links

    def link_path(
        self, joint_positions: tuple[float, ...], poses: tuple[Pose, ...], speed: float, angular_speed: float
    ) -> ArmPath:
        path: PosePath
        if len(poses) == 2:
            path = MinimumJerkPose(poses[0], poses[1], 0.0, move_duration(poses[0], poses[1], speed, angular_speed))
        else:
            path = MinimumJerkPath.through(poses, 0.0, speed, angular_speed)
        kinematics = self.kinematics
        plant, context = kinematics.plant, kinematics.context
        with self._lock:
            qs, _ = kinematics.joint_path(np.array(joint_positions, dtype=float), path, settle_steps=0)
            X_WL = np.empty((len(qs), len(self._bodies), 4, 4))
            tips = np.empty((len(qs), 3))
            for k, q in enumerate(qs):
                plant.SetPositions(context, q)
                for i, body in enumerate(self._bodies):
                    X_WL[k, i] = body.EvalPoseInWorld(context).GetAsMatrix4()
                tips[k] = kinematics.tip_frame.CalcPoseInWorld(context).translation()
        along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tips, axis=0), axis=1))])
        return ArmPath(tuple(float(a) for a in along), X_WL)
