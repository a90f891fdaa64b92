"""The service's token, and the ASGI middleware that asks every request for it.

The token is given (``instructo serve --token``), or made at the first start and kept in the
data folder in ``service-token`` with mode 0600; a token file that others may read is refused.

A request shows the token in one of three ways:

- ``Authorization: Bearer <token>``: the Python client and scripts;
- the page's cookie, set when the page is opened once as ``/?token=<token>`` (the URL
  ``instructo serve`` prints); the page then lives at ``/`` without the token in its address;
- ``?token=<token>`` on any request: WebSocket clients that cannot set headers.

A missing or wrong token gets 401 (the page at ``/`` answers with a form asking for it) and a
line in the log. Requests authenticated by the cookie must come from the page's own origin when
they change something (POST, WebSocket), so another site open in the same browser cannot drive
the robot.
"""

from __future__ import annotations

import html
import json
import logging
import os
import secrets
import stat
from http.cookies import CookieError, SimpleCookie
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlencode

from instructo.errors import ValidationError
from instructo.server.asgi import ASGIApp, Receive, Scope, Send, refuse
from instructo.server.logs import RefusalLimiter, client_address, printable
from instructo.server.security import style_policy

log = logging.getLogger("instructo.server")

TOKEN_FILE = "service-token"
MIN_TOKEN_LENGTH = 16
_SAFE_METHODS = ("GET", "HEAD", "OPTIONS")


def load_or_create_token(data_dir: str | os.PathLike[str], given: str | None = None) -> tuple[str, bool]:
    """The service's token and whether this call made it.

    ``given`` wins (and is not stored); else the token in ``data_dir/service-token``; else a new
    random one, written there with mode 0600."""
    if given is not None:
        return check_token(given), False
    path = Path(data_dir) / TOKEN_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        return _read_token(path), False
    except FileNotFoundError:
        pass
    token = secrets.token_urlsafe(32)
    try:
        descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:  # another service on the same folder made it first
        return _read_token(path), False
    with os.fdopen(descriptor, "w") as handle:
        handle.write(token + "\n")
    return token, True


def check_token(token: Any) -> str:
    if not isinstance(token, str) or len(token) < MIN_TOKEN_LENGTH or not token.isprintable() or " " in token:
        raise ValidationError(
            f"a service token must be at least {MIN_TOKEN_LENGTH} printable characters without spaces; "
            "leave --token out to have one made for you"
        )
    return token


def _read_token(path: Path) -> str:
    mode = stat.S_IMODE(path.stat().st_mode)
    if mode & 0o077:
        raise ValidationError(
            f"the token file {path} may be read by other users (mode {mode:04o}); anyone on this machine "
            "could have copied it. Delete it to have a new token made, or chmod 600 it if you are sure."
        )
    token = path.read_text().strip()
    try:
        return check_token(token)
    except ValidationError as exc:
        raise ValidationError(f"the token file {path} holds no usable token ({exc}); delete it") from None


def cookie_name(scope: Scope) -> str:
    """One cookie per port: browsers share cookies between the ports of a host."""
    server = scope.get("server") or ("", 0)
    return f"instructo_token_{server[1]}"


