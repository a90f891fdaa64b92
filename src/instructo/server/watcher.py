"""The graph watcher: one thread polls the graph and tells the service's listeners what changed.

The graph is the only way in, so it is also the only source of news: every task written or
changed (by this service, another process or a controller on another machine) and every new
observation is found by polling, never by a shortcut inside this process. One poll serves every
WebSocket client and every request waiting for a task to end.

Tasks are polled by their ``updated`` time with a little overlap (``overlap`` s), and what was
already seen is dropped: a change committed just after a poll, or stamped by a writer whose clock
is a little behind, is still found.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from instructo.errors import InstructoError
from instructo.kg.records import ObservationRecord, TaskRecord
from instructo.kg.store import GraphStore

log = logging.getLogger("instructo.server")

PAGE = 1000


@dataclass(eq=False)
class Subscription:
    """One listener's queue of events (plain JSON-able dicts); ``overflowed`` if it fell behind."""

    queue: asyncio.Queue[dict[str, Any]] = field(default_factory=lambda: asyncio.Queue(maxsize=10_000))
    overflowed: bool = False


class GraphWatcher:
    """Polls ``store`` every ``interval`` s for task changes (observations every ``observation_interval``)."""

    def __init__(
        self,
        store: GraphStore,
        *,
        task_event: Callable[[TaskRecord], dict[str, Any]],
        observation_event: Callable[[ObservationRecord], dict[str, Any]],
        interval: float = 0.1,
        observation_interval: float = 0.5,
        overlap: float = 2.0,
    ) -> None:
        self.store = store
        self.interval, self.observation_interval, self.overlap = interval, observation_interval, overlap
        self._task_event, self._observation_event = task_event, observation_event
        self._since = time.time()
        self._seen: dict[int, tuple[float | None, str]] = {}
        self._observed: dict[str, int | None] = {}
        self._next_observations = 0.0
        self._subscriptions: set[Subscription] = set()
        self._waiters: dict[int, list[asyncio.Future[TaskRecord]]] = {}
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._failing = False
        self.polls = 0

    # --- life -------------------------------------------------------------------------------

    def start(self, loop: asyncio.AbstractEventLoop) -> GraphWatcher:
        self._loop = loop
        self._thread = threading.Thread(target=self._run, name="instructo-graph-watcher", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)
            self._thread = None

    @property
    def cursor(self) -> float:
        """Pass this as ``since`` to resume a stream without losing a change."""
        return self._since

    # --- listeners (event loop thread) --------------------------------------------------------

    def subscribe(self) -> Subscription:
        subscription = Subscription()
        self._subscriptions.add(subscription)
        return subscription

    def unsubscribe(self, subscription: Subscription) -> None:
        self._subscriptions.discard(subscription)

    def broadcast(self, event: dict[str, Any]) -> None:
        """Send ``event`` (news from this process, not the graph: the tree's live changes) to every listener."""
        self._publish([(event, None)])

    async def wait_until_done(self, element_id: int, timeout: float) -> TaskRecord:
        """The task once it has ended or paused, or as it is when ``timeout`` s have passed."""
        loop = asyncio.get_running_loop()
        future: asyncio.Future[TaskRecord] = loop.create_future()
        self._waiters.setdefault(element_id, []).append(future)
        try:
            task = await asyncio.to_thread(self.store.task, element_id)
            if task.status.settled or timeout <= 0:
                return task
            try:
                return await asyncio.wait_for(future, timeout)
            except TimeoutError:
                return await asyncio.to_thread(self.store.task, element_id)
        finally:
            waiting = self._waiters.get(element_id, [])
            if future in waiting:
                waiting.remove(future)
            if not waiting:
                self._waiters.pop(element_id, None)

    def _publish(self, events: list[tuple[dict[str, Any], TaskRecord | None]]) -> None:
        for event, task in events:
            for subscription in list(self._subscriptions):
                try:
                    subscription.queue.put_nowait(event)
                except asyncio.QueueFull:
                    subscription.overflowed = True
            if task is not None and task.status.settled:
                for future in self._waiters.get(task.element_id, []):
                    if not future.done():
                        future.set_result(task)

    # --- the polling thread ----------------------------------------------------------------

    def _run(self) -> None:
        while not self._stop.is_set():
            started = time.monotonic()
            try:
                events = self.poll()
                if self._failing:
                    self._failing = False
                    log.warning("the graph answers again at %s", self.store.location)
                    events.insert(0, ({"type": "service", "graph": "available"}, None))
            except InstructoError as exc:
                events = []
                if not self._failing:
                    self._failing = True
                    log.warning("cannot poll the graph: %s", exc)
                    events.append(({"type": "service", "graph": "unavailable", "message": str(exc)}, None))
            if events and self._loop is not None and not self._loop.is_closed():
                try:
                    self._loop.call_soon_threadsafe(self._publish, events)
                except RuntimeError:  # the loop closed meanwhile: the service is shutting down
                    return
            self._stop.wait(max(0.0, self.interval - (time.monotonic() - started)))

    def poll(self) -> list[tuple[dict[str, Any], TaskRecord | None]]:
        """One round: the task changes and (when due) the observations not seen yet."""
        self.polls += 1
        changed = changes_since(self.store, self._since - self.overlap, self._seen)
        events: list[tuple[dict[str, Any], TaskRecord | None]] = [(self._task_event(t), t) for t in changed]
        self._since = max([self._since, *(t.updated for t in changed if t.updated is not None)])
        horizon = self._since - 2 * self.overlap
        self._seen = {k: v for k, v in self._seen.items() if v[0] is None or v[0] >= horizon}
        now = time.monotonic()
        if now >= self._next_observations:
            self._next_observations = now + self.observation_interval
            for entity, observation in self.store.observations.latest().items():
                if self._observed.get(entity) != observation.element_id:
                    self._observed[entity] = observation.element_id
                    events.append((self._observation_event(observation), None))
        return events


def changes_since(store: GraphStore, since: float, seen: dict[int, tuple[float | None, str]]) -> list[TaskRecord]:
    """Tasks changed at or after ``since`` that ``seen`` (element id -> (updated, status)) lacks; updates it."""
    found: list[TaskRecord] = []
    while True:
        page = store.tasks_changed(since, limit=PAGE)
        for task in page:
            key = (task.updated, task.status.value)
            if seen.get(task.element_id) != key:
                seen[task.element_id] = key
                found.append(task)
        last = page[-1].updated if page else None
        if len(page) < PAGE or last is None or last <= since:
            return found
        since = last
