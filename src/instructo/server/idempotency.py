"""Idempotency keys, scoped to the client and bound to one request.

An ``Idempotency-Key`` header on a POST makes a retry safe: the retry gets the task the first
attempt wrote. Two rules keep a key from meaning something else:

- **Scoped**: a key is one client's. The key the graph stores is a hash of the service's token,
  the client's address and the given key, so two clients (or two services on one graph) that
  happen to pick the same key never see each other's tasks.
- **Bound**: the first request with a key binds it to that request's method, path and body (JSON
  bodies compared as data, so spacing and key order do not matter; ``?wait=`` does not count). The
  same key with another request gets 409 with the reason, and nothing is written.

The bindings live in the graph (``RequestKey`` nodes, next to the ``Tasked`` events they guard),
so they survive a restart of the service and hold for every service on the same graph.

- **Expiring**: a binding holds for ``INSTRUCTO_KEY_TTL`` seconds (default 86400, 24 h), then the
  graph forgets it and the key may stand for a new request. The tasks a binding made are found by
  the key and the time it was bound, so a key bound anew makes new tasks, not the old ones again.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Callable, Mapping

from starlette.concurrency import run_in_threadpool

from instructo.errors import InstructoError, ValidationError
from instructo.kg.request_keys import DEFAULT_KEY_TTL
from instructo.kg.store import GraphStore
from instructo.server.asgi import ASGIApp, Message, Receive, Scope, Send
from instructo.server.logs import client_address, printable

log = logging.getLogger("instructo.server")

HEADER = b"idempotency-key"
MAX_KEY = 200
_WRITES = ("POST", "PUT", "PATCH", "DELETE")
TTL_ENV = "INSTRUCTO_KEY_TTL"


def key_ttl(environ: Mapping[str, str] | None = None) -> float:
    """How long (s) a key stays bound: ``$INSTRUCTO_KEY_TTL``, else ``DEFAULT_KEY_TTL`` (24 h)."""
    text = (os.environ if environ is None else environ).get(TTL_ENV, "").strip()
    if not text:
        return DEFAULT_KEY_TTL
    try:
        ttl = float(text)
    except ValueError:
        ttl = -1.0
    if not 0 < ttl < float("inf"):
        raise ValidationError(f"{TTL_ENV} must be a positive number of seconds, got {text!r}")
    return ttl


def fingerprint(method: str, path: str, body: bytes) -> str:
    """What a key is bound to: the method, the path and the body (JSON as canonical data)."""
    try:
        canonical = json.dumps(json.loads(body), sort_keys=True, separators=(",", ":"), ensure_ascii=True).encode()
    except (ValueError, RecursionError):
        canonical = b"raw:" + body
    digest = hashlib.sha256()
    for part in (method.upper().encode(), path.encode("utf-8", "surrogateescape"), canonical):
        digest.update(len(part).to_bytes(8, "big") + part)
    return digest.hexdigest()


def scoped_key(token: str, client: str, key: str) -> str:
    """The key as the graph stores it: the client's own (see the module docstring)."""
    digest = hashlib.sha256()
    for part in (token, client, key):
        raw = part.encode("utf-8", "surrogateescape")
        digest.update(len(raw).to_bytes(8, "big") + raw)
    return "k1-" + digest.hexdigest()[:40]


class IdempotencyMiddleware:
    """Scopes and binds ``Idempotency-Key`` headers (after the token check); 409 for a reused key.

    ``ttl``: how long (s) a key stays bound; None: ``key_ttl()`` (``$INSTRUCTO_KEY_TTL``, else 24 h)."""

    def __init__(self, app: ASGIApp, token: str, store: Callable[[], GraphStore], ttl: float | None = None) -> None:
        self.app, self._token, self._store = app, token, store
        self._ttl = key_ttl() if ttl is None else ttl

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope.get("method") not in _WRITES:
            await self.app(scope, receive, send)
            return
        headers = scope.get("headers", [])
        given = next((v for k, v in headers if k.lower() == HEADER), None)
        if given is None:
            await self.app(scope, receive, send)
            return
        key = given.decode("latin-1")
        if not 1 <= len(key) <= MAX_KEY or not key.isprintable():
            await _answer(send, 422, "ValidationError", f"Idempotency-Key must be 1 to {MAX_KEY} printable characters")
            return
        body, more = b"", True
        while more:
            message = await receive()
            if message["type"] != "http.request":  # the client went away
                return
            body += message.get("body", b"")
            more = message.get("more_body", False)
        method, path = scope["method"], scope.get("path", "")
        scoped = scoped_key(self._token, client_address(scope), key)
        try:
            binding = await run_in_threadpool(
                lambda: self._store().request_keys.claim(
                    scoped, fingerprint(method, path, body), f"{method} {path}", ttl=self._ttl
                )
            )
        except InstructoError as exc:
            await _answer(send, 503, "GraphUnavailableError", f"cannot check the Idempotency-Key: {exc}")
            return
        if binding.fingerprint != fingerprint(method, path, body):
            first = binding.request
            log.info("refused a reused Idempotency-Key for %s %s (first used for %s)", method, printable(path), first)
            same = " with another body" if first == f"{method} {path}" else ""
            await _answer(
                send,
                409,
                "Conflict",
                f"this Idempotency-Key was first used for another request ({first}{same}); a key stands for "
                "one request and its retries: send a new key with a new request",
            )
            return
        request_id = f"{scoped}@{binding.created!r}"  # this binding's: a key bound anew (expired) makes new tasks
        replaced = [(k, v) for k, v in headers if k.lower() != HEADER] + [(HEADER, request_id.encode())]
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app({**scope, "headers": replaced}, replay, send)


async def _answer(send: Send, status: int, error: str, message: str) -> None:
    body = json.dumps({"error": error, "message": message}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
