"""The endpoints that look: the service, task history and context, frames, skills, scene, tree.

They read the graph (in worker threads); only the behaviour tree comes from this process's own
controller, which is where it lives.
"""

from __future__ import annotations

import contextlib
import re
import time
from pathlib import Path
from typing import Annotated, Any
from urllib.parse import parse_qs, urlparse

from fastapi import APIRouter, Depends, HTTPException, Query
from fastapi import Path as PathParam
from fastapi.responses import FileResponse
from starlette.concurrency import run_in_threadpool

import instructo
from instructo.api.spec import CommandSpec
from instructo.errors import InstructoError, RobotError, ValidationError
from instructo.kg.codec import iso_time
from instructo.kg.records import TaskRecord
from instructo.server import schemas
from instructo.server.instructions import ERRORS, MAX_WAIT, table_out
from instructo.server.state import ServiceState, service

Service = Annotated[ServiceState, Depends(service)]
Seq = Annotated[
    int, PathParam(ge=1, le=2**53, description="the task's number, 1, 2, 3, ... in the order the graph got them")
]
REPLAY_OBSERVATIONS = 5000  # per entity and task: a long task's are thinned by the graph's cadence anyway
EARLIER_FRAMES = 50  # tasks looked back through for the frame before one
_FRAME_NAME = re.compile(r"task-\d{6,}\.png")
PNG: dict[int | str, dict[str, Any]] = {200: {"content": {"image/png": {}}, "description": "a PNG image"}}

router = APIRouter(prefix="/api", tags=["looking"], responses=ERRORS)


@router.get("/info", response_model=schemas.InfoOut)
async def info(state: Service) -> schemas.InfoOut:
    """Which robot, which graph, which commands: what the page and clients show first."""
    session = state.session
    return schemas.InfoOut(
        version=instructo.__version__,
        agent=session.agent,
        graph=public_location(state.parts.store.location),
        robot=type(state.parts.robot).__name__ if state.parts.robot is not None else None,
        controller=state.parts.controller is not None,
        meshcat_url=session.meshcat_url,
        commands=[_command_info(spec) for spec in session.commands.values()],
        server_time=time.time(),
        scene=scene_name(state.parts.robot),
        started=state.started,
    )


@router.get("/tasks", response_model=list[schemas.TaskOut])
async def tasks(
    state: Service,
    n: Annotated[int, Query(ge=1, le=1000, description="how many of the newest tasks")] = 50,
    include_meta: Annotated[bool, Query(description="include show/save/stop/undo instructions")] = True,
) -> list[schemas.TaskOut]:
    """The task history, oldest first (writes nothing, unlike the show_last_n_tasks instruction)."""
    records = await run_in_threadpool(state.parts.store.last_tasks, n, include_meta=include_meta)
    return [state.task_out(t) for t in records]


@router.get("/tasks/{seq}", response_model=schemas.TaskOut)
async def task(
    seq: Seq,
    state: Service,
    wait: Annotated[float, Query(ge=0, le=MAX_WAIT, description="seconds to wait for the task to end")] = 0,
) -> schemas.TaskOut:
    """One task by its number; with ``wait``, once it has ended (or when the wait is over)."""
    record = await _task(state, seq)
    if wait > 0 and not record.status.settled:
        record = await state.watcher.wait_until_done(record.element_id, wait)
    return state.task_out(record)


@router.get("/tasks/{seq}/recording", response_model=list[schemas.NodeEventOut])
async def task_recording(seq: Seq, state: Service) -> list[schemas.NodeEventOut]:
    """The task's recording: each status change of the controller's tree nodes while it ran, in order
    (what a replay of the task shows); empty for a task that never ran."""
    record = await _task(state, seq)
    events = await run_in_threadpool(state.parts.store.recordings.events, record.element_id)
    return [schemas.NodeEventOut.model_validate(e.to_dict()) for e in events]


@router.get("/tasks/{seq}/replay", response_model=schemas.ReplayOut)
async def task_replay(seq: Seq, state: Service) -> schemas.ReplayOut:
    """A task as a timeline (what the page's replay shows): its tree's status changes in order, the
    robot's and the objects' observations while it ran, and the camera frames before and after it."""
    record = await _task(state, seq)
    return await run_in_threadpool(_replay, state, record)


def _replay(state: ServiceState, record: TaskRecord) -> schemas.ReplayOut:
    store = state.parts.store
    events = store.recordings.events(record.element_id)
    start = record.started if record.started is not None else record.timestamp
    end = record.finished if record.finished is not None else time.time()
    if events:
        start, end = min(start, events[0].time), max(end, events[-1].time)
    observations: dict[str, list[schemas.ObservationOut]] = {}
    for entity in [record.agent, *(o.name for o in store.objects())]:
        history = store.observations.history(entity, since=start, limit=REPLAY_OBSERVATIONS)
        found = [o for o in history if o.timestamp <= end]
        before = store.observations.at(entity, start)  # where it was as the task began
        if before is not None and (not found or found[0].element_id != before.element_id):
            found.insert(0, before)
        observations[entity] = [schemas.observation_out(o) for o in found]
    frames = []
    earlier = _earlier_frame(state, record)
    if earlier is not None:
        url = f"/api/tasks/{earlier.seq}/frame"
        frames.append(schemas.ReplayFrameOut(time=start, url=url, label="before", seq=earlier.seq))
    if _frame_path(state, record) is not None:
        url = f"/api/tasks/{record.seq}/frame"
        frames.append(schemas.ReplayFrameOut(time=end, url=url, label="after", seq=record.seq))
    return schemas.ReplayOut(
        task=state.task_out(record),
        agent=record.agent,
        start=start,
        end=end,
        events=[schemas.NodeEventOut.model_validate(e.to_dict()) for e in events],
        observations=observations,
        frames=frames,
    )


