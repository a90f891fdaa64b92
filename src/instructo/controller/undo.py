"""Undo history: a snapshot of the robot and scene taken before each task, newest last.

Snapshots are opaque (``Robot.snapshot``). In memory they restore exactly; with a ``folder``
(``<data_dir>/undo/<agent>/``) each is also written there as the task starts
(``Robot.encode_snapshot``), so undo reaches back past a restart of the session or the service.
The write runs on a thread of its own while the task starts (it is off the path from a new task
to its first tick) and is waited for when the task ends, and before anything reads the folder.
At most ``depth`` are kept, in memory and on disk; the oldest are pruned.

    <folder>/000000000042.snapshot   the robot's bytes for the state before task element id 42
    <folder>/000000000042.json       {"element_id", "seq", "signature"}: written last, so a file
                                     pair is whole once its .json exists
"""

from __future__ import annotations

import collections
import json
import logging
import os
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from instructo.errors import InstructoError, RobotError, ValidationError
from instructo.kg.records import TaskRecord
from instructo.robot.interface import Robot

log = logging.getLogger(__name__)

NOTHING_TO_UNDO = "nothing to undo: no robot task ran since this controller started (snapshots live in memory)"
NOTHING_KEPT = "nothing to undo: no snapshot of an earlier task is kept (the history was undone, or pruned)"


@dataclass(frozen=True)
class Undone:
    """The task whose before-state an undo restored."""

    element_id: int
    seq: int
    signature: str


class UndoHistory:
    """Snapshots before each task the robot ran, to restore the scene as it was."""

    def __init__(self, robot: Robot, depth: int = 50, folder: str | os.PathLike[str] | None = None) -> None:
        self.robot, self.depth = robot, depth
        self.folder = Path(folder) if folder is not None else None
        self._entries: collections.deque[tuple[Undone, Any]] = collections.deque(maxlen=depth)
        self._pending: tuple[Undone, Any] | None = None
        self._writer: ThreadPoolExecutor | None = None  # one thread, made at the first write
        self._writing: Future[None] | None = None  # the newest snapshot's write to the folder

    def __len__(self) -> int:
        return len(self._ids())

    def before(self, task: TaskRecord) -> None:
        """Snapshot the robot and scene as ``task`` is about to run (and start keeping it on disk)."""
        entry = Undone(task.element_id, task.seq, task.signature)
        snapshot = self.robot.snapshot()
        self._pending = (entry, snapshot)
        if self.folder is not None:
            self._written()
            if self._writer is None:
                self._writer = ThreadPoolExecutor(1, thread_name_prefix="undo-write")
            self._writing = self._writer.submit(self._keep, entry, snapshot)

    def _keep(self, entry: Undone, snapshot: Any) -> None:
        try:
            self._write(entry, snapshot)
        except (OSError, InstructoError) as exc:  # undo after a restart is lost for this task, not the task
            log.warning("could not keep the snapshot before task #%d in %s: %s", entry.seq, self.folder, exc)

    def _written(self) -> None:
        """Wait for the snapshot being written to the folder, if one is."""
        if self._writing is not None:
            self._writing.result()  # _keep raises nothing: it logs what failed
            self._writing = None

    def after(self, task: TaskRecord) -> None:
        """``task`` ended (however it ended): its snapshot becomes the newest to undo (and is on disk)."""
        self._written()
        if self._pending is not None and self._pending[0].element_id == task.element_id:
            self._entries.append(self._pending)
        self._pending = None

    def undo(self) -> Undone:
        """Restore the snapshot taken before the newest task and forget it; that task.

        The snapshot in memory if this controller took it (exact), else the one on disk.
        Raises ValidationError when there is nothing to undo."""
        ids = self._ids()
        if not ids:
            raise ValidationError(NOTHING_TO_UNDO if self.folder is None else NOTHING_KEPT)
        newest = ids[-1]
        if self._entries and self._entries[-1][0].element_id == newest:
            entry, snapshot = self._entries.pop()
        else:
            assert self.folder is not None
            entry, snapshot = self._read(newest)
        try:
            self.robot.restore(snapshot)
        except RobotError as exc:  # a snapshot of another scene, say: drop it, or every undo would fail on it
            self._forget(newest)
            raise RobotError(f"could not restore the state before task #{entry.seq} (snapshot dropped): {exc}") from exc
        self._forget(newest)
        return entry

    # --- on disk

    def _ids(self) -> list[int]:
        """Element ids of the tasks that can be undone, oldest first."""
        self._written()
        ids = {entry.element_id for entry, _ in self._entries}
        if self.folder is not None and self.folder.is_dir():
            ids |= {int(p.stem) for p in self.folder.glob("*.json") if p.stem.isdigit()}
        return sorted(ids)[-self.depth :] if self.depth > 0 else []

    def _path(self, element_id: int, suffix: str) -> Path:
        assert self.folder is not None
        return self.folder / f"{element_id:012d}{suffix}"

    def _write(self, entry: Undone, snapshot: Any) -> None:
        data = self.robot.encode_snapshot(snapshot)
        assert self.folder is not None
        self.folder.mkdir(parents=True, exist_ok=True)
        for suffix, content in ((".snapshot", data), (".json", json.dumps(entry.__dict__).encode())):
            partial = self._path(entry.element_id, suffix + ".part")
            partial.write_bytes(content)
            partial.replace(self._path(entry.element_id, suffix))
        self._prune()

    def _read(self, element_id: int) -> tuple[Undone, Any]:
        try:
            entry = Undone(**json.loads(self._path(element_id, ".json").read_text()))
            snapshot = self.robot.decode_snapshot(self._path(element_id, ".snapshot").read_bytes())
        except (OSError, ValueError, TypeError, RobotError) as exc:
            self._forget(element_id)
            raise RobotError(f"the snapshot kept for undo in {self.folder} is unreadable (dropped): {exc}") from exc
        return entry, snapshot

    def _forget(self, element_id: int) -> None:
        self._entries = collections.deque((e for e in self._entries if e[0].element_id != element_id), self.depth)
        if self.folder is not None:
            for suffix in (".json", ".snapshot"):
                self._path(element_id, suffix).unlink(missing_ok=True)

    def _prune(self) -> None:
        assert self.folder is not None
        kept = sorted(int(p.stem) for p in self.folder.glob("*.json") if p.stem.isdigit())
        for element_id in kept[: max(0, len(kept) - self.depth)]:
            self._forget(element_id)
