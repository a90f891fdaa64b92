"""Perception from the simulator: an object's pose, its affordance points and key point, in the world.

No vision model (the paper forgoes one too): the pose comes from the
simulator, the affordances from the object's Table I attributes. The key
point is the affordance farthest from the table along the vertical, the
point the skills grasp and move relative to.
"""

from __future__ import annotations

from instructo.geometry import Pose, Vector3
from instructo.robot.interface import ObjectSpec, PerceivedObject

__all__ = ["key_point", "perceive"]


def key_point(affordances_W: tuple[Vector3, ...]) -> Vector3:
    """The highest affordance (largest z in W); the first listed wins a tie (within 1e-9 m)."""
    if not affordances_W:
        raise ValueError("an object needs at least one affordance point")
    best = affordances_W[0]
    for point in affordances_W[1:]:
        if point[2] > best[2] + 1e-9:
            best = point
    return best


def perceive(spec: ObjectSpec, X_WO: Pose, held: bool) -> PerceivedObject:
    """What perception reports of ``spec`` at pose ``X_WO``."""
    affordances = tuple(X_WO.transform_point(p_O) for p_O in spec.affordances)
    return PerceivedObject(
        name=spec.name, pose=X_WO, affordances=affordances, key_point=key_point(affordances), held=held
    )
