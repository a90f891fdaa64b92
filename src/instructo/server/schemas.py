"""The service's JSON: the bodies of text and English requests, and the replies.

The commands' request bodies are not here: their exact schemas come from the command table
(``CommandSpec.body_schema``), and instructo validates the values itself, so a wrong one gets
the message a local Session gives, naming what is allowed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, WithJsonSchema

from instructo.api.results import task_outcome, task_value
from instructo.kg.records import ObservationRecord, TaskContext, TaskRecord

Text = Annotated[Any, WithJsonSchema({"type": "string"})]


class _Arguments(BaseModel):
    # Unknown names pass through, so instructo's own message names the command's arguments.
    model_config = ConfigDict(extra="allow")


class Instructions(_Arguments):
    text: Text = Field(
        description="calls of the commands with literal arguments, one per line or separated by ';' "
        "(parsed, never executed as Python)",
        examples=["pickup_brick('red', offset=3)"],
    )


class Sentence(_Arguments):
    text: Text = Field(description="plain English, e.g. 'pick up the red brick'", examples=["pick up the red brick"])


#: [role, object]: a list, not a tuple, so that the document is valid OpenAPI 3.1 (no positional items).
Pair = Annotated[list[str], Field(min_length=2, max_length=2)]


class TranslationOut(BaseModel):
    """What a sentence means as instruction calls (checked), or why it means none."""

    text: str
    calls: list[str] = Field(description="API calls in order; empty when the translator abstained")
    reason: str = Field(description="why there is no call (or what was assumed)")
    why: str | None = Field(description="the kind of abstention, when there is no call")
    candidates: list[str] = Field(description="what may have been meant, each one or more calls")
    translator: str
    confidence: float


Status = Literal["queued", "running", "paused", "succeeded", "failed", "stopped"]


class TaskOut(BaseModel):
    """A Tasked event as the service shows it."""

    seq: int
    element_id: int
    signature: str
    skill: str
    status: Status
    reason: str
    duration: float | None = Field(description="s, wall clock, from start to finish")
    timestamp: float = Field(description="when the graph received it, UNIX epoch s")
    started: float | None
    finished: float | None
    updated: float | None = Field(description="the last change, UNIX epoch s: a stream cursor")
    source: str
    session: str = Field(description="the session (or service client) that sent it")
    undone_by: int | None = Field(description="the seq of the undo() that undid it, if one did")
    objects: list[Pair] = Field(description="[role, object] pairs")
    frame_url: str | None = Field(description="the camera frame after the task, if one was saved")
    steps: list[dict[str, Any]]
    details: dict[str, Any]
    value: Any = Field(
        None, description="plain data the instruction gives (locate: the object's pose, key point and affordances, m)"
    )
    warnings: list[str] = Field(
        default_factory=list, description="what the task did beyond its instruction: bystanders it moved"
    )


class TableOut(BaseModel):
    columns: list[str]
    rows: list[dict[str, Any]]
    title: str = ""


class ResultOut(BaseModel):
    """One instruction's result: a task, a table (show_last_n_tasks, skills) or the scene (state)."""

    kind: Literal["task", "table", "state"]
    task: TaskOut | None = None
    table: TableOut | None = None
    state: dict[str, Any] | None = None


class ExecuteOut(BaseModel):
    results: list[ResultOut]


class ErrorOut(BaseModel):
    error: str = Field(description="the kind of error, e.g. ValidationError")
    message: str = Field(description="what went wrong, in words")
    queued: list[TaskOut] = Field(default_factory=list, description="tasks queued before a refused instruction")


class CommandInfo(BaseModel):
    """A command as the page lists it; ``traits`` say what is special about it (``api.spec.Trait``)."""

    name: str
    params: list[str]
    signature: str
    doc: str
    kind: Literal["task", "meta", "query"]
    traits: list[str]


class InfoOut(BaseModel):
    version: str
    agent: str
    graph: str
    robot: str | None = Field(description="the robot's kind, or None if a controller elsewhere runs the tasks")
    controller: bool
    meshcat_url: str | None
    commands: list[CommandInfo]
    server_time: float
    scene: str | None = Field(None, description="the scene the robot here runs (the twin's scene name), if it says")
    started: float | None = Field(
        None, description="epoch s when this service started: tasks before are an earlier run's"
    )


class ObservationOut(BaseModel):
    entity: str
    timestamp: float
    robot_time: float
    translation: list[float] = Field(description="m, world frame")
    orientation: list[float] = Field(description="quaternion x, y, z, w")
    suction: bool | None = None
    held: bool | None = None
    held_object: str | None = None
    source: str | None = Field(None, description="'perception': what a Perception step saw; else the robot's reading")


