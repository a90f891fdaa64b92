"""Breakpoints, step and the recording through both backends: here, and over HTTP through a real service
(the fake robot: the twin's own tests are test_stepping_on_twin.py)."""

from __future__ import annotations

from instructo import Session
from instructo.kg import TaskStatus


def test_a_breakpoint_pauses_a_call_here_and_remotely_and_resume_finishes_it(session: Session):
    assert session.break_before("move_hand", 1).ok
    run = session.move_hand(translation=[0, 0, 2])  # waits until it settles: paused, not ended
    assert run.status is TaskStatus.PAUSED and "break_before('move_hand', 1)" in run.reason, run
    resumed = session.resume()
    assert resumed.ok and resumed.reason == f"task #{run.seq} succeeded", resumed
    assert session.result(run).status is TaskStatus.SUCCEEDED
    table = session.recording(run.seq)
    statuses = [(e["kind"], e["status"]) for e in table]
    assert statuses.index(("control", "paused")) < statuses.index(("control", "resumed"))
    assert statuses[-1] == ("control", "ended")
    assert [e["index"] for e in table] == list(range(len(table)))
    cleared = session.clear_breaks()
    assert cleared.ok and cleared.reason == "cleared 1 breakpoint"
    assert session.move_hand(translation=[0, 0, -2]).ok  # runs through now


def test_pause_and_step_with_nothing_running_say_so(session: Session):
    assert session.pause().reason == "nothing was running"
    assert session.step().reason == "nothing was running"
    assert session.resume().reason == "nothing was running"
