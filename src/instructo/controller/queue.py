"""The agent's task queue: what the graph holds for it, in the order the graph received it.

Polling moves a cursor over the Tasked events (their element ids grow in order of arrival).
The immediate controls (stop, pause, resume, step, breakpoints) jump the queue; everything else
waits its turn. At start, ``recover`` fails the
tasks a dead controller left running (or paused) and queues those still queued.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Callable

from instructo.errors import ValidationError
from instructo.kg.records import TaskRecord, TaskStatus
from instructo.kg.store import GraphStore

INTERRUPTED = "interrupted: the controller stopped while this task was running"


class TaskQueue:
    """Queued Tasked events of one agent, oldest first, and how far polling has read."""

    def __init__(self, store: GraphStore, agent: str, jumps: Callable[[str], bool]) -> None:
        """``jumps``: whether a skill (by name) acts at once, past the queue (a stop, a pause, ...)."""
        self.store, self.agent, self.jumps = store, agent, jumps
        self.cursor = 0  # the newest element id polling has seen
        self._tasks: collections.deque[TaskRecord] = collections.deque()

    def __len__(self) -> int:
        return len(self._tasks)

    def recover(self) -> list[TaskRecord]:
        """Fail the tasks a dead controller left running or paused; queue what is queued; set the cursor.

        Returns the tasks it failed."""
        latest = self.store.last_tasks(1)
        self.cursor = latest[0].element_id if latest else 0
        failed = [
            self.store.update_task(task.element_id, TaskStatus.FAILED, INTERRUPTED, finished=time.time())
            for task in self.store.poll_tasks(
                0, agent=self.agent, statuses=[TaskStatus.RUNNING, TaskStatus.PAUSED], limit=10_000
            )
        ]
        queued = self.store.poll_tasks(0, agent=self.agent, statuses=[TaskStatus.QUEUED], limit=100_000)
        self._tasks.extend(t for t in queued if t.element_id <= self.cursor)
        return failed

    def poll(self) -> list[TaskRecord]:
        """Queue the tasks that arrived since the last poll; return those that jump the queue, in order."""
        stops = []
        for task in self.store.poll_tasks(self.cursor, agent=self.agent):
            self.cursor = max(self.cursor, task.element_id)
            if task.status is not TaskStatus.QUEUED:
                continue
            if self.jumps(task.skill):
                stops.append(task)
            else:
                self._tasks.append(task)
        return stops

    def take(self) -> TaskRecord | None:
        """The oldest queued task, marked running in the graph; None if none is left.

        A task stopped or taken by someone else meanwhile is skipped."""
        while self._tasks:
            task = self._tasks.popleft()
            try:
                return self.store.update_task(task.element_id, TaskStatus.RUNNING, started=time.time())
            except ValidationError:
                continue
        return None

    def cancel(self, reason: str) -> list[int]:
        """Mark every queued task stopped with ``reason`` and empty the queue; their seqs."""
        cancelled = []
        while self._tasks:
            task = self._tasks.popleft()
            try:
                self.store.update_task(task.element_id, TaskStatus.STOPPED, reason, finished=time.time())
            except ValidationError:
                continue  # ended elsewhere meanwhile
            cancelled.append(task.seq)
        return cancelled
