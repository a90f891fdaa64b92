"""Request size limits: an instruction is short, so a large body is refused before it is read."""

from __future__ import annotations

import json

from instructo.server.asgi import ASGIApp, Receive, Scope, Send

MAX_BODY = 64 * 1024  # bytes


class BodyLimitMiddleware:
    """413 for a body over ``max_body`` bytes; 411 for a body of unstated length."""

    def __init__(self, app: ASGIApp, max_body: int = MAX_BODY) -> None:
        self.app, self.max_body = app, max_body

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            headers = {k.lower(): v for k, v in scope.get("headers", [])}
            length = headers.get(b"content-length")
            if length is None and b"chunked" in headers.get(b"transfer-encoding", b""):
                await _error(send, 411, "send the body with a Content-Length")
                return
            if length is not None and (not length.isdigit() or int(length) > self.max_body):
                await _error(send, 413, f"the request body is over {self.max_body} bytes; an instruction is short")
                return
        await self.app(scope, receive, send)


async def _error(send: Send, status: int, message: str) -> None:
    error = {411: "LengthRequired", 413: "TooLarge"}[status]
    body = json.dumps({"error": error, "message": message}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