class TokenMiddleware:
    """Refuses every HTTP and WebSocket request that does not carry the token."""

    def __init__(self, app: ASGIApp, token: str, limiter: RefusalLimiter | None = None) -> None:
        self.app = app
        self._token = check_token(token).encode()
        self.limiter = limiter or RefusalLimiter()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = _headers(scope)
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        method = scope.get("method", "WEBSOCKET")
        path = scope.get("path", "")
        how, why = self._authenticate(scope, headers, query)
        if how is None:
            address = client_address(scope)
            if not self.limiter.allow(address):
                await _too_many(scope, receive, send, self.limiter.retry_after(address))
                return
            note = self.limiter.suppressed_note(address)
            log.warning("refused %s %s from %s: %s%s", method, printable(path), _client(scope), why, note)
            await self._refuse(scope, receive, send, headers, why)
            return
        if how == "cookie" and method not in _SAFE_METHODS and not _same_origin(headers):
            log.warning(
                "refused %s %s from %s: cross-origin request with the page's cookie",
                method,
                printable(path),
                _client(scope),
            )
            await _respond(scope, receive, send, 403, "cross-origin requests may not use the page's cookie")
            return
        if how == "query" and scope["type"] == "http" and method in ("GET", "HEAD") and path == "/":
            await self._log_in(scope, send, query)  # the page: keep the token in a cookie, drop it from the URL
            return
        await self.app(scope, receive, send)

    def _authenticate(
        self, scope: Scope, headers: dict[str, str], query: dict[str, list[str]]
    ) -> tuple[str | None, str]:
        offered: list[tuple[str, str]] = []
        authorization = headers.get("authorization", "")
        if authorization:
            kind, _, value = authorization.partition(" ")
            if kind.lower() == "bearer":
                offered.append(("header", value.strip()))
        if "token" in query:
            offered.append(("query", query["token"][0]))
        cookies = SimpleCookie()
        try:
            cookies.load(headers.get("cookie", ""))
        except CookieError:  # a malformed Cookie header carries no token
            cookies = SimpleCookie()
        morsel = cookies.get(cookie_name(scope))
        if morsel is not None:
            offered.append(("cookie", morsel.value))
        if not offered:
            return None, "no token"
        for how, value in offered:
            if secrets.compare_digest(value.encode("utf-8", "replace"), self._token):
                return how, ""
        return None, "wrong token"

    async def _log_in(self, scope: Scope, send: Send, query: dict[str, list[str]]) -> None:
        rest = {k: v for k, v in query.items() if k != "token"}
        location = "/" + ("?" + urlencode(rest, doseq=True) if rest else "")
        cookie = f"{cookie_name(scope)}={self._token.decode()}; Path=/; HttpOnly; SameSite=Strict"
        await send(
            {
                "type": "http.response.start",
                "status": 303,
                "headers": [
                    (b"location", location.encode()),
                    (b"set-cookie", cookie.encode()),
                    (b"content-length", b"0"),
                ],
            }
        )
        await send({"type": "http.response.body", "body": b""})

    async def _refuse(self, scope: Scope, receive: Receive, send: Send, headers: dict[str, str], why: str) -> None:
        message = (
            f"{why}: this instructo service needs its token, as 'Authorization: Bearer <token>' "
            "(the token `instructo serve` printed, also in service-token in its data folder)"
        )
        if scope["type"] == "http" and scope.get("path") == "/" and "text/html" in headers.get("accept", ""):
            await _respond(scope, receive, send, 401, message, page=_login_page(why))
            return
        await _respond(scope, receive, send, 401, message)


async def _respond(
    scope: Scope,
    receive: Receive,
    send: Send,
    status: int,
    message: str,
    page: str | None = None,
    retry_after: int | None = None,
) -> None:
    """A JSON (or HTML) error (``asgi.refuse`` sends it)."""
    if page is not None:
        body, content_type = page.encode(), b"text/html; charset=utf-8"
    else:
        error = {401: "Unauthorized", 429: "TooManyRequests"}.get(status, "Forbidden")
        body, content_type = json.dumps({"error": error, "message": message}).encode(), b"application/json"
    headers = [(b"content-type", content_type), (b"content-length", str(len(body)).encode())]
    if status == 401:
        headers.append((b"www-authenticate", b'Bearer realm="instructo"'))
    if retry_after is not None:
        headers.append((b"retry-after", str(retry_after).encode()))
    if page is not None:  # the token form: its one inline style, nothing else
        headers.append((b"content-security-policy", _LOGIN_POLICY.encode()))
    await refuse(scope, receive, send, status, headers, body, message)


async def _too_many(scope: Scope, receive: Receive, send: Send, retry_after: int) -> None:
    """429 for a client that keeps sending requests without the token (not logged one by one)."""
    message = f"too many requests without the token from this address; try again in {retry_after} s"
    await _respond(scope, receive, send, 429, message, retry_after=retry_after)


def _headers(scope: Scope) -> dict[str, str]:
    return {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}


def _same_origin(headers: dict[str, str]) -> bool:
    origin = headers.get("origin")
    if origin is None:
        return False
    host = headers.get("host", "")
    return origin in (f"http://{host}", f"https://{host}")


def _client(scope: Scope) -> str:
    client = scope.get("client")
    return f"{client[0]}:{client[1]}" if client else "unknown"


def _login_page(why: str) -> str:
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>instructo: token needed</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>{_LOGIN_STYLE}</style></head>
<body><form method="get" action="/">
<h1>instructo</h1>
<p>This robot service needs its token <span class="why">({html.escape(why)})</span>. It is in the URL
<code>instructo serve</code> printed, and in <code>service-token</code> in the service's data folder.</p>
<label for="token">Token</label>
<input id="token" name="token" type="password" autocomplete="off" autofocus required>
<button type="submit">Open</button>
</form></body></html>
"""


_LOGIN_STYLE = """
body { font: 16px/1.5 system-ui, sans-serif; background: #10151c; color: #e6edf3; display: grid;
       place-items: center; min-height: 100vh; margin: 0; }
form { background: #18202a; padding: 2rem 2.5rem; border-radius: 12px; max-width: 30rem; }
input { width: 100%; box-sizing: border-box; padding: .6rem; border-radius: 6px; border: 1px solid #3a4757;
        background: #0d1117; color: inherit; font: 14px ui-monospace, monospace; }
button { margin-top: 1rem; padding: .5rem 1.2rem; border: 0; border-radius: 6px; background: #2f81f7;
         color: white; font-weight: 600; cursor: pointer; }
.why { color: #f0883e; }
"""
_LOGIN_POLICY = style_policy(_LOGIN_STYLE)
