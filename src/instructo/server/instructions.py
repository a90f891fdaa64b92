"""The instruction endpoints: one POST per command (JSON arguments), and one for text instructions.

Each validates and writes its task to the graph (through the Session, in a worker thread) and
answers at once with the queued task, or waits up to ``?wait=`` s for it to end; the waiting is
the graph watcher's, so no thread and no event-loop time is spent on it. An ``Idempotency-Key``
header makes a retry safe: the same key returns the task the first attempt wrote.
"""

# No ``from __future__ import annotations`` here: the endpoints are made in a loop, and FastAPI
# reads their body types from the live annotations.

import inspect
import time
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Header, Query
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool

from instructo.api.results import Table, TaskResult
from instructo.api.session import Session
from instructo.api.text import Call, format_calls, parse
from instructo.errors import ValidationError
from instructo.kg.records import TaskStatus
from instructo.server import schemas
from instructo.server.errors import RefusedError
from instructo.server.state import ServiceState, service

MAX_WAIT = 300.0

Service = Annotated[ServiceState, Depends(service)]
Wait = Annotated[
    float,
    Query(ge=0, le=MAX_WAIT, description="seconds to wait for the task to end; 0 (default): queue it and answer"),
]
Key = Annotated[
    str | None,
    Header(
        alias="Idempotency-Key",
        min_length=1,
        max_length=200,
        description="any unique string; a retry with the same key returns the first attempt's task",
    ),
]
ERRORS: dict[int | str, dict[str, Any]] = {
    400: {"model": schemas.ErrorOut, "description": "the instruction is not allowed; the message says what is"},
    401: {"model": schemas.ErrorOut, "description": "no token, or a wrong one"},
    422: {"model": schemas.ErrorOut, "description": "the request body is not a JSON object"},
    503: {"model": schemas.ErrorOut, "description": "the graph is unavailable"},
}

#: Commands that become robot (or controller) tasks, and their argument bodies.
TASK_COMMANDS: dict[str, type[BaseModel] | None] = {
    "pickup_brick": schemas.PickupBrick,
    "drop_brick": schemas.DropBrick,
    "move_hand": schemas.MoveHand,
    "move_by_object": schemas.MoveByObject,
    "do_skill_from_library": schemas.DoSkillFromLibrary,
    "stop": None,
    "undo": None,
}

router = APIRouter(prefix="/api", tags=["instructions"])


async def submit(state: ServiceState, name: str, arguments: dict[str, Any], key: str | None) -> Any:
    """Validate and write one instruction (in a worker thread); its result, without waiting."""
    return await run_in_threadpool(state.session.submit, name, arguments, wait=False, request_id=key)


async def finished(state: ServiceState, result: TaskResult, wait: float) -> schemas.TaskOut:
    """The task's record once it ends, or as it is after ``wait`` s."""
    if wait > 0 and not TaskStatus(result.status).terminal:
        record = await state.watcher.wait_until_done(result.element_id, wait)
        return state.task_out(record)
    return await run_in_threadpool(state.task_out, result)


def result_out(result: Any) -> schemas.ResultOut:
    """A result that is not a task: a table (show_last_n_tasks, skills) or the scene (state)."""
    if isinstance(result, Table):
        return schemas.ResultOut(kind="table", table=table_out(result))
    return schemas.ResultOut(kind="state", state=result)


def table_out(table: Table) -> schemas.TableOut:
    return schemas.TableOut(columns=table.columns, rows=list(table))


def _doc(name: str) -> str:
    return inspect.getdoc(getattr(Session, name)) or ""


def _add_task_command(name: str, body_model: type[BaseModel] | None) -> None:
    if body_model is None:

        async def endpoint(state: Service, wait: Wait = 0, key: Key = None) -> schemas.TaskOut:
            return await finished(state, await submit(state, name, {}, key), wait)

    else:

        async def endpoint(  # type: ignore[misc]
            body: body_model,  # type: ignore[valid-type]
            state: Service,
            wait: Wait = 0,
            key: Key = None,
        ) -> schemas.TaskOut:
            return await finished(state, await submit(state, name, body.model_dump(), key), wait)

    router.add_api_route(
        f"/commands/{name}",
        endpoint,
        methods=["POST"],
        response_model=schemas.TaskOut,
        name=name,
        summary=name,
        description=_doc(name),
        responses=ERRORS,
    )


for _name, _body in TASK_COMMANDS.items():
    _add_task_command(_name, _body)


@router.post(
    "/commands/save_last_n_tasks",
    response_model=schemas.TaskOut,
    responses=ERRORS,
    description=_doc("save_last_n_tasks"),
)
async def save_last_n_tasks(body: schemas.SaveLastNTasks, state: Service, key: Key = None) -> schemas.TaskOut:
    return await finished(state, await submit(state, "save_last_n_tasks", body.model_dump(), key), 0)


@router.post(
    "/commands/show_last_n_tasks",
    response_model=schemas.TableOut,
    responses=ERRORS,
    description=_doc("show_last_n_tasks"),
)
async def show_last_n_tasks(body: schemas.ShowLastNTasks, state: Service, key: Key = None) -> schemas.TableOut:
    return table_out(await submit(state, "show_last_n_tasks", body.model_dump(), key))


def check_all(session: Session, calls: list[Call]) -> None:
    """Every call checked before any is queued; a refusal names the call and says nothing was queued."""
    for index, call in enumerate(calls):
        try:
            session.check(call.name, call.bound())
        except ValidationError as exc:
            if len(calls) == 1:
                raise
            raise ValidationError(
                f"instruction {index + 1} of {len(calls)}, {format_calls([call])[0]}, was refused: {exc} "
                "(nothing was queued)"
            ) from None


@router.post("/execute", response_model=schemas.ExecuteOut, responses=ERRORS)
async def execute(body: schemas.Instructions, state: Service, wait: Wait = 0, key: Key = None) -> schemas.ExecuteOut:
    """Text instructions, parsed and never executed as Python: calls of the commands with literal
    arguments, one per line or separated by ``;``. All are checked (form, objects, ranges) before
    the first is queued, and none is queued if one is refused; they are queued in order (``wait``
    applies to the last)."""
    calls = parse(body.text)
    await run_in_threadpool(check_all, state.session, calls)  # all or nothing: none is queued if one is refused
    results: list[Any] = []
    for index, call in enumerate(calls):
        try:
            request_id = f"{key}#{index}" if key else None
            results.append(await submit(state, call.name, call.bound(), request_id))
        except ValidationError as exc:
            queued = [r for r in results if isinstance(r, TaskResult)]
            if not queued:
                raise
            done = ", ".join(f"#{r.seq}" for r in queued)
            raise RefusedError(
                f"instruction {index + 1} of {len(calls)}, {format_calls([call])[0]}, was refused: {exc} "
                f"(the instructions before it were queued: {done}; stop() cancels them)",
                [(await run_in_threadpool(state.task_out, r)).model_dump(mode="json") for r in queued],
            ) from None
    deadline = time.monotonic() + wait
    out = []
    for result in results:
        if isinstance(result, TaskResult):
            task = await finished(state, result, max(0.0, deadline - time.monotonic()) if wait > 0 else 0)
            out.append(schemas.ResultOut(kind="task", task=task))
        else:
            out.append(result_out(result))
    return schemas.ExecuteOut(results=out)
