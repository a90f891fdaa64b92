"""Plain, frozen records that go in and out of the knowledge graph.

They mirror the paper's tables: an Agent (Table II), an Object (Table I), a
Tasked event (Table III), Observed events, and Skills with their trees
(Fig. 3). Units are SI, frames are the world frame unless a field says
otherwise.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from instructo.geometry import IDENTITY_QUATERNION, Quaternion, Vector3


class TaskStatus(enum.StrEnum):
    """Where a task is in its life; the last three are terminal. ``paused``: held by ``pause()``, a
    breakpoint or ``step()`` (the robot holds still) until ``resume()``, ``step()`` or ``stop()``."""

    QUEUED = "queued"
    RUNNING = "running"
    PAUSED = "paused"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    STOPPED = "stopped"

    @property
    def terminal(self) -> bool:
        return self in (TaskStatus.SUCCEEDED, TaskStatus.FAILED, TaskStatus.STOPPED)

    @property
    def settled(self) -> bool:
        """Ended, or paused: nothing changes until someone says so (what a waiting call waits for)."""
        return self.terminal or self is TaskStatus.PAUSED


#: Which status may follow which; everything else is refused by the store.
ALLOWED_TRANSITIONS: Mapping[TaskStatus, frozenset[TaskStatus]] = {
    TaskStatus.QUEUED: frozenset({TaskStatus.RUNNING, TaskStatus.FAILED, TaskStatus.STOPPED}),
    TaskStatus.RUNNING: frozenset({TaskStatus.PAUSED, TaskStatus.SUCCEEDED, TaskStatus.FAILED, TaskStatus.STOPPED}),
    TaskStatus.PAUSED: frozenset({TaskStatus.RUNNING, TaskStatus.FAILED, TaskStatus.STOPPED}),
}


class SkillKind(enum.StrEnum):
    BASE = "base"  # Cartesian, Gripper, Perception: leaves that talk to the robot
    COMPOSITE = "composite"  # built-in trees of base skills (pickup_brick, ...)
    CUSTOM = "custom"  # learned from a sequence of tasks (save_last_n_tasks)
    META = "meta"  # instructions answered by the API itself (show_last_n_tasks, save_last_n_tasks, ...)
    CONTROL = "control"  # instructions to the task controller itself (stop, undo)


@dataclass(frozen=True)
class AgentRecord:
    """A robot: the paper's Table II."""

    name: str
    joint_names: tuple[str, ...] = ()
    tip_translation: Vector3 = (0.0, 0.0, 0.0)
    tip_orientation: Quaternion = IDENTITY_QUATERNION
    element_id: int | None = None


#: The shapes an Object node may have.
OBJECT_SHAPES = ("box", "cylinder", "mesh")
#: A place is named by its object's name, this and the place's own name: "tray.slot1".
PLACE_SEPARATOR = "."


def reference_parts(reference: str) -> tuple[str, str | None]:
    """The object and the place a reference names: "tray.slot1" -> ("tray", "slot1"), "puck" -> ("puck", None).

    Object and place names never hold the separator (the scene loader refuses them)."""
    obj, separator, place = reference.partition(PLACE_SEPARATOR)
    return obj, (place if separator else None)


@dataclass(frozen=True)
class ObjectRecord:
    """An object: the paper's Table I. Points are in the object's own frame O (m).

    ``shape`` "box", "cylinder" or "mesh"; ``size`` its bounding box along O's axes (a cylinder's
    radius is ``size[0] / 2``, its height ``size[2]``: see ``dimensions``). ``color`` is a name for
    people; ``rgba`` the object's own colour (what the camera looks for; () in graphs older than
    it). A ``fixed`` object is a fixture (never moved); ``places`` are its named points."""

    name: str
    color: str
    size: Vector3
    centroid: Vector3 = (0.0, 0.0, 0.0)
    affordances: tuple[Vector3, ...] = ()
    mesh: tuple[Vector3, ...] = ()
    mass: float = 0.1
    element_id: int | None = None
    shape: str = "box"
    rgba: tuple[float, ...] = ()
    fixed: bool = False
    places: tuple[tuple[str, Vector3], ...] = ()

    @property
    def dimensions(self) -> dict[str, float]:
        """The shape's own dimensions, m: a box's x, y, z; a cylinder's radius and height; a mesh's
        bounding box."""
        x, y, z = self.size
        if self.shape == "cylinder":
            return {"radius": x / 2.0, "height": z}
        return {"x": x, "y": y, "z": z}

    def place(self, name: str) -> Vector3 | None:
        """The point in O of the place called ``name`` (unqualified: "slot1"), or None."""
        return next((point for place, point in self.places if place == name), None)

    @property
    def place_names(self) -> tuple[str, ...]:
        return tuple(place for place, _ in self.places)


@dataclass(frozen=True)
class SkillNode:
    """One node of a skill's tree (Fig. 3): a base-skill step, a condition, or a sequence.

    ``data`` holds the node's parameters (style, velocity, offsets, object roles) as plain
    JSON-able values.
    """

    kind: str  # "step" | "condition" | "sequence"
    name: str
    base_skill: str | None = None
    data: Mapping[str, Any] = field(default_factory=dict)
    children: tuple[SkillNode, ...] = ()


