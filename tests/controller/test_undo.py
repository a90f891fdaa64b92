"""Undo history: snapshots before each task, restored newest first, bounded in depth."""

from __future__ import annotations

import pytest

from instructo.controller.undo import UndoHistory, Undone
from instructo.errors import RobotError, ValidationError
from instructo.geometry import Pose
from instructo.kg.records import TaskRecord, TaskStatus

from ..fakes import FakeRobot


def task(seq: int) -> TaskRecord:
    return TaskRecord(seq, seq, "move_hand", f"move_hand({seq})", "panda", {}, (), TaskStatus.RUNNING, "", 0.0, "")


def run(robot: FakeRobot, history: UndoHistory, record: TaskRecord, z: float) -> None:
    history.before(record)
    robot.tip = Pose((0.4, 0.0, z))  # what the task did
    history.after(record)


def test_undo_restores_before_the_newest_task_then_the_one_before():
    robot = FakeRobot()
    history = UndoHistory(robot)
    start = robot.snapshot()
    run(robot, history, task(1), 0.2)
    after_first = robot.snapshot()
    run(robot, history, task(2), 0.1)
    assert history.undo().seq == 2 and robot.snapshot() == after_first
    assert history.undo().seq == 1 and robot.snapshot() == start
    with pytest.raises(ValidationError, match="nothing to undo"):
        history.undo()


def test_only_the_last_depth_tasks_can_be_undone():
    robot = FakeRobot()
    history = UndoHistory(robot, depth=2)
    for seq in (1, 2, 3):
        run(robot, history, task(seq), 0.1 * seq)
    assert len(history) == 2
    assert [history.undo().seq, history.undo().seq] == [3, 2]


def test_a_task_that_never_took_a_snapshot_adds_nothing():
    robot = FakeRobot()
    history = UndoHistory(robot)
    history.before(task(1))
    history.after(task(2))  # a different task ended (its set-up failed before its snapshot)
    history.after(task(1))  # the pending snapshot was dropped with it
    assert len(history) == 0


def test_snapshots_kept_on_disk_undo_after_a_restart_newest_first(tmp_path):
    robot = FakeRobot()
    history = UndoHistory(robot, folder=tmp_path)
    start = robot.snapshot()
    run(robot, history, task(1), 0.2)
    after_first = robot.snapshot()
    run(robot, history, task(2), 0.1)
    fresh = FakeRobot()  # another process: nothing in memory
    restarted = UndoHistory(fresh, folder=tmp_path)
    assert len(restarted) == 2
    assert restarted.undo() == Undone(2, 2, "move_hand(2)") and fresh.snapshot() == after_first
    assert restarted.undo().seq == 1 and fresh.snapshot() == start
    with pytest.raises(ValidationError, match="nothing to undo"):
        restarted.undo()
    assert len(UndoHistory(robot, folder=tmp_path)) == 0  # undone ones are gone from disk too


def test_the_folder_keeps_only_the_newest_depth_snapshots(tmp_path):
    robot = FakeRobot()
    history = UndoHistory(robot, depth=2, folder=tmp_path)
    for seq in (1, 2, 3):
        run(robot, history, task(seq), 0.1 * seq)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "000000000002.json",
        "000000000002.snapshot",
        "000000000003.json",
        "000000000003.snapshot",
    ]
    assert [e.seq for e in (UndoHistory(robot, depth=2, folder=tmp_path).undo(),)] == [3]


def test_an_unreadable_snapshot_is_dropped_with_a_reason_and_the_one_before_still_undoes(tmp_path):
    robot = FakeRobot()
    history = UndoHistory(robot, folder=tmp_path)
    start = robot.snapshot()
    run(robot, history, task(1), 0.2)
    run(robot, history, task(2), 0.1)
    (tmp_path / "000000000002.snapshot").write_bytes(b"not a snapshot")
    restarted = UndoHistory(FakeRobot(), folder=tmp_path)
    with pytest.raises(RobotError, match="unreadable"):
        restarted.undo()
    assert restarted.undo().seq == 1 and restarted.robot.snapshot() == start
