"""Nodes as real subprocesses (``instructo ros2-twin``, ``perception-node``, ``camera-publisher``) for the
ROS 2 tests."""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from instructo.robot.twin.panda_model import default_cache_dir

INSTRUCTO = Path(sys.executable).with_name("instructo")


class InstructoNode:
    """``instructo COMMAND --namespace NS ...`` in a subprocess of its own, in this run's ROS domain; ready
    once it prints a line starting with ``ready``."""

    def __init__(self, command: str, ready: str, namespace: str, *args: str, timeout: float = 60.0) -> None:
        self.namespace = namespace
        env = dict(os.environ, INSTRUCTO_CACHE=str(default_cache_dir()), PYTHONUNBUFFERED="1")
        self.process = subprocess.Popen(
            [str(INSTRUCTO), command, "--namespace", namespace, *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.lines: list[str] = []
        self._lines: queue.SimpleQueue[str | None] = queue.SimpleQueue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self._lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                self.kill()
                raise TimeoutError(f"{command} did not start in {timeout} s: {self.output}") from None
            if line is None:
                raise RuntimeError(f"{command} exited with {self.process.wait()}: {self.output}")
            if line.startswith(ready):
                return

    def _read(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:
            self.lines.append(line)
            self._lines.put(line)
        self._lines.put(None)

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 20.0) -> int:
        """Signal the node and wait for it to exit; its exit code."""
        if self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
        return self._reap()

    def kill(self) -> int:
        """SIGKILL: the node gets no chance to shut down."""
        if self.process.poll() is None:
            self.process.kill()
        return self._reap()

    def _reap(self) -> int:
        code = self.process.wait()
        self._reader.join(5)
        if self.process.stdout is not None:
            self.process.stdout.close()
        return code


class TwinNode(InstructoNode):
    """``instructo ros2-twin --namespace NS``."""

    def __init__(self, namespace: str, *args: str, timeout: float = 60.0) -> None:
        super().__init__("ros2-twin", "Serving the twin", namespace, *args, timeout=timeout)
