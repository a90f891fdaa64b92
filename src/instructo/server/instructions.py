"""The instruction endpoints: one POST per command (JSON arguments), and one for text instructions.

Each validates and writes its task to the graph (through the Session, in a worker thread) and
answers at once with the queued task, or waits up to ``?wait=`` s for it to end; the waiting is
the graph watcher's, so no thread and no event-loop time is spent on it. An ``Idempotency-Key``
header makes a retry safe: the same key returns the task the first attempt wrote.
"""

# No ``from __future__ import annotations`` here: the endpoints are made in a loop, and FastAPI
# reads their body types from the live annotations.

import json
import time
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Header, HTTPException, Query, Request
from fastapi.routing import APIRoute
from starlette.concurrency import run_in_threadpool

from instructo.api.results import Table, TaskResult
from instructo.api.session import Session
from instructo.api.spec import CommandSpec, CommandTable, Trait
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
Caller = Annotated[
    str | None,
    Header(
        alias="X-Instructo-Session",
        min_length=1,
        max_length=64,
        pattern=r"^[A-Za-z0-9_.:-]+$",
        description="the client's session id (instructo.connect sends one); its tasks carry it, and "
        "show_last_n_tasks and save_last_n_tasks read its own tasks. Without it: the service's own",
    ),
]
ERRORS: dict[int | str, dict[str, Any]] = {
    400: {"model": schemas.ErrorOut, "description": "the instruction is not allowed; the message says what is"},
    401: {"model": schemas.ErrorOut, "description": "no token, or a wrong one"},
    403: {"model": schemas.ErrorOut, "description": "a request from another site's page (a foreign Origin)"},
    404: {"model": schemas.ErrorOut, "description": "no such task, frame or path"},
    409: {"model": schemas.ErrorOut, "description": "the robot could not do it now, or a reused idempotency key"},
    411: {"model": schemas.ErrorOut, "description": "a body without its length"},
    413: {"model": schemas.ErrorOut, "description": "the body is too large"},
    421: {"model": schemas.ErrorOut, "description": "a Host this service does not answer to (see --allow-host)"},
    429: {"model": schemas.ErrorOut, "description": "too many requests without the token from this address"},
    422: {"model": schemas.ErrorOut, "description": "the request body is not a JSON object"},
    503: {"model": schemas.ErrorOut, "description": "the graph is unavailable"},
}

router = APIRouter(prefix="/api", tags=["instructions"])


async def submit(
    state: ServiceState, name: str, arguments: dict[str, Any], key: str | None, caller: str | None = None
) -> Any:
    """Validate and write one instruction (in a worker thread) for session ``caller`` (None: the
    service's own); its result, without waiting."""
    return await run_in_threadpool(state.session.submit, name, arguments, wait=False, request_id=key, session_id=caller)


async def finished(state: ServiceState, result: TaskResult, wait: float) -> schemas.TaskOut:
    """The task's record once it ends, or as it is after ``wait`` s."""
    if wait > 0 and not TaskStatus(result.status).settled:
        record = await state.watcher.wait_until_done(result.element_id, wait)
        return state.task_out(record)
    return await run_in_threadpool(state.task_out, result)


def result_out(result: Any) -> schemas.ResultOut:
    """A result that is not a task: a table (show_last_n_tasks, skills) or the scene (state)."""
    if isinstance(result, Table):
        return schemas.ResultOut(kind="table", table=table_out(result))
    return schemas.ResultOut(kind="state", state=result)


def table_out(table: Table) -> schemas.TableOut:
    return schemas.TableOut(columns=table.columns, rows=list(table), title=table.title)


async def arguments_of(request: Request, spec: CommandSpec) -> dict[str, Any]:
    """The request body: a JSON object of the command's arguments by name (instructo validates them)."""
    raw = await request.body()
    if not raw.strip() and not any(p.required for p in spec.params):
        return {}  # stop(), undo(), ... and commands whose arguments all have defaults: no body needed
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind != "application/json":
        raise HTTPException(422, f"send {spec.name}'s arguments as a JSON object (Content-Type: application/json)")
    try:
        body = json.loads(raw)
    except (ValueError, RecursionError):
        raise HTTPException(422, f"the request body is not JSON; send {spec.name}'s arguments as an object") from None
    if not isinstance(body, dict):
        raise HTTPException(
            422,
            f"the request body must be a JSON object of {spec.name}'s arguments by name "
            f"({', '.join(spec.param_names) or 'none'}), got {type(body).__name__}",
        )
    return body


def command_route(spec: CommandSpec) -> APIRoute:
    """``POST /api/commands/<name>``: its body schema, its answer and its help come from the spec."""
    response_model: Any = {"task": schemas.TaskOut, "table": schemas.TableOut, "state": dict[str, Any]}[spec.returns]

    async def endpoint(request: Request, state: Service, wait: Wait = 0, key: Key = None, caller: Caller = None) -> Any:
        result = await submit(state, spec.name, await arguments_of(request, spec), key, caller)
        if isinstance(result, TaskResult):
            return await finished(state, result, wait if spec.waits else 0)
        return table_out(result) if isinstance(result, Table) else result

    body = {
        "required": any(p.required for p in spec.params),
        "content": {"application/json": {"schema": spec.body_schema()}},
    }
    return APIRoute(
        f"/api/commands/{spec.name}",
        endpoint,
        methods=["POST"],
        response_model=response_model,
        name=spec.name,
        summary=spec.usage(),
        description=spec.doc,
        responses=ERRORS,
        tags=["instructions"],
        openapi_extra={"requestBody": body},
    )


def command_routes(commands: CommandTable) -> list[APIRoute]:
    """A route for every command of the session's table."""
    return [command_route(spec) for spec in commands.values()]


def check_all(session: Session, calls: list[Call]) -> None:
    """Every call checked before any is queued; a refusal names the call and says nothing was queued.

    A skill the text saves first may be run later in it: that run is checked when it is queued."""
    saved: set[str] = set()
    for index, call in enumerate(calls):
        bound = call.bound()
        if call.command.has(Trait.DEFINES_SKILL):
            saved.add(str(bound.get("name")))
        if call.command.has(Trait.RUNS_SKILL) and bound.get("name") in saved:
            continue
        try:
            session.check(call.name, bound)
        except ValidationError as exc:
            if len(calls) == 1:
                raise
            raise ValidationError(
                f"instruction {index + 1} of {len(calls)}, {format_calls([call])[0]}, was refused: {exc} "
                "(nothing was queued)"
            ) from None


@router.post("/execute", response_model=schemas.ExecuteOut, responses=ERRORS)
async def execute(
    body: schemas.Instructions, state: Service, wait: Wait = 0, key: Key = None, caller: Caller = None
) -> schemas.ExecuteOut:
    """Text instructions, parsed and never executed as Python: calls of the commands with literal
    arguments, one per line or separated by ``;``. All are checked (form, objects, ranges) before
    the first is queued, and none is queued if one is refused; they are queued in order (``wait``
    applies to the last)."""
    calls = parse(body.text, state.session.commands)
    await run_in_threadpool(check_all, state.session, calls)  # all or nothing: none is queued if one is refused
    results: list[Any] = []
    for index, call in enumerate(calls):
        try:
            request_id = f"{key}#{index}" if key else None
            results.append(await submit(state, call.name, call.bound(), request_id, caller))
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
