"""The end-of-run check finds what the run started, wherever it was reparented, and only that."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from . import leftovers


def test_a_detached_grandchild_of_the_run_is_found_and_killed() -> None:
    run = os.environ[leftovers.MARK]
    # a child that starts a detached grandchild (its own session, like the embedded graph server) and exits
    starter = (
        "import subprocess, sys; print(subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'], "
        "start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).pid)"
    )
    grandchild = int(subprocess.run([sys.executable, "-c", starter], capture_output=True, text=True, check=True).stdout)
    try:
        found = leftovers.marked_processes(run)
        assert grandchild in [p.pid for p in found]
        assert "time.sleep(60)" in next(p.command for p in found if p.pid == grandchild)
    finally:
        leftovers.kill([leftovers.Leftover(grandchild, "")])
    deadline = time.monotonic() + 5
    while grandchild in [p.pid for p in leftovers.marked_processes(run)] and time.monotonic() < deadline:
        time.sleep(0.05)
    assert grandchild not in [p.pid for p in leftovers.wait_for_leftovers(run, None, 0)]


def test_a_process_working_in_the_runs_folder_is_the_runs_without_the_mark(tmp_path: Path) -> None:
    """Like redis, which overwrites its environment's memory with its process title."""
    env = {k: v for k, v in os.environ.items() if k != leftovers.MARK}
    process = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], cwd=tmp_path / "..", env=env)
    try:
        run = os.environ[leftovers.MARK]
        assert process.pid not in [p.pid for p in leftovers.marked_processes(run)]
        assert process.pid in [p.pid for p in leftovers.marked_processes(run, tmp_path.parent)]
        assert process.pid not in [p.pid for p in leftovers.marked_processes(run, tmp_path)]  # works above it
    finally:
        process.kill()
        process.wait()


def test_processes_of_another_run_are_not_this_runs() -> None:
    other = subprocess.Popen(
        [sys.executable, "-c", "import time; time.sleep(60)"], env={**os.environ, leftovers.MARK: "another-run"}
    )
    try:
        assert other.pid not in [p.pid for p in leftovers.marked_processes(os.environ[leftovers.MARK])]
        assert other.pid in [p.pid for p in leftovers.marked_processes("another-run")]
    finally:
        other.kill()
        other.wait()