class ContextObjectOut(BaseModel):
    role: str
    name: str
    color: str
    size: list[float]
    latest: ObservationOut | None


class ContextOut(BaseModel):
    task: TaskOut
    agent: str
    agent_latest: ObservationOut | None
    skill: dict[str, Any]
    objects: list[ContextObjectOut]


class TreeNode(BaseModel):
    name: str
    kind: str = Field(description="selector, sequence, parallel, decorator or behaviour")
    status: str = Field(description="SUCCESS, FAILURE, RUNNING or INVALID (not ticked since the last reset)")
    message: str
    children: list[TreeNode]


class TreeOut(BaseModel):
    ascii: str
    dot: str
    nodes: TreeNode
    running_task: int | None = Field(description="element id of the running task")
    running_signature: str | None
    step: int
    steps: int
    queued: int
    ticks: int
    alive: bool
    paused: str | None = Field(None, description="why the running task is paused; null while it runs")
    breakpoints: list[str] = Field(default_factory=list, description="break_before's breakpoints, in words")
    step_names: list[str] = Field(default_factory=list, description="the running task's steps, in order")
    skill: str | None = Field(None, description="the running task's skill (what break_before names)")


class NodeEventOut(BaseModel):
    """One status change of one node of the controller's tree while a task ran (``kg.records.NodeEvent``)."""

    index: int = Field(description="0, 1, 2, ... in the order they happened")
    time: float = Field(description="epoch seconds")
    tick: int = Field(description="the controller's tick count")
    path: str = Field(description="the node's names from the root, joined by '/'")
    name: str
    kind: Literal["main", "skill", "pre", "action", "post", "control"]
    status: str = Field(description="running, success, failure, invalid; paused, resumed, ended for control")
    step: int = Field(description="Algorithm 1's step, 1-based (0: before the first)")
    step_name: str
    message: str
    goal: dict[str, Any] | None = Field(description="what the node set its goal from (metres, world frame)")


# --- from records ------------------------------------------------------------------------------


def task_out(task: TaskRecord, frames_dir: Path | None) -> TaskOut:
    frame, steps, details = task_outcome(task, frames_dir)
    return TaskOut(
        seq=task.seq,
        element_id=task.element_id,
        signature=task.signature,
        skill=task.skill,
        status=task.status.value,
        reason=task.reason,
        duration=task.duration,
        timestamp=task.timestamp,
        started=task.started,
        finished=task.finished,
        updated=task.updated,
        source=task.source,
        session=task.session,
        undone_by=task.undone_by,
        objects=[[role, name] for role, name in task.objects],
        frame_url=f"/api/tasks/{task.seq}/frame" if frame is not None else None,
        steps=[dict(s) for s in steps],
        details=details,
        value=task_value(task),
        warnings=list(task.warnings),
    )


def observation_out(observation: ObservationRecord) -> ObservationOut:
    return ObservationOut(
        entity=observation.entity,
        timestamp=observation.timestamp,
        robot_time=observation.robot_time,
        translation=list(observation.translation),
        orientation=list(observation.orientation),
        suction=observation.suction,
        held=observation.held,
        held_object=observation.held_object,
        source=observation.source,
    )


def context_out(context: TaskContext, frames_dir: Path | None) -> ContextOut:
    skill = context.skill
    return ContextOut(
        task=task_out(context.task, frames_dir),
        agent=context.agent.name,
        agent_latest=observation_out(context.agent_latest) if context.agent_latest else None,
        skill={
            "name": skill.name,
            "kind": skill.kind.value,
            "signature": skill.signature,
            "description": skill.description,
        },
        objects=[
            ContextObjectOut(
                role=o.role,
                name=o.record.name,
                color=o.record.color,
                size=list(o.record.size),
                latest=observation_out(o.latest) if o.latest else None,
            )
            for o in context.objects
        ],
    )


class ReplayFrameOut(BaseModel):
    time: float = Field(description="epoch s the picture shows")
    url: str
    label: str = Field(
        description="'before': the scene as the task began (the frame after the robot task before it); 'after'"
    )
    seq: int = Field(description="the task the frame was saved after")


class ReplayOut(BaseModel):
    """What a replay of one task shows: its recording, the robot's and objects' observations while it
    ran, and the camera frames kept around it, on one clock (epoch s)."""

    task: TaskOut
    agent: str = Field(description="the robot that ran it: its observations are the tip's path")
    start: float = Field(description="epoch s the timeline begins (the task started)")
    end: float = Field(description="epoch s it ends (the task finished, or now)")
    events: list[NodeEventOut]
    observations: dict[str, list[ObservationOut]] = Field(
        description="entity -> its observations from just before start to end, oldest first "
        "(the robot's tip path, the objects' poses)"
    )
    frames: list[ReplayFrameOut]
