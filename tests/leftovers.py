"""Which processes a test run started are still running, whoever their parent is now.

Two marks find them at the end, in ``/proc``: the run puts ``INSTRUCTO_TEST_RUN=<id>`` in its own
environment at start, and every process it starts inherits it (children, grandchildren, daemons
that left their parent); and a process working in the run's temporary folder, or naming it on
its command line, is the run's too. The second catches an embedded graph server whose starter
was killed: redis rewrites the memory of its environment for its process title, but works in
its data folder. A process with neither mark (its own environment, and a folder elsewhere)
escapes this check.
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


def runs(pid: int) -> bool:
    """Whether process ``pid`` is alive: a zombie has exited (reaping it is its parent's business)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False


def mark_this_run() -> str:
    """A fresh mark for this run (replacing one inherited from an outer run), in os.environ."""
    run = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
    os.environ[MARK] = run
    return run


def marked_processes(run: str, folder: Path | None = None, proc: Path = Path("/proc")) -> list[Leftover]:
    """Live processes (zombies excluded) other than this one whose environment carries ``run``, or
    that work in ``folder`` (or below it) or name it on their command line."""
    needle = f"{MARK}={run}".encode()
    inside = str(folder.resolve()) if folder is not None else None
    found: list[Leftover] = []
    for entry in proc.iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
            marked = needle in (entry / "environ").read_bytes().split(b"\0")
            if not marked and inside is not None:
                cwd = os.readlink(entry / "cwd")
                marked = cwd == inside or cwd.startswith(inside + os.sep) or inside in command
            if not marked:
                continue
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            state, parent = fields[0], int(fields[1])
        except (FileNotFoundError, PermissionError, ProcessLookupError, IndexError, ValueError):
            continue  # gone meanwhile, or another user's
        if parent == os.getpid() and "multiprocessing.resource_tracker" in command:
            continue  # this process's own multiprocessing helper: it exits with this process, by design
        if state != "Z":
            found.append(Leftover(int(entry.name), command or f"[{entry.name}]"))
    return sorted(found, key=lambda p: p.pid)


def wait_for_leftovers(run: str, folder: Path | None, grace: float) -> list[Leftover]:
    """The marked processes still alive after up to ``grace`` seconds of waiting for them to exit."""
    deadline = time.monotonic() + grace
    while (alive := marked_processes(run, folder)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return alive


def kill(leftovers: list[Leftover]) -> None:
    """End the given processes (each by its id: they are this run's own)."""
    for process in leftovers:
        with contextlib.suppress(ProcessLookupError):
            os.kill(process.pid, signal.SIGKILL)