@dataclass(frozen=True)
class SkillRecord:
    """A skill in the library. Custom skills name the ``roles`` their objects play."""

    name: str
    kind: SkillKind
    signature: str
    description: str = ""
    params: Mapping[str, Any] = field(default_factory=dict)
    roles: tuple[str, ...] = ()
    children: tuple[SkillNode, ...] = ()
    learned_from: tuple[int, ...] = ()  # element ids of the tasks it was saved from
    element_id: int | None = None
    timestamp: float | None = None
    evaluation: Mapping[str, Any] | None = None  # the last `instructo evaluate` summary (success_rate, ...)
    model: Mapping[str, Any] | None = None  # a saved skill's learned model: {skill, params, pre, add, delete}


@dataclass(frozen=True)
class TaskRequest:
    """A new Tasked event as the instruction layer asks for it (already validated there).

    ``objects`` pairs each involved object with the role it plays, in order, e.g.
    ``(("target", "red"),)``. ``session``: the session (or service client) that sent it.
    """

    skill: str
    signature: str
    agent: str
    params: Mapping[str, Any] = field(default_factory=dict)
    objects: tuple[tuple[str, str], ...] = ()
    source: str = "python"
    status: TaskStatus = TaskStatus.QUEUED
    reason: str = ""
    session: str = ""


@dataclass(frozen=True)
class TaskRecord:
    """A Tasked event: the paper's Table III plus its life so far."""

    element_id: int
    seq: int  # 1, 2, 3, ... in the order the graph received the tasks
    skill: str
    signature: str
    agent: str
    params: Mapping[str, Any]
    objects: tuple[tuple[str, str], ...]
    status: TaskStatus
    reason: str
    timestamp: float  # UNIX epoch, s, when it was written
    time_iso: str
    source: str = "python"
    started: float | None = None
    finished: float | None = None
    result: Mapping[str, Any] = field(default_factory=dict)
    name: str = "Tasked"
    updated: float | None = None  # UNIX epoch, s, of the last write (the writer's clock)
    frame_pruned: float | None = None  # UNIX epoch, s, when a frame bound deleted its camera frame
    session: str = ""  # the session (or service client) that sent it; "" in graphs older than sessions
    undone_by: int | None = None  # the seq of the undo() that undid it

    @property
    def undone(self) -> bool:
        return self.undone_by is not None

    warnings: tuple[str, ...] = ()  # what the task did beyond its instruction (bystanders it moved)

    @property
    def duration(self) -> float | None:
        if self.started is None or self.finished is None:
            return None
        return self.finished - self.started


@dataclass(frozen=True)
class ObservationRecord:
    """An Observed event of one entity (the robot or an object) at one time."""

    entity: str
    timestamp: float  # UNIX epoch, s
    robot_time: float  # the robot's clock, s
    translation: Vector3
    orientation: Quaternion
    joint_positions: tuple[float, ...] = ()
    suction: bool | None = None
    held: bool | None = None
    held_object: str | None = None
    element_id: int | None = None
    # "robot": the robot's own reading; "camera", "simulator", "grasp": what a Perception step saw, and how
    source: str | None = None
    residual: float | None = None  # m: the camera's fit (RMS distance of its points to the box)


@dataclass(frozen=True)
class ContextObject:
    """An object a task acts on, in ``role``; at its place ``place`` when the task names one."""

    role: str
    record: ObjectRecord
    latest: ObservationRecord | None
    place: str | None = None

    @property
    def reference(self) -> str:
        """What the task names: the object ("puck") or its place ("tray.slot1")."""
        return self.record.name if self.place is None else f"{self.record.name}{PLACE_SEPARATOR}{self.place}"


@dataclass(frozen=True)
class TaskContext:
    """Everything the controller needs to set up a task, found by path traversal."""

    task: TaskRecord
    agent: AgentRecord
    agent_latest: ObservationRecord | None
    skill: SkillRecord
    objects: tuple[ContextObject, ...]


#: What part of the controller's tree a recorded node is (``NodeEvent.kind``): the main tree (Fig. 4:
#: the chooser, the Custom Skill node), a base skill's own subtree (Fig. 5's selector and sequence), a
#: base skill's pre-condition, action (its controller) or post-condition; and ``control``, the
#: controller itself (paused, resumed, a breakpoint hit).
NODE_KINDS = ("main", "skill", "pre", "action", "post", "control")


@dataclass(frozen=True)
class NodeEvent:
    """One status change of one node of the controller's tree while a task ran (or the controller's own:
    ``kind`` "control"). Changes only: a node that stays RUNNING for 200 ticks is one event.

    ``index`` orders a task's events (0, 1, 2, ...); ``time`` is epoch s and ``tick`` the controller's
    tick count when the change was seen. ``path`` is the node's names from the root, joined by "/".
    ``status`` is py_trees' (running, success, failure, invalid) or, for control events, what the
    controller did (paused, resumed). ``step`` is Algorithm 1's step (1-based; 0 before the first)
    and ``step_name`` its name. ``goal``: what the node set its goal from, plain data in metres
    (``{"from": "key_point", "object": "red", "sighting": {...}, "target": [x, y, z, qx, qy, qz, qw]}``),
    for the pre-condition and action of a base skill once its goal is set up; None otherwise."""

    index: int
    time: float
    tick: int
    path: str
    name: str
    kind: str
    status: str
    step: int = 0
    step_name: str = ""
    message: str = ""
    goal: Mapping[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data (what the HTTP route and ``recording()`` give)."""
        return {
            "index": self.index,
            "time": self.time,
            "tick": self.tick,
            "path": self.path,
            "name": self.name,
            "kind": self.kind,
            "status": self.status,
            "step": self.step,
            "step_name": self.step_name,
            "message": self.message,
            "goal": dict(self.goal) if self.goal is not None else None,
        }
