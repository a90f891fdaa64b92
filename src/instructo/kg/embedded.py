"""The embedded graph server: FalkorDB from PyPI ``falkordb-bin``, started by instructo itself.

It listens on a unix socket in the data folder (no TCP port), keeps an
append-only file there (``appendonly yes``), and is shared: a second process
pointing at the same data folder reuses the running server instead of
starting another.

Who owns it: every user holds a lease on it, and the last user to let go stops it. A lease is
a shared ``flock`` on ``falkordb.users`` in the data folder, taken by ``start()`` and let go by
``stop()``; the kernel lets go of it too when its process dies, even by SIGKILL. ``stop()``
then tries for the lock exclusively: if it gets it, no other user is left, and it shuts the
server down (``SHUTDOWN``: the append-only file is fsynced), whether or not this process started
it. A user that dies without ``stop()`` (``kill -9``) cannot do that, so beside the server runs
its watchdog (``kg/watchdog.py``), a small process that waits for the exclusive lock, that is
for the last lease to go, and then shuts the server down the same way: nothing outlives its
users by more than a moment. ``falkordb.lock`` serialises
starting, stopping and the watchdog's decision, so a process starting meanwhile either reuses
the server or starts a new one.

    user A: start() ──lease (shared flock)──┐
    user B: start() ──lease (shared flock)──┤ falkordb.users
    watchdog: flock(EXCLUSIVE) blocks ──────┘ ... granted once no lease is left
              └─ under falkordb.lock: still no lease? SIGTERM (a clean shutdown), exit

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
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

import redis
import redis.exceptions
from redis.backoff import NoBackoff
from redis.retry import Retry

from instructo.errors import GraphUnavailableError

_MAX_UNIX_SOCKET_PATH = 100
_WATCHDOG = Path(__file__).with_name("watchdog.py")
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
        self.owned = False  # this object started the server process
        self._process: subprocess.Popen[bytes] | None = None
        self._lease: TextIO | None = None

    @property
    def log_path(self) -> Path:
        return self.data_dir / "falkordb.log"

    def start(self, timeout: float = 20.0) -> EmbeddedServer:
        """Reuse the server already serving this data folder, or start one and wait until ready."""
        self.data_dir.mkdir(parents=True, exist_ok=True)
        with _locked(self._lock_path):
            if self._lease is None:
                self._lease = open(self.users_path, "a")  # noqa: SIM115 (held until stop())
                fcntl.flock(self._lease, fcntl.LOCK_SH)
            try:
                if self._answers():
                    self._wait_until_ready(timeout)
                    return self
                with contextlib.suppress(FileNotFoundError):
                    self.socket_path.unlink()  # stale: left by a server that died
                self._process = self._spawn()
                self.owned = True
                self._wait_until_ready(timeout)
                self._spawn_watchdog()
            except BaseException:
                self._release()
                raise
        return self

    @property
    def _lock_path(self) -> Path:
        """Serialises starting, stopping and the watchdog's decision."""
        return self.data_dir / "falkordb.lock"

    @property
    def users_path(self) -> Path:
        """The lease file: every user of the server holds a shared lock on it."""
        return self.data_dir / "falkordb.users"

    def stop(self, timeout: float = 10.0, *, wait: bool = False) -> None:
        """Let go of this user's lease; if it was the last one, shut the server down cleanly (AOF fsynced).

        Returns once the server stopped serving (its socket is gone); the process itself may
        take a moment more to exit (a child of this process is reaped in the background), unless
        ``wait``: then a server this object started is waited for (a test run that leaves no process).
        """
        if self._lease is None:
            return
        with _locked(self._lock_path):
            last = self._last_user()
            if last:
                self._shut_down(timeout)
            self._release()
        process, self._process = self._process, None
        self.owned = False
        if process is not None and wait and last:
            try:
                process.wait(timeout)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        elif process is not None:  # reap it whenever it exits, now or when the last user stops it
            threading.Thread(target=process.wait, name="falkordb-reaper", daemon=True).start()

    def in_use(self) -> bool:
        """Whether any process (this one included) holds a lease on the server."""
        try:
            probe = open(self.users_path)  # noqa: SIM115 (closed below)
        except FileNotFoundError:
            return False
        with probe:
            try:
                fcntl.flock(probe, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return True
            return False

    def pid(self) -> int | None:
        """The running server's process id, from its pid file."""
        try:
            return int((self.data_dir / "falkordb.pid").read_text())
        except (FileNotFoundError, ValueError):
            return None

    # --- internals -------------------------------------------------------------------------

    def _last_user(self) -> bool:
        """Whether no one but this object holds a lease (its own becomes exclusive, or is lost: it is leaving)."""
        assert self._lease is not None
        try:
            fcntl.flock(self._lease, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True

    def _release(self) -> None:
        if self._lease is not None:
            self._lease.close()  # closing the file lets go of its lock
            self._lease = None

    def _shut_down(self, timeout: float) -> None:
        """Stop the server, whoever started it: SHUTDOWN over its socket, SIGTERM by its pid file if need be."""
        if not self.socket_path.is_socket():
            return
        no_retry = Retry(NoBackoff(), 0)
        client = redis.Redis(unix_socket_path=str(self.socket_path), socket_timeout=timeout, retry=no_retry)
        try:
            client.shutdown()  # fsyncs the append-only file (no RDB: save "")
        except redis.exceptions.ConnectionError:
            pass  # it went away while answering: the usual end of SHUTDOWN
        except redis.exceptions.RedisError:
            pid = self.pid()
            if pid is not None:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGTERM)
        finally:
            client.close()
        deadline = time.monotonic() + timeout
        while self.socket_path.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        if self.socket_path.exists() and self._process is not None and self._process.poll() is None:
            self._process.kill()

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

    def _spawn_watchdog(self) -> None:
        """Start the process that shuts the server down once its last user is gone (see the module's docstring)."""
        try:
            with open(self.data_dir / "falkordb-watchdog.log", "ab") as log:
                assert self._process is not None
                command = [sys.executable, "-S", str(_WATCHDOG), str(self.users_path), str(self._lock_path)]
                watchdog = subprocess.Popen(
                    [*command, str(self._process.pid)],
                    stdin=subprocess.DEVNULL,
                    stdout=subprocess.DEVNULL,
                    stderr=log,
                    start_new_session=True,  # outlives the user that started it: that is its job
                    close_fds=True,  # it must not inherit this process's lease
                )
        except OSError as exc:
            self._shut_down(10.0)
            raise GraphUnavailableError(f"could not start the embedded graph server's watchdog: {exc}") from exc
        threading.Thread(target=watchdog.wait, name="falkordb-watchdog-reaper", daemon=True).start()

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

