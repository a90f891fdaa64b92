"""The WebSocket stream: task status changes and observations, as JSON messages, to every client.

    ws://HOST:PORT/api/stream?since=<cursor>

Messages (one JSON object each):

    {"type": "hello", "cursor": c, "agent": ..., "meshcat_url": ...}   first, once
    {"type": "task", "task": {TaskOut}}                                 a task was written or changed
    {"type": "observation", "observation": {ObservationOut}}            an entity's newest observation
    {"type": "service", "graph": "unavailable" | "available", ...}      the graph went away / came back

Clients need send nothing; what they send is ignored.

A client that disconnects loses nothing: everything is in the graph. It reconnects with
``since`` set to the largest ``task.updated`` it saw (or the hello's cursor), and first gets the
current state of every task changed since then, then live changes again. A client too slow to
keep up is closed with code 1013 and does the same.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Query, WebSocket, WebSocketDisconnect

from instructo.server.state import ServiceState, service
from instructo.server.watcher import changes_since

router = APIRouter(prefix="/api", tags=["stream"])
TRY_AGAIN_LATER = 1013


@router.websocket("/stream")
async def stream(
    websocket: WebSocket,
    state: Annotated[ServiceState, Depends(service)],
    since: Annotated[float | None, Query(description="resume: replay the tasks changed since this cursor")] = None,
) -> None:
    await websocket.accept()
    subscription = state.watcher.subscribe()  # before the replay: a change during it is not lost
    try:
        await websocket.send_json(
            {
                "type": "hello",
                "cursor": state.watcher.cursor,
                "agent": state.session.agent,
                "meshcat_url": state.session.meshcat_url,
            }
        )
        replayed: dict[int, tuple[float | None, str]] = {}
        if since is not None and math.isfinite(since):
            for task in await asyncio.to_thread(changes_since, state.local.store, since, replayed):
                await websocket.send_json(state.task_event(task))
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
