"""From step data to robot goals: where the tip should go, computed at run time from perception.

Object-centric targets are recomputed from the object's perceived key point
every time a step runs, never stored as the absolute poses of the day a skill
was recorded. A place ("tray.slot1") is located as its object, and its target
is the place's point carried to where the object is (``at_place``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from instructo.errors import SkillError
from instructo.geometry import Pose
from instructo.kg.records import ObjectRecord, reference_parts
from instructo.robot.interface import CartesianGoal, GripperGoal, PerceivedObject, PerceptionGoal

DEFAULT_SPEED = 0.10  # m/s
OBLIQUE_TILT = math.radians(30.0)
VERTICAL_ONLY = 0.01  # m: a move this close to straight down or up sweeps nothing sideways; no need to clear


def perception_goal(
    data: Mapping[str, Any], roles: Mapping[str, str], last_seen: Mapping[str, Pose] | None = None
) -> PerceptionGoal:
    """Locate the object playing the step's role (a place's object, for a place: "tray" for "tray.slot1");
    ``last_seen``: where the world model last had each object (the camera tells objects of one colour
    and shape apart by it)."""
    seen = tuple(sorted((last_seen or {}).items()))
    return PerceptionGoal(object_name=reference_parts(object_for_role(data["object"], roles))[0], last_seen=seen)


def at_place(seen: PerceivedObject, model: ObjectRecord | None, place: str) -> PerceivedObject:
    """``seen`` with its key point moved to its place ``place``: the object's pose X_WO composed with
    the place's point p_O (from its Object node ``model``), in W. Raises SkillError naming the places."""
    p_O = model.place(place) if model is not None else None
    if p_O is None:
        known = ", ".join(model.place_names) if model is not None and model.places else "none known"
        raise SkillError(f"unknown place {seen.name}.{place}; {seen.name}'s places: {known}")
    return dataclasses.replace(seen, key_point=seen.pose.transform_point(p_O))


def gripper_goal(data: Mapping[str, Any]) -> GripperGoal:
    return GripperGoal(
        suction=bool(data["suction"]),
        wait_for_grasp=bool(data.get("wait_for_grasp", False)),
        timeout=float(data.get("timeout", 2.0)),
    )


def cartesian_goal(
    data: Mapping[str, Any],
    *,
    tip: Pose,
    perceived: Mapping[str, PerceivedObject],
    speed: float = DEFAULT_SPEED,
) -> CartesianGoal:
    """The goal for a Cartesian step, given the tip pose X_WT now and what perception found."""
    return CartesianGoal(
        target=target_pose(data["target"], tip=tip, perceived=perceived),
        speed=float(data.get("speed", speed)),
        stop_on_grasp=bool(data.get("stop_on_grasp", False)),
    )


def target_pose(target: Mapping[str, Any], *, tip: Pose, perceived: Mapping[str, PerceivedObject]) -> Pose:
    X_WT = tip.to_rigid_transform()
    frame = target["frame"]
    if frame == "world":
        return Pose(tuple(target["translation"]), tuple(target.get("orientation", (0, 0, 0, 1))))
    rpy = np.asarray(target.get("rotation", (0, 0, 0)), dtype=float)
    rotation = RotationMatrix(RollPitchYaw(rpy))  # type: ignore[arg-type]  # pydrake's stubs: ndarray[float64[3, 1]]
    if frame == "tip":
        p_WT = X_WT.translation() + np.asarray(target.get("translation", (0, 0, 0)), dtype=float)
        return _pose(rotation @ X_WT.rotation(), p_WT)
    if frame == "clear":
        return clear_pose(target, tip=tip, perceived=perceived)
    if frame == "object":
        role = target["object"]
        if role not in perceived:
            raise SkillError(f"no perception of {role!r} before this move; perceive it first")
        seen = perceived[role]
        p_WT = np.asarray(seen.key_point) + np.asarray(target.get("offset", (0, 0, 0)), dtype=float)
        style = target.get("style", "keep")
        R_WT = X_WT.rotation() if style == "keep" else normal_orientation(seen.pose, X_WT.rotation())
        if style == "oblique":
            R_WT = R_WT @ RotationMatrix.MakeXRotation(OBLIQUE_TILT)
        return _pose(rotation @ R_WT, p_WT)
    raise SkillError(f"unknown target frame {frame!r}")


def clear_pose(target: Mapping[str, Any], *, tip: Pose, perceived: Mapping[str, PerceivedObject]) -> Pose:
    """Straight up from the tip, by up to ``clearance``, while it is lower than ``clearance`` above the
    object target it is about to move to (key point + offset): a straight move at the height of a
    brick's top from one brick to another would sweep the cup across them. No move when the target
    is (nearly) straight above or below the tip, or with ``travel='direct'`` (the straight line)."""
    role = target["object"]
    if role not in perceived:
        raise SkillError(f"no perception of {role!r} before this move; perceive it first")
    x, y, z = tip.translation
    if target.get("travel") == "direct":  # the paper's straight line, as taught: no rise first
        return tip
    goal = np.asarray(perceived[role].key_point) + np.asarray(target.get("offset", (0, 0, 0)), dtype=float)
    if math.hypot(goal[0] - x, goal[1] - y) < VERTICAL_ONLY:
        return tip
    clearance = float(target.get("clearance", 0.0))
    # up by at most ``clearance``: off the brick it stands on, without lifting the path over obstacles
    # on the way by chance (whether to go over them is the path check's decision: travel='clear')
    return Pose((x, y, max(z, min(float(goal[2]) + clearance, z + clearance))), tip.orientation)


def normal_orientation(X_WO: Pose, R_WT_now: RotationMatrix) -> RotationMatrix:
    """Tip orientation with the suction normal to the object's upward face, yaw nearest the tip's now.

    The tip frame's identity points the suction straight down, so the tip's z axis must equal
    the face's outward normal; its x axis is the object axis in that face closest to the tip's
    current x axis (a box face has four such choices; the nearest saves wrist motion).
    """
    R_WO = X_WO.to_rigid_transform().rotation().matrix()
    axes = [sign * R_WO[:, i] for i in range(3) for sign in (1.0, -1.0)]
    z = max(axes, key=lambda a: a[2])
    x_now = R_WT_now.matrix()[:, 0]
    in_face = [a for a in axes if abs(float(np.dot(a, z))) < 0.5]
    x = max(in_face, key=lambda a: float(np.dot(a, x_now)))
    y = np.cross(z, x)
    return RotationMatrix(np.column_stack([x, y, z]))


def object_for_role(role: str, roles: Mapping[str, str]) -> str:
    if role not in roles:
        raise SkillError(f"this step needs an object for role {role!r}; the task gives {dict(roles)}")
    return roles[role]


def _pose(R_WT: RotationMatrix, p_WT: np.ndarray) -> Pose:
    q = R_WT.ToQuaternion()
    x, y, z = (float(v) for v in p_WT)
    return Pose((x, y, z), (q.x(), q.y(), q.z(), q.w()))
