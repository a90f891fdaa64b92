"""The relation a skill produced when it was taught, read from the graph, and checked in a new scene.

A skill saved from tasks (``learned_from``) acted on its role objects. The graph's observations
just before the first of those tasks and just after the last one say which roles moved and where
they ended relative to the ones that did not: for AlignBrick, ``yellow`` moved and ended 10 cm
to the right (-y) of ``red``. In an evaluated scene the objects filling those roles must end in
the same relation: each moved object's centroid within ``position_tolerance`` of its reference's
centroid plus the taught offset (world axes, as the skill's translations are), and its up axis,
seen from its reference, within ``angle_tolerance`` of the taught one (the skills keep the tip's
yaw, so a brick turned in the scene stays turned; the turn is reported, not judged).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from instructo.errors import ValidationError
from instructo.geometry import Pose, Vector3
from instructo.kg.store import GraphStore
from instructo.kg.teaching import observed_at, teaching_window

__all__ = ["MOVED_THRESHOLD", "RelationCheck", "RoleOffset", "TaughtRelation", "taught_relation"]

MOVED_THRESHOLD = 0.005  # m: a role object that moved more than this while being taught is a moved role


@dataclass(frozen=True)
class RoleOffset:
    """A moved role's pose relative to its reference role, as taught."""

    moved: str  # role names (the objects the skill was taught on)
    reference: str
    offset: tuple[float, float, float]  # m, world axes: centroid(moved) - centroid(reference)
    up: tuple[float, float, float]  # the moved object's z axis in the reference's frame (unit)
    yaw: float  # rad: the moved object's yaw minus the reference's

    def as_dict(self) -> dict[str, Any]:
        return {
            "moved": self.moved,
            "reference": self.reference,
            "offset_cm": [round(v * 100, 3) for v in self.offset],
            "yaw_deg": round(math.degrees(self.yaw), 3),
        }


@dataclass(frozen=True)
class RelationCheck:
    """One moved object against its taught relation, in an evaluated scene."""

    moved: str  # objects in the evaluated scene
    reference: str
    position_error: float  # m
    angle_error: float  # rad
    yaw_change: float  # rad: relative yaw now minus taught (informative)
    ok: bool


@dataclass(frozen=True)
class TaughtRelation:
    """What the skill did when taught: the offsets of its moved roles, and the tolerances to judge by."""

    skill: str
    offsets: tuple[RoleOffset, ...]
    position_tolerance: float = 0.01  # m
    angle_tolerance: float = math.radians(5.0)  # rad

    def as_dict(self) -> dict[str, Any]:
        return {
            "skill": self.skill,
            "offsets": [o.as_dict() for o in self.offsets],
            "position_tolerance_cm": self.position_tolerance * 100,
            "angle_tolerance_deg": round(math.degrees(self.angle_tolerance), 3),
        }

    def check(
        self, fill: Mapping[str, str], poses: Mapping[str, Pose], places: Mapping[str, Vector3] | None = None
    ) -> list[RelationCheck]:
        """Judge the final ``poses`` (object -> X_WO) of a scene whose roles ``fill`` maps to objects
        (or places: ``places`` has each place's point in its object's frame, "tray.slot2" -> p_O)."""
        checks = []
        for offset in self.offsets:
            moved, reference = fill.get(offset.moved, offset.moved), fill.get(offset.reference, offset.reference)
            X_WM, X_WR = _pose_of(moved, poses, places or {}), _pose_of(reference, poses, places or {})
            now = _relation(X_WM, X_WR)
            position_error = float(np.linalg.norm(np.subtract(now[0], offset.offset)))
            cosine = float(np.clip(np.dot(now[1], offset.up), -1.0, 1.0))
            angle_error = math.acos(cosine)
            yaw_change = _wrap(now[2] - offset.yaw)
            ok = position_error <= self.position_tolerance and angle_error <= self.angle_tolerance
            checks.append(RelationCheck(moved, reference, position_error, angle_error, yaw_change, ok))
        return checks


def taught_relation(store: GraphStore, skill_name: str) -> TaughtRelation:
    """The relation ``skill_name`` produced when taught, from the graph's observations around its tasks."""
    skill = store.skill(skill_name)
    if skill is None:
        raise ValidationError(f"no skill {skill_name!r} in the graph at {store.location}")
    if not skill.learned_from or not skill.roles:
        raise ValidationError(
            f"{skill_name} was not taught from tasks on objects (no learned_from or roles); "
            "only a skill saved with save_last_n_tasks can be evaluated"
        )
    before_at, after_at = teaching_window(store, skill)
    places = {f"{o.name}.{place}": point for o in store.objects() for place, point in o.places}
    before = {role: _observed(store, role, before_at, "before", places) for role in skill.roles}
    after = {role: _observed(store, role, after_at, "after", places) for role in skill.roles}
    moved = [r for r in skill.roles if after[r].distance_to(before[r]) > MOVED_THRESHOLD]
    still = [r for r in skill.roles if r not in moved]
    if not moved or not still:
        raise ValidationError(
            f"{skill_name}'s teaching moved {moved or 'none'} of its roles {list(skill.roles)}: "
            "a relation needs one moved role and one that stayed"
        )
    offsets = []
    for role in moved:  # each moved role relative to the nearest role that stayed
        reference = min(still, key=lambda r: after[role].distance_to(after[r]))
        offset, up, yaw = _relation(after[role], after[reference])
        offsets.append(RoleOffset(role, reference, offset, up, yaw))
    return TaughtRelation(skill_name, tuple(offsets))


def _pose_of(name: str, poses: Mapping[str, Pose], places: Mapping[str, Vector3]) -> Pose:
    """An object's pose, or a place's: where its object's pose puts the place point, turned as the object."""
    if name in poses or name not in places:
        return poses[name]
    owner = poses[name.split(".", 1)[0]]
    return Pose(owner.transform_point(places[name]), owner.orientation)


def _observed(
    store: GraphStore, entity: str, at: float, when: str, places: Mapping[str, Vector3] | None = None
) -> Pose:
    """The entity's pose at ``at``: its newest observation then, else (nothing was observed before the
    robot first moved) its first one, which a resting object had all along. A place (``places``:
    "tray.slot1" -> its point in its object's frame) is where its object's pose puts it."""
    if places and entity in places:
        owner = entity.split(".", 1)[0]
        return _pose_of(entity, {owner: _observed(store, owner, at, when)}, places)
    record = observed_at(store, entity, at, when)
    x, y, z = record.translation
    qx, qy, qz, qw = record.orientation
    return Pose((x, y, z), (qx, qy, qz, qw))


def _relation(X_WM: Pose, X_WR: Pose) -> tuple[tuple[float, float, float], tuple[float, float, float], float]:
    """(centroid offset in W, M's z axis in R's frame, yaw of M minus yaw of R)."""
    R_WM = X_WM.to_rigid_transform().rotation().matrix()
    R_WR = X_WR.to_rigid_transform().rotation().matrix()
    offset = _triple(np.subtract(X_WM.translation, X_WR.translation))
    up = _triple(R_WR.T @ R_WM[:, 2])
    yaw = _wrap(_yaw(R_WM) - _yaw(R_WR))
    return offset, up, yaw


def _yaw(R: Any) -> float:
    return math.atan2(float(R[1, 0]), float(R[0, 0]))


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _triple(values: Sequence[float] | Any) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return (x, y, z)
