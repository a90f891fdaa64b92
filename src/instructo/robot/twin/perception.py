"""What the twin's perception reports: an object's pose, its affordance points and key point, in the world.

``perceive``: the ground truth (``TwinConfig(perception="simulator")``), for comparison and tests, and
the held brick's pose from the grasp. The affordances come from the object's Table I attributes; the
key point is the affordance farthest from the table along the vertical (``instructo.perception.key_point``,
the same rule as the camera's estimator), the point the skills grasp and move relative to.

The twin's default, a pose estimated from its camera's images, is reported by
``instructo.robot.sighting.from_camera``, as the ROS 2 perception node reports it.
"""

from __future__ import annotations

from instructo.geometry import Pose
from instructo.perception.model import key_point
from instructo.robot.interface import ObjectSpec, PerceivedObject

__all__ = ["key_point", "perceive"]


def perceive(spec: ObjectSpec, X_WO: Pose, held: bool, source: str = "simulator") -> PerceivedObject:
    """What perception reports of ``spec`` at pose ``X_WO`` (``source``: how that pose is known)."""
    affordances = tuple(X_WO.transform_point(p_O) for p_O in spec.affordances)
    return PerceivedObject(
        name=spec.name,
        pose=X_WO,
        affordances=affordances,
        key_point=key_point(affordances),
        held=held,
        source=source,
    )
