"""The embedded graph server's watchdog: it stops the server once the server's last user is gone.

``instructo.kg.embedded`` starts it beside the server it starts, as a script on the standard
library alone (``python -S``: ready in milliseconds, no instructo import), so that a user killed
with SIGKILL, which cannot stop the server itself, leaves nothing running:

    python -S watchdog.py USERS_FILE LOCK_FILE SERVER_PID

It waits for an exclusive ``flock`` on the lease file, which the kernel grants once no user
holds a shared lease, then decides under the start/stop lock, as ``EmbeddedServer.stop()``
does: if still no one holds a lease, SIGTERM (redis shuts down as on SHUTDOWN: the append-only
file is fsynced) and wait for the server to exit; if a user came in meanwhile, wait again.
"""

from __future__ import annotations

import fcntl
import os
import signal
import sys
import time
from pathlib import Path

SHUTDOWN_TIMEOUT_S = 10.0


def _alive(pid: int) -> bool:
    """Whether ``pid`` is still a running redis-server (not gone, not a zombie, not a reused pid)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    comm, state = stat[stat.index("(") + 1 : stat.rindex(")")], stat[stat.rindex(")") + 2]
    return comm.startswith("redis-server") and state != "Z"


def _no_lease_left(users_file: str) -> bool:
    with open(users_file, "a") as probe:
        try:
            fcntl.flock(probe, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True


def watch(users_file: str, lock_file: str, server_pid: int) -> None:
    """Return once the server has exited, stopping it when no user is left."""
    while _alive(server_pid):
        with open(users_file, "a") as probe:
            fcntl.flock(probe, fcntl.LOCK_EX)  # granted once the last lease goes
            fcntl.flock(probe, fcntl.LOCK_UN)
        with open(lock_file, "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # no start or stop decides meanwhile
            if not _no_lease_left(users_file):
                continue  # a user came in between: wait for it to go too
            if _alive(server_pid):
                os.kill(server_pid, signal.SIGTERM)
            deadline = time.monotonic() + SHUTDOWN_TIMEOUT_S
            while _alive(server_pid) and time.monotonic() < deadline:
                time.sleep(0.01)
            return


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: python -S watchdog.py USERS_FILE LOCK_FILE SERVER_PID")
    watch(sys.argv[1], sys.argv[2], int(sys.argv[3]))