def _earlier_frame(state: ServiceState, record: TaskRecord) -> TaskRecord | None:
    """The newest task before ``record`` with a frame on disk, of the same robot, ended before it began:
    the scene as ``record`` found it (none if the one before kept no frame)."""
    for seq in range(record.seq - 1, max(0, record.seq - 1 - EARLIER_FRAMES), -1):
        try:
            earlier = state.parts.store.task_by_seq(seq)
        except ValidationError:
            continue
        if earlier.agent == record.agent and _frame_path(state, earlier) is not None:
            return earlier
    return None


@router.get("/tasks/{seq}/context", response_model=schemas.ContextOut)
async def task_context(seq: Seq, state: Service) -> schemas.ContextOut:
    """The task with its agent, skill and objects, each with its latest observation (by graph traversal)."""
    record = await _task(state, seq)
    context = await run_in_threadpool(state.parts.store.task_context, record.element_id)
    return schemas.context_out(context, state.parts.frames_dir)


@router.get("/tasks/{seq}/frame", response_class=FileResponse, responses=PNG)
async def task_frame(seq: Seq, state: Service) -> FileResponse:
    """The camera frame saved after the task."""
    record = await _task(state, seq)
    path = _frame_path(state, record)
    if path is None and record.frame_pruned is not None:
        pruned = iso_time(record.frame_pruned)
        raise HTTPException(404, f"task #{seq}'s camera frame was pruned at {pruned} (the data folder's frame bound)")
    if path is None:
        raise HTTPException(404, f"task #{seq} has no camera frame (yet)")
    return FileResponse(path, media_type="image/png", headers={"Cache-Control": "private, max-age=86400"})


@router.get("/frame", response_class=FileResponse, responses=PNG)
async def latest_frame(state: Service) -> FileResponse:
    """The newest camera frame: the one after the last robot task that saved one."""
    recent = await run_in_threadpool(state.parts.store.last_tasks, 50, include_meta=False)
    for record in reversed(recent):
        path = _frame_path(state, record)
        if path is not None:
            return FileResponse(
                path, media_type="image/png", headers={"Cache-Control": "no-store", "X-Task-Seq": str(record.seq)}
            )
    raise HTTPException(404, "no camera frame yet: run a robot instruction first")


@router.get("/skills", response_model=schemas.TableOut)
async def skills(state: Service) -> schemas.TableOut:
    """The skill library with signatures: built-in composite skills, saved skills, meta and control instructions."""
    return table_out(await run_in_threadpool(state.session.skills))


@router.get("/state", response_model=dict[str, Any])
async def scene_state(state: Service) -> dict[str, Any]:
    """The robot and every object as plain data (m, world frame; quaternions x, y, z, w)."""
    return await run_in_threadpool(state.session.state)


@router.get("/tree", response_model=schemas.TreeOut, responses={409: {"model": schemas.ErrorOut}})
async def tree(state: Service) -> schemas.TreeOut:
    """The task controller's behaviour tree with each node's status, as text and as Graphviz dot."""
    controller = state.parts.controller
    if controller is None:
        raise RobotError("this service runs no controller (it serves a graph another process controls)")
    # The controller's lock may be held for a whole control cycle: read it in a worker thread.
    status, ascii_tree, dot, nodes = await run_in_threadpool(
        lambda: (controller.status(), controller.tree_ascii(), controller.tree_dot(), controller.tree_nodes())
    )
    running = None
    if status.running_task is not None:
        with contextlib.suppress(InstructoError):  # removed meanwhile: no skill to name
            running = await run_in_threadpool(state.parts.store.task, status.running_task)
    return schemas.TreeOut(
        ascii=ascii_tree,
        dot=dot,
        nodes=schemas.TreeNode.model_validate(nodes),
        running_task=status.running_task,
        running_signature=status.running_signature,
        step=status.step,
        steps=status.steps,
        queued=status.queued,
        ticks=status.ticks,
        alive=status.alive,
        paused=status.paused,
        breakpoints=list(status.breakpoints),
        step_names=list(status.step_names),
        skill=running.skill if running is not None else None,
    )


def scene_name(robot: object) -> str | None:
    """The name of the scene a robot runs, if it has one (the twin's scene; a ROS 2 robot's as its node says)."""
    name = getattr(getattr(robot, "scene", None), "name", None)
    return name if isinstance(name, str) and name else None


def public_location(location: str) -> str:
    """The graph's location without file-system paths: a unix socket's path says where the data lives."""
    parsed = urlparse(location)
    if parsed.scheme == "falkordb+unix":
        graph = parse_qs(parsed.query).get("graph", ["instructo"])[0]
        return f"falkordb+unix (a socket on the robot's machine), graph {graph}"
    return location


async def _task(state: ServiceState, seq: int) -> TaskRecord:
    try:
        return await run_in_threadpool(state.parts.store.task_by_seq, seq)
    except ValidationError as exc:
        raise HTTPException(404, str(exc)) from None


def _frame_path(state: ServiceState, record: TaskRecord) -> Path | None:
    name = record.result.get("frame")
    if not isinstance(name, str) or not _FRAME_NAME.fullmatch(name):
        return None  # none, or not a name the controller writes
    path = state.parts.frames_dir / name
    return path if path.is_file() else None


def _command_info(spec: CommandSpec) -> schemas.CommandInfo:
    return schemas.CommandInfo(
        name=spec.name,
        params=list(spec.param_names),
        signature=spec.shown_signature(),
        doc=spec.summary,
        kind=spec.kind.value,
        traits=sorted(t.value for t in spec.traits),
    )
