"""Request keys: what makes a retried request safe, the service's ``RequestKey`` bindings and the
``request_id`` a task was inserted with.

A part of the graph store (``GraphStore.request_keys``) on the store's backend:

    Idempotency-Key ──► claim(key, fingerprint) ──► (:RequestKey {key, fingerprint, request, created})
                                                     deleted once older than its ttl (on a later claim)
    request id ──► insert_task(..., request_id) ──► (:Tasked {request_id}) ◄── task(request_id)

A binding expires ``ttl`` seconds after it was made (``DEFAULT_KEY_TTL``, 24 h, unless the caller
says otherwise: the service reads ``INSTRUCTO_KEY_TTL``, see ``server/idempotency.py``). Expired
bindings are deleted lazily, by the next claim of any key; the key is then free to bind another
request. Tasks keep their ``request_id`` for good: they are history.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

from instructo.errors import ValidationError
from instructo.kg import codec, cypher
from instructo.kg.backend import GraphBackend
from instructo.kg.records import TaskRecord

DEFAULT_KEY_TTL = 24 * 3600.0


class KeyBinding(NamedTuple):
    """The request a key is bound to: its ``fingerprint``, a description (``request``, e.g.
    ``POST /api/execute``), and when the binding was made (``created``, epoch s)."""

    fingerprint: str
    request: str
    created: float


class RequestKeys:
    """Idempotency keys bound to their first request, and the tasks inserted under a request id."""

    def __init__(self, backend: GraphBackend) -> None:
        self._backend = backend

    def claim(
        self, key: str, fingerprint: str, request: str, *, ttl: float = DEFAULT_KEY_TTL, now: float | None = None
    ) -> KeyBinding:
        """Bind ``key`` to ``fingerprint`` (and a description, ``request``) unless it is bound already;
        the binding it has, atomically (one write: two claims cannot both win).

        Bindings made more than ``ttl`` seconds before ``now`` (epoch s; default: the clock's) are
        deleted first, so an expired key binds anew. A binding that expires between that delete and
        the claim (a few milliseconds) still holds for this claim."""
        if isinstance(ttl, bool) or not isinstance(ttl, int | float) or not (ttl > 0 and math.isfinite(ttl)):
            raise ValidationError(f"a request key's ttl must be a positive number of seconds, got {ttl!r}")
        now = time.time() if now is None else codec.finite(now, "now")
        params = {
            "key": codec.name(key, "request key"),
            "fingerprint": codec.name(fingerprint, "fingerprint"),
            "request": codec.text(request, "request"),
            "now": now,
        }
        self._backend.query(cypher.EXPIRE_REQUEST_KEYS, {"before": now - ttl})
        (bound, described, created), *_ = self._backend.query(cypher.CLAIM_REQUEST_KEY, params).rows
        return KeyBinding(str(bound), str(described), float(created))

    def task(self, request_id: str) -> TaskRecord | None:
        """The task an ``insert_task(..., request_id=...)`` made, if any."""
        params = {"request_id": codec.name(request_id, "request id")}
        rows = self._backend.query(cypher.FIND_TASK_BY_REQUEST, params).rows
        return codec.task_record(rows[0][0]) if rows else None
