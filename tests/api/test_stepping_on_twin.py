"""Watching and stepping on the real Drake twin and a real graph: pause, resume, step, breakpoints,
and the tree's recording of a task."""

from __future__ import annotations

import threading
import time

import pytest

from instructo import Session, ValidationError
from instructo.api.results import TaskResult
from instructo.kg import TaskStatus

MOVES = ([0, 0, 4], [0, 5, 0], [0, 0, -4])  # cm: a saved skill of three steps, one move each


@pytest.fixture
def session(tmp_path, twin):
    with Session(data_dir=tmp_path, robot=twin) as s:
        yield s


def wait_until(check, timeout: float = 30.0, what: str = "the condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = check()
        if found:
            return found
        time.sleep(0.005)
    raise AssertionError(f"{what} did not happen within {timeout} s")


def three_moves(session: Session) -> None:
    """Teach and save ThreeMoves: up, left, down (the tip ends 5 cm left of where it began)."""
    for move in MOVES:
        assert session.move_hand(translation=move).ok
    assert session.save_last_n_tasks("ThreeMoves", 3).ok


def test_pause_during_a_move_holds_the_arm_within_a_tick_and_resume_finishes_at_the_same_target(
    session: Session, twin
):
    controller = session.local.controller
    start = twin.observe().tip
    move = session.move_hand(translation=[0, -30, 0], wait=False)  # 3 s of robot time
    wait_until(lambda: session.result(move).status is TaskStatus.RUNNING, what="the move starting")
    wait_until(lambda: abs(twin.observe().tip.translation[1] - start.translation[1]) > 0.05, what="5 cm of the move")
    paused = session.pause()
    held = twin.observe().tip
    assert paused.ok, paused
    # within one control tick of robot time (the twin's clock: on a loaded machine it runs slower than ours)
    assert paused.details["held_in_robot_s"] <= controller.period, paused.details
    assert session.result(move).status is TaskStatus.PAUSED
    time.sleep(0.5)  # about 4 s of robot time: a moving arm would have gone on
    assert twin.observe().tip.distance_to(held) < 0.001
    assert start.translation[1] - held.translation[1] < 0.28  # it stopped short of the target
    resumed = session.resume()
    assert resumed.ok and "succeeded" in resumed.reason, resumed
    done = session.result(move)
    assert done.status is TaskStatus.SUCCEEDED, done
    end = twin.observe().tip
    assert end.translation[1] == pytest.approx(start.translation[1] - 0.30, abs=0.0025)
    assert end.translation[0] == pytest.approx(start.translation[0], abs=0.0025)
    assert end.translation[2] == pytest.approx(start.translation[2], abs=0.0025)
    kinds = [(e["kind"], e["status"]) for e in session.recording(move.seq)]
    assert kinds.index(("control", "paused")) < kinds.index(("control", "resumed"))


def test_stop_still_works_while_paused(session: Session, twin):
    move = session.move_hand(translation=[0, -30, 0], wait=False)
    wait_until(lambda: session.result(move).status is TaskStatus.RUNNING, what="the move starting")
    time.sleep(0.2)
    assert session.pause().ok
    stopped = session.stop()
    assert stopped.ok and f"stopped task #{move.seq}" in stopped.reason
    assert session.wait(move, 10).status is TaskStatus.STOPPED
    assert session.move_hand(translation=[0, 0, 2]).ok  # the controller runs on, unpaused


def test_step_runs_exactly_one_step_of_a_saved_three_step_skill(session: Session, twin):
    three_moves(session)
    assert session.break_before("ThreeMoves", 1).ok
    before = twin.observe().tip
    run = session.do_skill_from_library("ThreeMoves")  # returns at the breakpoint, before step 1
    assert run.status is TaskStatus.PAUSED and "before step 1/3" in run.reason, run
    assert twin.observe().tip.distance_to(before) < 0.001  # nothing ran
    stepped = session.step()
    assert stepped.ok and "paused before step 2/3" in stepped.reason, stepped
    after_one = twin.observe().tip
    assert after_one.translation[2] - before.translation[2] == pytest.approx(0.04, abs=0.0025)  # step 1: up 4 cm
    assert after_one.translation[1] == pytest.approx(before.translation[1], abs=0.0025)  # not step 2's 5 cm left
    record = session.result(run)
    assert record.status is TaskStatus.PAUSED
    finished = session.resume()
    assert finished.ok and "succeeded" in finished.reason
    assert [s["index"] for s in session.result(run).steps] == [0, 1, 2]
    steps = [e["step"] for e in session.recording(run.seq) if e["kind"] == "action" and e["status"] == "running"]
    assert steps == [1, 2, 3]


def test_a_breakpoint_before_step_2_stops_every_application_there(session: Session, twin):
    three_moves(session)
    assert session.break_before("ThreeMoves", 2).ok
    for _ in range(2):
        start = twin.observe().tip
        run = session.do_skill_from_library("ThreeMoves")
        assert run.status is TaskStatus.PAUSED and "before step 2/3 'Move hand'" in run.reason, run
        tip = twin.observe().tip  # after step 1 (4 cm up), before step 2 (5 cm left)
        assert tip.translation[2] - start.translation[2] == pytest.approx(0.04, abs=0.0025)
        assert tip.translation[1] == pytest.approx(start.translation[1], abs=0.0025)
        assert session.resume().ok
        assert session.result(run).status is TaskStatus.SUCCEEDED
    assert session.clear_breaks().ok
    assert session.do_skill_from_library("ThreeMoves").ok  # no breakpoint now: it runs through


def test_break_before_refuses_a_step_the_skill_does_not_have(session: Session):
    with pytest.raises(ValidationError, match=r"pickup_brick has 6 steps \(1 'Locate', 2 'Approach'"):
        session.break_before("pickup_brick", 7)
    with pytest.raises(ValidationError, match="no skill named 'Nope' that runs in steps"):
        session.break_before("Nope", 1)


def test_the_recording_lists_the_trees_status_changes_in_order(session: Session, twin):
    result: TaskResult = session.pickup_brick("red", offset=3)
    assert result.ok
    events = list(session.recording(result.seq))
    assert [e["index"] for e in events] == list(range(len(events)))
    times = [e["time"] for e in events]
    assert times == sorted(times)
    # each step either ran its action (running, then success) or found its post-condition held already
    # (the Grasp step: the guarded descent grasped the brick), in the steps' order
    actions = [(e["step"], e["status"]) for e in events if e["kind"] == "action" and e["status"] != "invalid"]
    assert actions == [(s, status) for s in (1, 2, 3, 4, 6) for status in ("running", "success")]
    done_already = [e["step_name"] for e in events if e["name"].endswith("done?") and e["status"] == "success"]
    assert done_already == ["Grasp"]
    assert [e["step_name"] for e in events if e["kind"] == "action" and e["status"] == "running"] == [
        "Locate",
        "Approach",
        "Suction on",
        "Descend",
        "Move up",
    ]
    # changes only: far fewer events than the task's ticks times the tree's nodes (how many ticks a task
    # takes depends on how fast the machine runs the twin: 46 to over 50 seen)
    ticks = [r for r in session.local.controller.tick_log if r.task_seq == result.seq]
    nodes = len(list(session.local.controller.tree.root.iterate()))
    assert len(ticks) > 20 and len(events) < len(ticks) * nodes / 5
    # the approach set its goal from red's key point, as perception saw it
    approach = next(e for e in events if e["name"] == "Cartesian controller" and e["step_name"] == "Approach")
    assert approach["goal"]["from"] == "key_point" and approach["goal"]["object"] == "red"
    red = twin.observe().object("red").pose.translation
    assert approach["goal"]["target"][2] > red[2]  # above it
    kinds = {e["kind"] for e in events}
    assert {"main", "skill", "pre", "action", "post", "control"} <= kinds
    assert events[-1]["kind"] == "control" and events[-1]["status"] == "ended"


def test_a_paused_call_returns_to_a_waiting_thread_too(session: Session):
    """A call waiting for its task returns when the task pauses, with its status paused."""
    result: dict = {}
    assert session.break_before("move_hand", 1).ok
    worker = threading.Thread(target=lambda: result.update(r=session.move_hand(translation=[0, 0, 2])))
    worker.start()
    worker.join(30)
    assert result["r"].status is TaskStatus.PAUSED
    assert session.resume().ok and session.result(result["r"]).ok


def test_achieve_waits_through_a_breakpoint_instead_of_planning_around_it(session: Session):
    assert session.break_before("pickup_brick", 2).ok
    done: dict = {}
    worker = threading.Thread(target=lambda: done.update(r=session.achieve("red on blue")))
    worker.start()
    store, resumed = session.local.store, 0
    deadline = time.monotonic() + 120
    while worker.is_alive():
        assert time.monotonic() < deadline, "achieve did not end"
        paused = [t for t in store.last_tasks(5) if t.status is TaskStatus.PAUSED]
        if paused:
            assert paused[0].skill == "pickup_brick" and "before step 2/6 'Approach'" in paused[0].reason
            assert session.resume().ok
            resumed += 1
        time.sleep(0.05)
    worker.join()
    assert resumed == 1 and done["r"].ok, done["r"]
    assert "planning again" not in done["r"].reason  # the paused task was waited for, not planned around
    assert session.clear_breaks().ok
