"""Undo history: a snapshot of the robot and scene taken before each task, newest last.

Snapshots are opaque (``Robot.snapshot``) and live in memory only, so undo reaches back to
the tasks this controller ran, at most ``depth`` of them.
"""

from __future__ import annotations

import collections
from typing import Any

from instructo.errors import ValidationError
from instructo.kg.records import TaskRecord
from instructo.robot.interface import Robot

NOTHING_TO_UNDO = "nothing to undo: no robot task ran since this controller started (snapshots live in memory)"


class UndoHistory:
    """Snapshots before each task the robot ran, to restore the scene as it was."""

    def __init__(self, robot: Robot, depth: int = 50) -> None:
        self.robot = robot
        self._entries: collections.deque[tuple[TaskRecord, Any]] = collections.deque(maxlen=depth)
        self._pending: tuple[TaskRecord, Any] | None = None

    def __len__(self) -> int:
        return len(self._entries)

    def before(self, task: TaskRecord) -> None:
        """Snapshot the robot and scene as ``task`` is about to run."""
        self._pending = (task, self.robot.snapshot())

    def after(self, task: TaskRecord) -> None:
        """``task`` ended (however it ended): its snapshot becomes the newest to undo."""
        if self._pending is not None and self._pending[0].element_id == task.element_id:
            self._entries.append(self._pending)
        self._pending = None

    def undo(self) -> TaskRecord:
        """Restore the snapshot taken before the newest task and forget it; that task.

        Raises ValidationError when there is nothing to undo."""
        if not self._entries:
            raise ValidationError(NOTHING_TO_UNDO)
        task, snapshot = self._entries.pop()
        self.robot.restore(snapshot)
        return task
