"""What camera perception reports of an estimate, as the robot interface says it: one place for the
twin's camera and the ROS 2 perception node, so both report a sighting alike."""

from __future__ import annotations

from instructo.perception.locate import Estimate
from instructo.robot.interface import PerceivedObject

__all__ = ["from_camera"]


def from_camera(estimate: Estimate) -> PerceivedObject:
    """What perception reports of the camera's ``estimate`` (never the held object's: that comes from the grasp)."""
    return PerceivedObject(
        name=estimate.name,
        pose=estimate.pose,
        affordances=estimate.affordances,
        key_point=estimate.key_point,
        held=False,
        source="camera",
        residual=estimate.residual,
    )
