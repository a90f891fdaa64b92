"""The Session's bookkeeping on the real graph, with a kinematic fake robot for speed.
The same commands on the Drake twin: test_on_twin.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from instructo import Session, TaskFailedError, ValidationError

from ..fakes import FakeRobot

OBJECTS = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025), "yellow": (0.38, 0.2, 0.05)}


@pytest.fixture
def session(tmp_path: Path):
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as s:
        yield s


def test_validation_errors_write_nothing(session: Session):
    before = session.store.count_tasks()
    with pytest.raises(ValidationError, match="unknown object 'pink'"):
        session.pickup_brick("pink")
    with pytest.raises(ValidationError, match="offset must be from 0 to 30 cm"):
        session.pickup_brick("red", offset=99)
    with pytest.raises(ValidationError, match="no saved skill"):
        session.do_skill_from_library("Ghost", {})
    assert session.store.count_tasks() == before


def test_each_call_is_a_tasked_event_with_a_result(session: Session):
    result = session.pickup_brick("red", offset=3)
    assert result.ok and result.signature == "pickup_brick('red', offset=3)"
    assert result.duration is not None and result.frame is not None and result.frame.exists()
    assert [s["name"] for s in result.steps][-1] == "Move up"
    task = session.store.task(result.element_id)
    assert task.params == {"offset": 0.03} and task.objects == (("target", "red"),)
    assert str(result).startswith(f"#{result.seq} pickup_brick('red', offset=3): succeeded")


def test_a_failed_step_says_why_and_strict_raises(session: Session):
    session.robot.graspable.clear()
    result = session.pickup_brick("red")
    assert result.status == "failed" and "nothing to grasp" in result.reason
    with pytest.raises(TaskFailedError, match="nothing to grasp"):
        session.pickup_brick("red", strict=True)


def test_wait_false_queues_and_returns_at_once(session: Session):
    queued = session.move_hand(translation=[0, 0, 5], wait=False)
    assert queued.status in ("queued", "running")
    assert session.wait(queued).ok


def test_history_becomes_a_skill_applied_to_other_objects(session: Session, capsys: pytest.CaptureFixture[str]):
    session.pickup_brick("yellow", offset=3)
    session.show_last_n_tasks(1)  # meta instructions are not part of saved skills
    session.move_by_object("red", translation=[0, -10, 8])
    session.drop_brick(offset=3)
    saved = session.save_last_n_tasks("AlignBrick", 3)
    assert saved.ok and "roles yellow, red" in saved.reason
    history = session.show_last_n_tasks(5)
    out = capsys.readouterr().out
    assert "save_last_n_tasks('AlignBrick', 3)" in out and "succeeded" in out
    assert [r["signature"] for r in history][-1] == "save_last_n_tasks('AlignBrick', 3)"
    assert set(history[0]) >= {"signature", "status", "reason", "timestamp"}
    run = session.do_skill_from_library("AlignBrick", {"yellow": "blue"})
    assert run.ok, run.reason
    perceived = [g.object_name for g in session.robot.perception.goals]
    assert perceived[-2:] == ["blue", "red"]  # the saved steps ran on the mapped object
    assert "AlignBrick" in [s["name"] for s in session.skills()]


def test_a_saved_skill_survives_a_restart(tmp_path: Path):
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as first:
        first.move_hand(translation=[0, 0, 5])
        first.save_last_n_tasks("Lift", 1)
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as second:
        assert second.do_skill_from_library("Lift").ok
        first_task = second.show_last_n_tasks(3)[0]
        assert first_task["signature"] == "move_hand(translation=[0, 0, 5])"


def test_state_is_plain_data_in_metres(session: Session):
    state = session.state()
    assert set(state) == {"robot", "objects"}
    assert set(state["robot"]) >= {"tip_translation", "tip_orientation", "vacuum"}
    assert state["objects"]["red"] == {
        "color": "red",
        "centroid": [0.55, 0.2, 0.025],
        "orientation": [0.0, 0.0, 0.0, 1.0],
        "held": False,
    }


def test_a_graph_only_session_sees_the_same_history(tmp_path: Path):
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as local:
        local.move_hand(translation=[0, 0, 5])
        remote = Session(data_dir=tmp_path, robot=None)
        try:
            assert remote.agent == "panda"
            assert remote.move_hand(translation=[0, 0, -5]).ok  # run by the other session's controller
            assert len(remote.show_last_n_tasks(2)) == 2
        finally:
            remote.close()


def test_save_refuses_more_tasks_than_the_history_has(session: Session):
    session.move_hand(translation=[0, 0, 5])
    with pytest.raises(ValidationError, match="holds only 1 robot tasks; cannot save 2"):
        session.save_last_n_tasks("Two", 2)
    assert session.store.skill("Two") is None


def test_submit_runs_a_command_by_name_and_a_retried_request_id_writes_once(session: Session):
    first = session.submit("move_hand", {"translation": [0, 0, 5]}, request_id="once")
    again = session.submit("move_hand", {"translation": [0, 0, 5]}, request_id="once")
    assert first.ok and again.seq == first.seq and session.store.count_tasks() == 1
    saved = session.submit("save_last_n_tasks", {"name": "Up", "n": 1}, request_id="save-once")
    assert session.submit("save_last_n_tasks", {"name": "Up", "n": 1}, request_id="save-once").seq == saved.seq
    with pytest.raises(ValidationError, match="pickup_brick needs obj; call it like pickup_brick\\(obj, offset\\)"):
        session.submit("pickup_brick", {"offset": 3})
    with pytest.raises(ValidationError, match="unknown command 'fly'"):
        session.submit("fly")
    with pytest.raises(ValidationError, match="must be a mapping by name"):
        session.submit("pickup_brick", ["red"])
