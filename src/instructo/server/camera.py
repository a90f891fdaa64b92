"""The live view's frame source: the workspace camera while the robot moves, for every viewer.

One thread renders the robot's camera (``Robot.camera_frame``) ``rate`` times a second while a
task runs, and once more when it ends (the scene at rest); nothing while idle or while nobody
watches. Each render is encoded once (JPEG) and shared by every viewer: one render per tick,
however many viewers. ``instructo.server.live`` sends them over a WebSocket.

A viewer always gets the newest frame; one that is slow to read skips frames, it never queues
them. The bandwidth is bounded: all viewers together get at most ``budget`` bytes a second, each
at most ``rate`` frames a second (with many viewers, each gets fewer frames). A service without a
robot here (its controller runs elsewhere) has no camera.
"""

from __future__ import annotations

import asyncio
import contextlib
import io
import json
import logging
import threading
import time
from dataclasses import dataclass, field

from instructo.api.wiring import LocalParts

log = logging.getLogger("instructo.server")

RATE = 4.0  # frames per second while something moves
BUDGET = 4_000_000  # bytes per second, all viewers together
QUALITY = 75  # JPEG


@dataclass(frozen=True)
class Frame:
    seq: int
    robot_time: float
    moving: bool
    task: str | None
    jpeg: bytes

    def header(self) -> str:
        return json.dumps(
            {
                "type": "frame",
                "seq": self.seq,
                "robot_time": self.robot_time,
                "moving": self.moving,
                "task": self.task,
                "bytes": len(self.jpeg),
                "format": "jpeg",
            }
        )


@dataclass(eq=False)
class Viewer:
    """One viewer's slot: the newest frame not sent yet."""

    frame: Frame | None = None
    ready: asyncio.Event = field(default_factory=asyncio.Event)


class LiveView:
    """Renders the camera of the service's robot for the viewers (see the module docstring)."""

    def __init__(self, parts: LocalParts, *, rate: float = RATE, budget: int = BUDGET, quality: int = QUALITY) -> None:
        self.parts, self.rate, self.budget, self.quality = parts, rate, budget, quality
        self.viewers: set[Viewer] = set()
        self.renders = 0
        self.latest: Frame | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def available(self) -> bool:
        return self.parts.robot is not None and self.parts.controller is not None

    # --- life (event loop thread) -----------------------------------------------------------

    def start(self, loop: asyncio.AbstractEventLoop) -> None:
        self._loop = loop
        if self.available:
            self._thread = threading.Thread(target=self._run, name="instructo-live-view", daemon=True)
            self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(5.0)
            self._thread = None

    def join(self) -> Viewer:
        viewer = Viewer(frame=self.latest)  # the last picture at once, a fresh one soon
        if viewer.frame is not None:
            viewer.ready.set()
        self.viewers.add(viewer)
        self._wake.set()  # a new viewer gets a frame at once, moving or not
        return viewer

    def leave(self, viewer: Viewer) -> None:
        self.viewers.discard(viewer)

    def pause_after(self, size: int) -> float:
        """Seconds a viewer waits after a frame of ``size`` bytes, to keep all viewers within the budget."""
        return size * len(self.viewers) / self.budget

    def _publish(self, frame: Frame) -> None:
        self.latest = frame
        for viewer in list(self.viewers):
            viewer.frame = frame
            viewer.ready.set()

    # --- the rendering thread ----------------------------------------------------------------

    def _run(self) -> None:
        wanted = False  # a frame is due even if nothing moves: a new viewer, or the end of a move
        while not self._stop.is_set():
            if not self.viewers:
                self._wake.wait(1.0)
                self._wake.clear()
                wanted = True
                continue
            if self._wake.is_set():
                self._wake.clear()
                wanted = True
            began, rendered = time.monotonic(), False
            try:
                assert self.parts.controller is not None  # the loop runs only where one does (available())
                status = self.parts.controller.status()
                moving = status.running_task is not None
                if moving or wanted:
                    rendered = True
                    self._render(moving, status.running_signature)
                    wanted = moving  # one more after the move ends: the scene at rest
            except Exception as exc:  # a failed render must not end the live view
                log.warning("live view: no camera frame: %r", exc)
                moving = False
            spent = time.monotonic() - began
            if rendered or moving or wanted:
                # A frame waits for the twin's thread (between simulation steps), then renders in
                # 10-50 ms; never back to back, so the simulation always gets the thread too. At
                # most ``rate`` renders a second, however many viewers join meanwhile (each joining
                # viewer gets the latest frame at once and waits its turn for a fresh one).
                self._stop.wait(max(1.0 / self.rate - spent, 0.05))
            else:
                self._wake.wait(max(0.0, 0.1 - spent))  # idle: look for a task 10 times a second

    def _render(self, moving: bool, task: str | None) -> None:
        from PIL import Image

        assert self.parts.robot is not None
        frame = self.parts.robot.camera_frame()
        buffer = io.BytesIO()
        Image.fromarray(frame.image).save(buffer, format="JPEG", quality=self.quality)
        self.renders += 1
        published = Frame(self.renders, frame.time, moving, task, buffer.getvalue())
        if self._loop is not None and not self._loop.is_closed():
            with contextlib.suppress(RuntimeError):  # the loop closed meanwhile: shutting down
                self._loop.call_soon_threadsafe(self._publish, published)
