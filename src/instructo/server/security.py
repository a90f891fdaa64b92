"""What the service asks of browsers: security headers on every answer, and only known ``Host`` names.

Headers, on every HTTP answer (the page, the API, errors, the token form):

- ``Content-Security-Policy``: the page runs only its own scripts and styles (``'self'``), talks
  only to this service (HTTP and WebSocket), and may not be framed (``frame-ancestors 'none'``);
- ``X-Frame-Options: DENY`` for browsers that predate ``frame-ancestors``;
- ``X-Content-Type-Options: nosniff``, ``Referrer-Policy: no-referrer``, and
  ``Cross-Origin-Resource-Policy: same-origin`` (another site may not even embed a frame image).

The ``Host`` check stops DNS rebinding: a page on ``attacker.example`` whose name is made to
resolve to 127.0.0.1 reaches the service with ``Host: attacker.example:8765`` and is refused with
421. Bound to loopback, the service answers only ``localhost``, ``127.0.0.1`` and ``[::1]`` with
its own port; bound to another address, also any IP address (a literal address cannot be
rebound). ``instructo serve --allow-host NAME`` (repeatable) adds names: ``robot.lan`` (with the
service's port, or none) or ``robot.lan:8443`` (exactly that port, e.g. behind a proxy).
"""

from __future__ import annotations

import base64
import hashlib
import ipaddress
import json
import logging
from collections.abc import Iterable
from dataclasses import dataclass

from instructo.errors import ValidationError
from instructo.server.asgi import ASGIApp, Message, Receive, Scope, Send, refuse
from instructo.server.logs import RefusalLimiter, client_address, printable

log = logging.getLogger("instructo.server")

PAGE_POLICY = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
    "connect-src 'self'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'"
)
HEADERS: tuple[tuple[bytes, bytes], ...] = (
    (b"x-frame-options", b"DENY"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"cross-origin-resource-policy", b"same-origin"),
)
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "[::1]")
MISDIRECTED = 421


def style_policy(style: str) -> str:
    """The policy of a page with no script whose only style is the inline ``<style>`` block ``style``."""
    digest = base64.b64encode(hashlib.sha256(style.encode()).digest()).decode()
    return (
        f"default-src 'none'; style-src 'sha256-{digest}'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'"
    )


@dataclass(frozen=True)
class HostRule:
    """Which ``Host`` headers the service answers."""

    loopback_only: bool
    names: frozenset[str]  # lower case, without a port: accepted with the service's port or none
    exact: frozenset[str]  # lower case name:port, accepted as they are

    @classmethod
    def for_binding(cls, bind_host: str, allow: Iterable[str] = ()) -> HostRule:
        names: set[str] = set(LOOPBACK_NAMES)
        exact: set[str] = set()
        for given in allow:
            name = check_host_name(given)
            (exact if _split(name)[1] is not None else names).add(name)
        return cls(_is_loopback(bind_host), frozenset(names), frozenset(exact))

    def accepts(self, host: str, port: int) -> bool:
        host = host.strip().lower()
        if host in self.exact:
            return True
        name, given_port = _split(host)
        if name is None or (given_port is not None and given_port != port):
            return False
        if name in self.names:
            return True
        return not self.loopback_only and _is_ip_literal(name)


def check_host_name(value: str) -> str:
    """An ``--allow-host`` value: a host name or address, with an optional port."""
    name, port = _split(value.strip().lower())
    if name is None or not name or any(c in name for c in "/@?#") or (port is not None and not 0 < port < 65536):
        raise ValidationError(
            f"--allow-host takes a host name, optionally with a port (robot.lan, robot.lan:8443), got {value!r}"
        )
    return value.strip().lower()


class SecurityMiddleware:
    """Refuses unknown ``Host`` names (421) and adds the security headers to every HTTP answer."""

    def __init__(self, app: ASGIApp, rule: HostRule, limiter: RefusalLimiter) -> None:
        self.app, self.rule, self.limiter = app, rule, limiter

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        host = next((v.decode("latin-1") for k, v in scope.get("headers", []) if k.lower() == b"host"), None)
        port = (scope.get("server") or ("", 0))[1]
        if host is None or not self.rule.accepts(host, port):
            address = client_address(scope)
            if self.limiter.allow(address):
                log.warning(
                    "refused %s %s from %s: Host %s is not this service's%s",
                    scope.get("method", "WEBSOCKET"),
                    printable(scope.get("path", "")),
                    address,
                    printable(host if host is not None else "(none)"),
                    self.limiter.suppressed_note(address),
                )
            await _misdirected(scope, receive, send, host)
            return
        await self.app(scope, receive, _with_headers(send))


def _with_headers(send: Send) -> Send:
    async def sending(message: Message) -> None:
        if message["type"] in ("http.response.start", "websocket.http.response.start"):
            headers = list(message.get("headers", []))
            present = {k.lower() for k, _ in headers}
            if b"content-security-policy" not in present:
                headers.append((b"content-security-policy", PAGE_POLICY.encode()))
            headers.extend(h for h in HEADERS if h[0] not in present)
            message = {**message, "headers": headers}
        await send(message)

    return sending


async def _misdirected(scope: Scope, receive: Receive, send: Send, host: str | None) -> None:
    shown = printable(host, 80) if host is not None else "none"
    message = (
        f"this instructo service does not answer to the Host {shown!r}: open it as http://127.0.0.1:<port>/ "
        "or http://localhost:<port>/, or start it with --allow-host NAME"
    )
    body = json.dumps({"error": "MisdirectedRequest", "message": message}).encode()
    headers = [
        (b"content-type", b"application/json"),
        (b"content-length", str(len(body)).encode()),
        (b"content-security-policy", PAGE_POLICY.encode()),
        *HEADERS,
    ]
    await refuse(scope, receive, send, MISDIRECTED, headers, body, message)


def _split(host: str) -> tuple[str | None, int | None]:
    """``name[:port]`` or ``[v6][:port]`` as (name, port); (None, None) if it is not that."""
    if host.startswith("["):
        end = host.find("]")
        if end < 0:
            return None, None
        name, rest = host[: end + 1], host[end + 1 :]
        if not rest:
            return name, None
        if not rest.startswith(":") or not rest[1:].isdigit():
            return None, None
        return name, int(rest[1:])
    name, colon, port = host.partition(":")
    if not colon:
        return name, None
    if not port.isdigit() or ":" in port:
        return None, None
    return name, int(port)


def _is_ip_literal(name: str) -> bool:
    try:
        ipaddress.ip_address(name[1:-1] if name.startswith("[") else name)
    except ValueError:
        return False
    return True


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"
