"""The tree's status changes as they happen, for the page: the controller's recording, live.

The controller's recorder tells its listeners of each tick's changes on the loop's thread
(``TaskController.watch_tree``); this hands them to the event loop, where they go to every client
of the stream (``instructo.server.stream``) as one message per batch::

    controller loop ──► TreeFeed._heard ──(call_soon_threadsafe)──► _flush ──► watcher.broadcast
                                                                       │
                                                  the running task's events so far (snapshot)

    {"type": "nodes", "task": element_id, "events": [NodeEvent dict, ...], "snapshot": bool}

A client that connects while a task runs first gets that task's events so far (``snapshot``:
true), so it can show the whole tree without reading the graph; events carry their ``index``, so
one seen twice (in the snapshot and in a batch) is recognised. A finished task's events are in the
graph (``GET /api/tasks/{seq}/recording``); the feed keeps only the newest task's. Without a
controller here there is no feed (the page then reads the recording from the graph).
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import Callable
from typing import Any

from instructo.api.wiring import LocalParts
from instructo.kg.records import NodeEvent

KEPT = 20_000  # events of the newest task kept for a snapshot (a task's recording is a few hundred)


class TreeFeed:
    """Forwards the controller's tree changes to ``broadcast`` (see the module docstring)."""

    def __init__(self, parts: LocalParts, broadcast: Callable[[dict[str, Any]], None]) -> None:
        self.parts, self.broadcast = parts, broadcast
        self.task: int | None = None  # the element id of the newest task heard of
        self.events: list[dict[str, Any]] = []  # its events so far (event loop thread)
        self._heard_batches: list[tuple[int, list[NodeEvent]]] = []
        self._lock = threading.Lock()
        self._scheduled = False
        self._loop: asyncio.AbstractEventLoop | None = None

    @property
    def available(self) -> bool:
        return self.parts.controller is not None

    def start(self, loop: asyncio.AbstractEventLoop) -> None:
        self._loop = loop
        if self.parts.controller is not None:
            self.parts.controller.watch_tree(self._heard)

    def snapshot(self) -> dict[str, Any] | None:
        """The newest task's events so far as one message, or None before any task ran here."""
        if self.task is None:
            return None
        return {"type": "nodes", "task": self.task, "events": list(self.events), "snapshot": True}

    def _heard(self, task: int, events: list[NodeEvent]) -> None:
        """On the controller's loop thread: keep them, and have the event loop send them soon."""
        with self._lock:
            self._heard_batches.append((task, events))
            if self._scheduled or self._loop is None or self._loop.is_closed():
                return
            self._scheduled = True
        with contextlib.suppress(RuntimeError):  # the loop closed meanwhile: shutting down
            self._loop.call_soon_threadsafe(self._flush)

    def _flush(self) -> None:
        with self._lock:
            batches, self._heard_batches, self._scheduled = self._heard_batches, [], False
        merged: list[tuple[int, list[dict[str, Any]]]] = []
        for task, events in batches:
            plain = [e.to_dict() for e in events]
            if merged and merged[-1][0] == task:
                merged[-1][1].extend(plain)
            else:
                merged.append((task, plain))
        for task, plain in merged:
            if task != self.task:
                self.task, self.events = task, []
            self.events.extend(plain)
            del self.events[:-KEPT]
            self.broadcast({"type": "nodes", "task": task, "events": plain, "snapshot": False})
