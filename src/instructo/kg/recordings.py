"""What the controller's tree did while a task ran: its nodes' status changes (``NodeEvent``), in order.

A part of the graph store (``GraphStore.recordings``) on the store's backend. The controller appends
the changes in batches (a ``Recording`` node per batch, linked from the Tasked event: see
``cypher.APPEND_RECORDING``); ``events`` reads a task's back, oldest first, as plain records.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence

from instructo.errors import ValidationError
from instructo.kg import codec, cypher
from instructo.kg.backend import GraphBackend
from instructo.kg.records import NODE_KINDS, NodeEvent


class Recordings:
    """Appends and reads of the tasks' tree recordings."""

    def __init__(self, backend: GraphBackend) -> None:
        self._backend = backend

    def append(self, task_id: int, events: Sequence[NodeEvent]) -> int:
        """Add ``events`` (consecutive, in order) to the recording of task ``task_id``; how many.

        Refuses an unknown task, an unknown kind, or events out of order, writing nothing."""
        if not events:
            return 0
        first = events[0].index
        for offset, event in enumerate(events):
            if event.index != first + offset:
                raise ValidationError(f"recorded events must be consecutive; got index {event.index} after {first}")
            if event.kind not in NODE_KINDS:
                raise ValidationError(f"unknown node kind {event.kind!r}; known: {', '.join(NODE_KINDS)}")
        params = {
            "task": codec.whole(task_id, "task id"),
            "first": codec.whole(first, "event index"),
            "count": len(events),
            "events_json": _encode(events),
            "now": time.time(),
        }
        if not self._backend.query(cypher.APPEND_RECORDING, params).rows:
            raise ValidationError(f"no task with element id {task_id} to record on")
        return len(events)

    def events(self, task_id: int) -> list[NodeEvent]:
        """Task ``task_id``'s recorded events, oldest first (none if it never ran)."""
        rows = self._backend.query(cypher.TASK_RECORDING, {"task": codec.whole(task_id, "task id")}).rows
        return [NodeEvent(**item) for _, events_json in rows for item in json.loads(events_json)]


def _encode(events: Sequence[NodeEvent]) -> str:
    try:
        return json.dumps([e.to_dict() for e in events], allow_nan=False, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise ValidationError(f"a recorded event must hold plain JSON values (finite numbers): {exc}") from None
