"""Request keys: what makes a retried request safe, the service's ``RequestKey`` bindings and the
``request_id`` a task was inserted with.

A part of the graph store (``GraphStore.request_keys``) on the store's backend:

    Idempotency-Key ──► claim(key, fingerprint) ──► (:RequestKey {key, fingerprint, request, created})
    request id ──► insert_task(..., request_id) ──► (:Tasked {request_id}) ◄── task(request_id)
"""

from __future__ import annotations

import time

from instructo.kg import codec, cypher
from instructo.kg.backend import GraphBackend
from instructo.kg.records import TaskRecord


class RequestKeys:
    """Idempotency keys bound to their first request, and the tasks inserted under a request id."""

    def __init__(self, backend: GraphBackend) -> None:
        self._backend = backend

    def claim(self, key: str, fingerprint: str, request: str) -> tuple[str, str]:
        """Bind ``key`` to ``fingerprint`` (and a description, ``request``) unless it is bound already;
        the (fingerprint, request) it is bound to, atomically (one write: two claims cannot both win)."""
        params = {
            "key": codec.name(key, "request key"),
            "fingerprint": codec.name(fingerprint, "fingerprint"),
            "request": codec.text(request, "request"),
            "now": time.time(),
        }
        (bound, described), *_ = self._backend.query(cypher.CLAIM_REQUEST_KEY, params).rows
        return str(bound), str(described)

    def task(self, request_id: str) -> TaskRecord | None:
        """The task an ``insert_task(..., request_id=...)`` made, if any."""
        params = {"request_id": codec.name(request_id, "request id")}
        rows = self._backend.query(cypher.FIND_TASK_BY_REQUEST, params).rows
        return codec.task_record(rows[0][0]) if rows else None
