"""Services for the tests: the app in a thread of this process (fast, around any Session), or
``instructo serve`` in a process of its own (the real thing: killable, restartable)."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import uvicorn

from instructo.api.session import Session
from instructo.server import create_app

TOKEN = "test-token-0123456789abcdef"
_URL = re.compile(r"page:\s+(http://\S+?)/\?token=(\S+)")


def _bind() -> socket.socket:
    """A loopback listener; ``bind_listener`` of the service says why the protocol is spelled out."""
    from instructo.server.service import bind_listener

    return bind_listener("127.0.0.1", 0)


class ThreadService:
    """``create_app(session)`` served by uvicorn on a free loopback port, in a thread."""

    def __init__(self, session: Session, token: str = TOKEN) -> None:
        self.session, self.token = session, token
        self.app = create_app(session, token=token, poll_interval=0.05)
        self._socket = _bind()
        self.url = f"http://127.0.0.1:{self._socket.getsockname()[1]}"
        self._server = uvicorn.Server(uvicorn.Config(self.app, log_level="warning", lifespan="on"))
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [self._socket]}, daemon=True)

    def __enter__(self) -> ThreadService:
        self._thread.start()
        deadline = time.monotonic() + 10
        while not self._server.started:
            if time.monotonic() > deadline or not self._thread.is_alive():
                raise RuntimeError("the service thread did not start")
            time.sleep(0.01)
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.should_exit = True
        self._thread.join(10)
        self._socket.close()

    def client(self, token: str | None = None) -> httpx.Client:
        return httpx.Client(base_url=self.url, headers={"Authorization": f"Bearer {token or self.token}"}, timeout=30)


class ProcessService:
    """A service process; ``command`` prints the banner of ``instructo serve`` (URL and token)."""

    def __init__(self, command: list[str], data_dir: Path, env: dict[str, str] | None = None) -> None:
        self.command, self.data_dir = command, data_dir
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.process: subprocess.Popen[str] | None = None
        self.url = self.token = ""
        self.output: list[str] = []
        self._drainer: threading.Thread | None = None

    def start(self, timeout: float = 120.0) -> ProcessService:
        self.output = []
        self.process = subprocess.Popen(
            self.command,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=self.env,
            start_new_session=True,
        )
        deadline = time.monotonic() + timeout
        assert self.process.stdout is not None
        while time.monotonic() < deadline:
            line = self.process.stdout.readline()
            if not line:
                self._reap()
                raise RuntimeError("the service exited while starting:\n" + "".join(self.output))
            self.output.append(line)
            match = _URL.search(line)
            if match:
                self.url, self.token = match.group(1), match.group(2)
                self._drainer = threading.Thread(target=self._drain, daemon=True)
                self._drainer.start()
                self._wait_until_answering(deadline)
                return self
        raise RuntimeError("the service did not start in time:\n" + "".join(self.output))

    def _drain(self) -> None:
        assert self.process is not None and self.process.stdout is not None
        for line in self.process.stdout:
            self.output.append(line)

    def _wait_until_answering(self, deadline: float) -> None:
        with self.client() as client:
            while time.monotonic() < deadline:
                try:
                    if client.get("/api/info").status_code == 200:
                        return
                except httpx.TransportError:
                    pass
                time.sleep(0.05)
        raise RuntimeError("the service printed its URL but does not answer")

    def client(self, token: str | None = None, **options: Any) -> httpx.Client:
        return httpx.Client(
            base_url=self.url, headers={"Authorization": f"Bearer {token or self.token}"}, timeout=30, **options
        )

    def kill(self) -> None:
        """SIGKILL: no clean-up of any kind."""
        assert self.process is not None
        self.process.send_signal(signal.SIGKILL)
        self._reap()

    def stop(self) -> None:
        """SIGTERM, as Ctrl-C or a service manager would: the service shuts down cleanly."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()
        self._reap()

    def _reap(self) -> None:
        if self.process is None:
            return
        self.process.wait(30)
        if self._drainer is not None:
            self._drainer.join(10)
            self._drainer = None
        if self.process.stdout is not None:
            self.process.stdout.close()


def serve_command(data_dir: Path, *extra: str) -> list[str]:
    """``instructo serve`` on a free port, through this interpreter."""
    return [sys.executable, "-m", "instructo.cli", "serve", "--port", "0", "--data-dir", str(data_dir), *extra]


def stop_graph_server(data_dir: Path) -> None:
    """The embedded graph server outlives a killed service (by design); end it after a test."""
    pid_file = data_dir / "falkordb.pid"
    try:
        pid = int(pid_file.read_text())
    except (FileNotFoundError, ValueError):
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.05)
