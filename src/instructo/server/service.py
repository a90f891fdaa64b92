"""``serve()``: the robot side in one process: graph, twin, task controller, and the HTTP service."""

from __future__ import annotations

import contextlib
import ipaddress
import logging
import signal
import socket
import sys
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, TextIO

from instructo.api.session import Session
from instructo.errors import ValidationError
from instructo.kg.connect import default_data_dir
from instructo.server.auth import TOKEN_FILE, load_or_create_token
from instructo.server.security import HostRule

log = logging.getLogger("instructo.server")

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765


def serve(
    *,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    data_dir: str | Path | None = None,
    token: str | None = None,
    graph: str | None = None,
    robot: Any = "twin",
    realtime: float | None = None,
    meshcat: bool = False,
    scene: str | Path | None = None,
    allow_hosts: Sequence[str] = (),
    world: str = "auto",
    out: TextIO | None = None,
) -> None:
    """Run the service until interrupted (Ctrl-C or SIGTERM), then close the session.

    Binds ``host`` (loopback by default: ``0.0.0.0`` opens it to the network, deliberately).
    ``port`` 0 picks a free one; the address is printed either way. ``allow_hosts``: Host names
    answered besides localhost and the addresses (``instructo.server.security``)."""
    out = out or sys.stdout
    import uvicorn

    from instructo.server.app import create_app

    data = Path(data_dir) if data_dir is not None else default_data_dir()
    given = token is not None
    token, created = load_or_create_token(data, token)
    rule = HostRule.for_binding(host, allow_hosts)  # checked before anything starts
    listener = bind_listener(host, port)
    try:
        session = Session(
            data,
            graph,
            robot=robot,
            realtime=realtime,
            meshcat=meshcat,
            scene=scene,
            source="service",
            echo=False,
            world=world,
        )
    except BaseException:
        listener.close()
        raise
    try:
        app = create_app(session, token=token, hosts=rule)
        bound_port = listener.getsockname()[1]
        origin = (
            "given with --token" if given else f"{'new, ' if created else ''}kept in {data / TOKEN_FILE} (mode 0600)"
        )
        _banner(out, session, host, bound_port, token, origin)
        # No per-message deflate: compressing every stream message would cost the event loop more
        # than it saves on loopback or a LAN (and camera frames are JPEG already).
        config = uvicorn.Config(
            app,
            log_level="warning",
            access_log=False,
            lifespan="on",
            ws_ping_interval=20,
            ws_per_message_deflate=False,
        )
        with _terminate_cleanly():
            uvicorn.Server(config).run(sockets=[listener])
    finally:
        listener.close()
        session.close()  # the controller, the twin, and the graph server if this is its last user


class _TerminatedError(Exception):
    """SIGTERM arrived (and uvicorn has shut down): close the session, then exit."""


@contextlib.contextmanager
def _terminate_cleanly() -> Iterator[None]:
    """uvicorn shuts down on SIGTERM, then raises the signal again with the handler it found; by
    default that ends the process at once, before ``serve`` closes its session (which would leave
    the embedded graph server running, orphaned). Here that handler raises ``_TerminatedError`` instead."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminated(signum: int, frame: object) -> None:
        raise _TerminatedError

    previous = signal.signal(signal.SIGTERM, terminated)
    try:
        yield
    except _TerminatedError:
        log.info("stopped by SIGTERM")
    finally:
        signal.signal(signal.SIGTERM, previous)


def bind_listener(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` for uvicorn."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValidationError(f"port must be a number from 0 to 65535, got {port!r}")
    try:
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        # proto IPPROTO_TCP, not 0: asyncio only sets TCP_NODELAY on the connections of a socket
        # that says it is TCP, and without it every answer waits ~40 ms for a delayed ACK.
        listener = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind((host, port))
        listener.listen(128)
    except OSError as exc:
        raise ValidationError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    listener.set_inheritable(True)
    return listener


def _banner(out: TextIO, session: Session, host: str, port: int, token: str, origin: str) -> None:
    shown = f"[{host}]" if ":" in host else host
    base = f"http://{shown}:{port}"
    parts = session.local.parts
    robot = type(parts.robot).__name__ if parts.robot is not None else "no robot here"
    lines = [
        f"instructo serves {session.agent} ({robot}) on {base}/, graph {parts.store.location}",
        f"  page:    {base}/?token={token}",
        f"  python:  instructo.connect({base!r}, token={token!r})",
        f"  token:   {origin}",
    ]
    if session.meshcat_url:
        lines.append(f"  3-D:     {session.meshcat_url}")
    if not _is_loopback(host):
        lines.append(
            f"  warning: listening on {host}: anyone who can reach this machine and has the token can move the robot"
        )
    print("\n".join(lines), file=out, flush=True)


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"
