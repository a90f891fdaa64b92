"""The WebSocket stream: task status changes and observations, as JSON messages, to every client.

    ws://HOST:PORT/api/stream?since=<cursor>

Messages (one JSON object each):

    {"type": "hello", "cursor": c, "agent": ..., "meshcat_url": ...}   first, once
    {"type": "tasks", "tasks": [{TaskOut}, ...]}                         the replay (with ``since``), a page a message
    {"type": "task", "task": {TaskOut}}                                 a task was written or changed
    {"type": "observation", "observation": {ObservationOut}}            an entity's newest observation
    {"type": "nodes", "task": id, "events": [...], "snapshot": bool}    the tree's status changes (treefeed.py)
    {"type": "service", "graph": "unavailable" | "available", ...}      the graph went away / came back
    {"type": "replayed", "tasks": n, "complete": bool, "cursor": c}     after the replay (with ``since``)

Clients need send nothing; what they send is ignored.

A client that disconnects loses nothing: everything is in the graph. It reconnects with
``since`` set to the largest ``task.updated`` it saw (or the hello's cursor), and first gets the
current state of every task changed since then (``tasks`` messages, oldest first, up to 200
tasks each), a ``replayed`` message, then live changes again. The replay is read in pages off the
event loop (``instructo.server.replay``) and stops after 5000 tasks with ``complete: false``:
reconnect with that ``cursor`` for the rest. A ``since`` that is not a number
is refused with 400 and the reason. A client too slow to keep up is closed with code 1013 and
does the same.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from typing import Annotated, Any

from fastapi import APIRouter, Depends, WebSocket, WebSocketDisconnect
from fastapi.responses import JSONResponse

from instructo.server.state import ServiceState, service

router = APIRouter(prefix="/api", tags=["stream"])
TRY_AGAIN_LATER = 1013


@router.websocket("/stream")
async def stream(websocket: WebSocket, state: Annotated[ServiceState, Depends(service)]) -> None:
    raw = websocket.query_params.get("since")
    since = _cursor(raw)
    if raw is not None and since is None:
        await _refuse(websocket, 400, f"since must be a stream cursor: a number of epoch seconds, got {raw[:40]!r}")
        return
    await websocket.accept()
    subscription = state.watcher.subscribe()  # before the replay: a change during it is not lost
    subscribed = time.monotonic()
    try:
        await websocket.send_json(
            {
                "type": "hello",
                "cursor": state.watcher.cursor,
                "agent": state.session.agent,
                "meshcat_url": state.session.meshcat_url,
            }
        )
        snapshot = state.tree_feed.snapshot()  # the running (or last) task's tree changes so far
        if snapshot is not None:
            await websocket.send_json(snapshot)
        replayed: dict[int, tuple[float | None, str]] = {}
        if since is not None:
            await _replay(websocket, state, since, subscribed, replayed)
        reader = asyncio.create_task(_read_until_closed(websocket))
        writer = asyncio.create_task(_forward(websocket, subscription, replayed))
        done, pending = await asyncio.wait({reader, writer}, return_when=asyncio.FIRST_COMPLETED)
        for job in pending:
            job.cancel()
            with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, RuntimeError):
                await job
        for job in done:
            with contextlib.suppress(WebSocketDisconnect, RuntimeError):
                job.result()
    except WebSocketDisconnect:
        pass
    finally:
        state.watcher.unsubscribe(subscription)


async def _replay(
    websocket: WebSocket,
    state: ServiceState,
    since: float,
    subscribed: float,
    replayed: dict[int, tuple[float | None, str]],
) -> None:
    """The tasks changed since ``since``, page by page (read and made JSON off the event loop)."""
    replayer, sent, complete = state.replayer, 0, True
    boundary: frozenset[int] = frozenset()
    while True:
        page = await replayer.page(since, boundary, subscribed)
        if page.versions:
            await websocket.send_text(page.text)
            replayed.update(page.versions)
            sent += len(page.versions)
        if page.last:
            break
        since, boundary = page.next_since, page.boundary
        if sent >= replayer.limit:
            complete = False
            break
        await asyncio.sleep(0)  # let every other client and request have the loop between pages
    await websocket.send_json({"type": "replayed", "tasks": sent, "complete": complete, "cursor": since})


def _cursor(raw: str | None) -> float | None:
    try:
        value = float(raw) if raw is not None else None
    except ValueError:
        return None
    return value if value is not None and math.isfinite(value) else None


async def _refuse(websocket: WebSocket, status: int, message: str) -> None:
    """An HTTP answer instead of the WebSocket, where the server can send one; else a close with the reason."""
    response = JSONResponse({"error": "BadRequest", "message": message}, status_code=status)
    if "websocket.http.response" in websocket.scope.get("extensions", {}):
        await websocket.send_denial_response(response)
        return
    await websocket.accept()
    await websocket.close(1008, message[:120])


async def _forward(websocket: WebSocket, subscription: Any, replayed: dict[int, tuple[float | None, str]]) -> None:
    while True:
        event = await subscription.queue.get()
        if subscription.overflowed:
            await websocket.close(TRY_AGAIN_LATER, "too far behind: reconnect with ?since=<last task.updated>")
            return
        if event.get("type") == "task" and _already_sent(event["task"], replayed):
            continue
        await websocket.send_json(event)


def _already_sent(task: dict[str, Any], replayed: dict[int, tuple[float | None, str]]) -> bool:
    return replayed.get(task["element_id"]) == (task["updated"], task["status"])


async def _read_until_closed(websocket: WebSocket) -> None:
    """Clients need send nothing (what they send is ignored); this notices when they leave."""
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return
