"""Where a twin's world begins, and what the graph records of it when a session starts or closes.

``start_world``: ``"resume"`` puts the twin where the graph's latest observations put the world (a
held brick held); ``"fresh"`` starts from the scene file, recorded as a reset; ``"auto"`` resumes after
a crash (the last session on the graph never closed), else starts fresh. ``record_world`` writes every
entity as the robot reads it, as a reset or as the clean close that leaves nothing to resume.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping
from typing import Any

from instructo.errors import ValidationError
from instructo.geometry import Pose
from instructo.kg import GraphStore
from instructo.kg.codec import iso_time
from instructo.kg.records import ObjectRecord, ObservationRecord
from instructo.robot.interface import ObjectSpec, Robot
from instructo.skills.world import CLOSED, RESET, observation_records

log = logging.getLogger("instructo")

WORLDS = ("auto", "resume", "fresh")


def start_world(store: GraphStore, robot: Robot, world: str) -> str | None:
    """Begin ``robot``'s world as ``world`` says (see ``LocalBackend``): the time (ISO) of the
    record it resumed, or None when it starts from its scene (a reset, recorded if the graph knew
    this robot before)."""
    latest = store.observations.latest()
    last = latest.get(robot.agent.name)
    crashed = last is not None and last.source not in (CLOSED, RESET)
    if last is not None and (world == "resume" or (world == "auto" and crashed)):
        return resume_recorded_world(latest, robot)
    if last is not None or world == "fresh":
        record_world(store, robot, RESET)
    return None


def resume_recorded_world(latest: Mapping[str, ObservationRecord], twin: Any) -> str | None:
    """Put ``twin``'s world where the graph's ``latest`` observations put it; when they were taken
    (ISO time), or None if they hold no record of this robot (the scene file's world)."""
    if not callable(getattr(twin, "resume", None)):
        raise ValidationError(
            f"{type(twin).__name__} cannot be put where a record says (world='resume'): only a twin can; "
            "a real robot's world is where it is"
        )
    robot = latest.get(twin.agent.name)
    if robot is None:
        return None
    names = {spec.name for spec in twin.objects()}
    objects = {name: Pose(r.translation, r.orientation) for name, r in latest.items() if name in names}
    held = robot.held_object if robot.suction and robot.held_object in names else None
    twin.resume(objects, robot.joint_positions or None, held)
    when = iso_time(max(r.timestamp for r in latest.values()))
    log.info("resumed the world the graph recorded at %s%s", when, f" (holding {held})" if held else "")
    return when


def record_world(store: GraphStore, robot: Robot, source: str) -> None:
    """Every entity as the robot reads it now, in the graph with ``source``: RESET (the world
    starts afresh from its scene) or CLOSED (the session ended cleanly, nothing to resume)."""
    reading = robot.observe()
    store.observations.write(
        [dataclasses.replace(r, source=source) for r in observation_records(robot.agent.name, reading)]
    )


def object_record(spec: ObjectSpec) -> ObjectRecord:
    """The graph's Object node for an object the robot knows."""
    return ObjectRecord(
        name=spec.name,
        color=spec.color,
        size=spec.size,
        centroid=spec.centroid,
        affordances=spec.affordances,
        mesh=spec.mesh,
        mass=spec.mass,
        shape=spec.shape,
        rgba=spec.rgba,
        fixed=spec.fixed,
        places=spec.places,
    )
