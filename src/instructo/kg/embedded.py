"""The embedded graph server: FalkorDB from PyPI ``falkordb-bin``, started by instructo itself.

It listens on a unix socket in the data folder (no TCP port), keeps an
append-only file there (``appendonly yes``), and is shared: a second process
pointing at the same data folder reuses the running server instead of
starting another. The process that started it stops it on ``stop()``; if that
process is killed the server keeps running and the next start reuses it.

Durability: with ``fsync="everysec"`` (default) every acknowledged write
survives a crash or SIGKILL of the client and of the server (redis writes the
append-only file before it replies; tested), and at most the last second is at
risk if the machine itself loses power. ``fsync="always"`` closes that gap too,
for about 0.3 ms more per write (see bench/kg.py). ``INSTRUCTO_FSYNC`` sets it.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import redis
import redis.exceptions
from redis.backoff import NoBackoff
from redis.retry import Retry

from instructo.errors import GraphUnavailableError

_MAX_UNIX_SOCKET_PATH = 100
FSYNC_POLICIES = ("always", "everysec")


def socket_path_for(data_dir: Path) -> Path:
    """Where the server of ``data_dir`` listens: inside it, or in the temp folder if too long."""
    inside = data_dir / "falkordb.sock"
    if len(str(inside)) <= _MAX_UNIX_SOCKET_PATH:
        return inside
    digest = hashlib.sha1(str(data_dir).encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"instructo-{digest}.sock"


class EmbeddedServer:
    """A FalkorDB server for one data folder; ``start()`` reuses a running one."""

    def __init__(self, data_dir: str | os.PathLike[str], *, fsync: str = "everysec") -> None:
        if fsync not in FSYNC_POLICIES:
            raise ValueError(f"fsync must be one of {FSYNC_POLICIES}, not {fsync!r}")
        self.data_dir = Path(data_dir).resolve()
        self.socket_path = socket_path_for(self.data_dir)
        self.fsync = fsync
        self.owned = False
        self._process: subprocess.Popen[bytes] | None = None

    @property
    def log_path(self) -> Path:
        return self.data_dir / "falkordb.log"

    def start(self, timeout: float = 20.0) -> EmbeddedServer:
        """Reuse the server already serving this data folder, or start one and wait until ready."""
        self.data_dir.mkdir(parents=True, exist_ok=True)
        with _locked(self.data_dir / "falkordb.lock"):
            if self._answers():
                self._wait_until_ready(timeout)
                return self
            with contextlib.suppress(FileNotFoundError):
                self.socket_path.unlink()  # stale: left by a server that died
            self._process = self._spawn()
            self.owned = True
            self._wait_until_ready(timeout)
        return self

    def stop(self, timeout: float = 10.0, *, wait: bool = False) -> None:
        """Shut the server down cleanly (AOF fsynced) if this object started it.

        Returns once the server stopped serving (its socket is gone); the process itself
        may take a few more seconds to exit and is reaped in the background, unless ``wait``:
        then this returns once it has exited (a test run that must leave no process behind).
        """
        if not self.owned:
            return
        self.owned = False
        process, self._process = self._process, None
        if process is None:
            return
        process.terminate()  # SIGTERM: redis fsyncs the AOF, removes its socket, exits
        deadline = time.monotonic() + timeout
        while self.socket_path.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        if self.socket_path.exists() and process.poll() is None:
            process.kill()
        if wait:
            try:
                process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            return
        threading.Thread(target=process.wait, name="falkordb-reaper", daemon=True).start()

    def pid(self) -> int | None:
        """The running server's process id, from its pid file."""
        try:
            return int((self.data_dir / "falkordb.pid").read_text())
        except (FileNotFoundError, ValueError):
            return None

    # --- internals -------------------------------------------------------------------------

    def _answers(self) -> bool:
        """Whether a live server listens on the socket (ready, or still loading its AOF)."""
        return self._state() != "down"

    def _state(self) -> str:
        """ "down" (nothing, or a dead server's leftover socket), "loading" or "ready"."""
        if not self.socket_path.is_socket():
            return "down"
        probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            probe.settimeout(2.0)
            probe.connect(str(self.socket_path))
        except OSError:
            return "down"
        finally:
            probe.close()
        # one try, no retries: what redis made of retry=None
        client = redis.Redis(unix_socket_path=str(self.socket_path), socket_timeout=2, retry=Retry(NoBackoff(), 0))
        try:
            return "ready" if client.ping() else "down"
        except redis.exceptions.BusyLoadingError:
            return "loading"  # replaying its append-only file
        except (redis.exceptions.ConnectionError, redis.exceptions.TimeoutError, OSError):
            return "down"
        finally:
            client.close()

    def _spawn(self) -> subprocess.Popen[bytes]:
        import falkordb_bin

        config = self.data_dir / "falkordb.conf"
        config.write_text(
            "\n".join(
                [
                    "# written by instructo at each start; edit instructo.kg.embedded instead",
                    "port 0",
                    f'unixsocket "{self.socket_path}"',
                    "unixsocketperm 700",
                    f'dir "{self.data_dir}"',
                    f'pidfile "{self.data_dir / "falkordb.pid"}"',
                    f'logfile "{self.log_path}"',
                    "appendonly yes",
                    f"appendfsync {self.fsync}",
                    'save ""',
                    f'loadmodule "{falkordb_bin.get_falkordb_module()}"',
                    "",
                ]
            )
        )
        try:
            return subprocess.Popen(
                [falkordb_bin.get_redis_server(), str(config)],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,  # a Ctrl-C in the user's REPL must not kill the graph
            )
        except OSError as exc:
            raise GraphUnavailableError(f"could not start the embedded graph server: {exc}") from exc

    def _wait_until_ready(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self._process is not None and self._process.poll() is not None:
                raise GraphUnavailableError(
                    f"the embedded graph server exited with code {self._process.returncode} "
                    f"while starting in {self.data_dir}; its log {self.log_path} says:\n" + _tail(self.log_path)
                )
            if self._state() == "ready":
                return
            time.sleep(0.02)
        if self._process is not None:
            self._process.kill()
        raise GraphUnavailableError(
            f"the embedded graph server did not answer on {self.socket_path} within {timeout:.0f} s; "
            f"see {self.log_path}"
        )


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except FileNotFoundError:
        return "(no log written)"
