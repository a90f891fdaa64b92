"""The live view over a WebSocket: the camera while the robot moves (``instructo.server.camera``).

    ws://HOST:PORT/api/live

Per frame, a text message and then the image (JPEG) as one binary message::

    {"type": "frame", "seq": n, "robot_time": s, "moving": bool, "task": "move_hand(...)" | null,
     "bytes": size, "format": "jpeg"}

``seq`` numbers the renders: every viewer sees the same frames (one render per tick), a slow one
fewer of them. A new viewer gets the current picture at once. Without a robot here:
``{"type": "unavailable", ...}`` and the socket closes.
"""

from __future__ import annotations

import asyncio
import contextlib
from typing import Annotated

from fastapi import APIRouter, Depends, WebSocket, WebSocketDisconnect

from instructo.server.state import ServiceState, service

router = APIRouter(prefix="/api", tags=["stream"])


@router.websocket("/live")
async def live(websocket: WebSocket, state: Annotated[ServiceState, Depends(service)]) -> None:
    view = state.live
    await websocket.accept()
    if not view.available:
        await websocket.send_json({"type": "unavailable", "message": "no robot here: its controller runs elsewhere"})
        await websocket.close(1000, "no camera here")
        return
    viewer = view.join()
    reader = asyncio.create_task(_until_closed(websocket))
    try:
        while not reader.done():
            ready = asyncio.create_task(viewer.ready.wait())
            await asyncio.wait({ready, reader}, return_when=asyncio.FIRST_COMPLETED)
            if not ready.done():
                ready.cancel()
                break
            viewer.ready.clear()
            frame = viewer.frame
            if frame is None:
                continue
            await websocket.send_text(frame.header())
            await websocket.send_bytes(frame.jpeg)
            await asyncio.sleep(view.pause_after(len(frame.jpeg)))  # the newest frame waits in the slot
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        view.leave(viewer)
        reader.cancel()
        with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, RuntimeError):
            await reader


async def _until_closed(websocket: WebSocket) -> None:
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return
