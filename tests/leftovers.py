"""Which processes a test run started are still running: found by a mark in their environment.

The run puts ``INSTRUCTO_TEST_RUN=<id>`` in its own environment at start; every process it starts
inherits it (children, grandchildren, and daemons that left their parent, such as an embedded
graph server whose starter was killed), so ``/proc/<pid>/environ`` finds them all at the end,
whoever their parent is now. A process started with an environment of its own that drops the
mark escapes this check.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

MARK = "INSTRUCTO_TEST_RUN"


@dataclass(frozen=True)
class Leftover:
    pid: int
    command: str

    def __str__(self) -> str:
        return f"pid {self.pid}: {self.command}"


def mark_this_run() -> str:
    """A fresh mark for this run (replacing one inherited from an outer run), in os.environ."""
    run = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
    os.environ[MARK] = run
    return run


def marked_processes(run: str, proc: Path = Path("/proc")) -> list[Leftover]:
    """Live processes (zombies excluded) other than this one whose environment carries ``run``."""
    needle = f"{MARK}={run}".encode()
    found: list[Leftover] = []
    for entry in proc.iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if needle not in (entry / "environ").read_bytes().split(b"\0"):
                continue
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
        except (FileNotFoundError, PermissionError, ProcessLookupError, IndexError):
            continue  # gone meanwhile, or another user's
        if state != "Z":
            found.append(Leftover(int(entry.name), command or f"[{entry.name}]"))
    return sorted(found, key=lambda p: p.pid)


def wait_for_leftovers(run: str, grace: float) -> list[Leftover]:
    """The marked processes still alive after up to ``grace`` seconds of waiting for them to exit."""
    deadline = time.monotonic() + grace
    while (alive := marked_processes(run)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return alive


def kill(leftovers: list[Leftover]) -> None:
    """End the given processes (each by its id: they are this run's own)."""
    for process in leftovers:
        with contextlib.suppress(ProcessLookupError):
            os.kill(process.pid, signal.SIGKILL)
