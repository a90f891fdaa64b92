"""The Session's commands on both backends (local, and remote through a real service): the same calls,
results, messages and bookkeeping in the graph."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import instructo
from instructo import Session, TaskFailedError, TaskResult, ValidationError
from instructo.api.local import LocalBackend
from instructo.api.results import Table
from instructo.kg.records import TaskStatus

from ..fakes import FakeRobot
from ..server.running import ThreadService
from .conftest import OBJECTS


def test_validation_errors_write_nothing_and_say_what_is_allowed(session: Session, world: LocalBackend):
    before = world.store.count_tasks()
    refused = [
        (lambda: session.pickup_brick("pink"), "unknown object 'pink'; known: blue, red, yellow"),
        (lambda: session.pickup_brick("red", offset=99), "offset must be from 0 to 30 cm, got 99"),
        (lambda: session.move_hand(translation=[0, 0]), r"translation must be 3 numbers \[x, y, z\] in cm"),
        (lambda: session.do_skill_from_library("Ghost", {}), "no saved skill named 'Ghost'; saved skills: none yet"),
        (lambda: session.execute("import os"), "import statements are not instructions; allowed: pickup_brick"),
        (lambda: session.submit("pickup_brick", {"obj": "red", "speed": 2}), "pickup_brick has no argument 'speed'"),
        (lambda: session.submit("pickup_brick", {}), r"pickup_brick needs obj; call it like pickup_brick\(obj, "),
        (lambda: session.submit("fly"), "unknown command 'fly'; allowed: pickup_brick"),
        (lambda: session.submit("pickup_brick", ["red"]), "must be a mapping by name"),
    ]
    for call, message in refused:
        with pytest.raises(ValidationError, match=message):
            call()
    with pytest.raises(TypeError, match=r"Session.pickup_brick\(\) missing 1 required positional argument: 'obj'"):
        session.pickup_brick()  # a typed method: Python itself (and mypy, and an IDE) says what is missing
    assert world.store.count_tasks() == before


def test_each_call_is_a_tasked_event_with_a_result(session: Session, world: LocalBackend):
    result = session.pickup_brick("red", offset=3)
    assert isinstance(result, TaskResult) and result.ok and result.status is TaskStatus.SUCCEEDED
    assert result.signature == "pickup_brick('red', offset=3)"
    assert result.duration is not None and result.frame is not None and result.frame.exists()
    assert result.image().shape == (4, 4, 3)
    assert [s["name"] for s in result.steps][-1] == "Move up"
    task = world.store.task(result.element_id)
    assert task.params == {"offset": 0.03} and task.objects == (("target", "red"),)
    assert str(result).startswith(f"#{result.seq} pickup_brick('red', offset=3): succeeded")
    assert session.result(result.seq) == result


def test_numpy_arguments_are_plain_numbers(session: Session):
    picked = session.pickup_brick("red", offset=np.float64(3))
    assert picked.ok and picked.signature == "pickup_brick('red', offset=3.0)"
    moved = session.move_hand(orientation=np.zeros(3), translation=np.array([0, 0, 2]))
    assert moved.ok and moved.signature == "move_hand(translation=[0, 0, 2])"


def test_a_failed_step_says_why_and_strict_raises(session: Session, world: LocalBackend):
    robot = world.robot
    assert isinstance(robot, FakeRobot)
    robot.graspable.clear()
    result = session.pickup_brick("red")
    assert result.status == "failed" and "nothing to grasp" in result.reason
    with pytest.raises(TaskFailedError, match="nothing to grasp"):
        session.pickup_brick("red", strict=True)


def test_wait_false_queues_and_returns_at_once(session: Session):
    queued = session.move_hand(translation=[0, 0, 5], wait=False)
    assert queued.status in ("queued", "running", "succeeded")
    assert session.wait(queued, timeout=10).ok


def test_history_becomes_a_skill_applied_to_other_objects(
    session: Session, world: LocalBackend, capsys: pytest.CaptureFixture[str]
):
    session.pickup_brick("yellow", offset=3)
    session.show_last_n_tasks(1)  # meta instructions are not part of saved skills
    session.move_by_object("red", translation=[0, -10, 8])
    session.drop_brick(offset=3)
    saved = session.save_last_n_tasks("AlignBrick", 3)
    assert saved.ok and "roles yellow, red" in saved.reason
    history = session.show_last_n_tasks(5)
    out = capsys.readouterr().out
    assert "save_last_n_tasks('AlignBrick', 3)" in out and "succeeded" in out
    assert isinstance(history, Table) and history.columns[:4] == ["seq", "time", "session", "signature"]
    assert [r["signature"] for r in history][-1] == "save_last_n_tasks('AlignBrick', 3)"
    assert set(history[0]) >= {"signature", "status", "reason", "timestamp"}
    run = session.do_skill_from_library("AlignBrick", {"yellow": "blue"})
    assert run.ok, run.reason
    robot = world.robot
    assert isinstance(robot, FakeRobot)
    perceived = [g.object_name for g in robot.perception.goals]
    assert perceived[-2:] == ["blue", "red"]  # the saved steps ran on the mapped object
    assert "AlignBrick" in [s["name"] for s in session.skills()]


def test_facts_are_a_table_of_what_holds_now(session: Session):
    table = session.facts()
    assert isinstance(table, Table) and table.columns == ["fact"]
    shown = {row["fact"] for row in table}
    assert {"hand_empty", "on_table(red)", "clear(red)", "on_table(blue)", "clear(yellow)"} <= shown
    assert all(set(row) == {"fact", "predicate", "args"} for row in table)


def test_state_tree_and_text(session: Session):
    state = session.state()
    assert set(state) == {"robot", "objects"}
    assert set(state["robot"]) >= {"tip_translation", "tip_orientation", "vacuum"}
    assert state["objects"]["red"] == {
        "color": "red",
        "centroid": [0.55, 0.2, 0.025],
        "orientation": [0.0, 0.0, 0.0, 1.0],
        "held": False,
    }
    assert session.tree().startswith("[o] Task controller")
    results = session.execute("move_hand(translation=[0, 0, -5]); state()")
    assert isinstance(results[0], TaskResult) and results[0].ok and isinstance(results[1], dict)
    assert session.meshcat_url is None and session.agent == "panda"


def test_save_refuses_more_tasks_than_the_history_has(session: Session, world: LocalBackend):
    session.move_hand(translation=[0, 0, 5])
    with pytest.raises(ValidationError, match="history holds only 1 robot tasks that were not undone; cannot save 2"):
        session.save_last_n_tasks("Two", 2)
    assert world.store.skill("Two") is None


def test_submit_by_name_and_a_retried_request_id_writes_once(session: Session, world: LocalBackend):
    first = session.submit("move_hand", {"translation": [0, 0, 5]}, request_id="once")
    again = session.submit("move_hand", {"translation": [0, 0, 5]}, request_id="once")
    assert first.ok and again.seq == first.seq and world.store.count_tasks() == 1
    saved = session.submit("save_last_n_tasks", {"name": "Up", "n": 1}, request_id="save-once")
    assert session.submit("save_last_n_tasks", {"name": "Up", "n": 1}, request_id="save-once").seq == saved.seq


def test_english_is_translated_then_said(session: Session, capsys: pytest.CaptureFixture[str]):
    calls = session.translate("move the hand up 2 cm")
    assert calls == ["move_hand(translation=[0, 0, 2])"]
    unclear = session.translate("pick up the pink brick")
    assert unclear == [] and "pink" in unclear.reason
    results = session.say("move the hand down 2 cm")
    assert [r.signature for r in results] == ["move_hand(translation=[0, 0, -2])"] and results[0].ok
    assert ">>> move_hand(translation=[0, 0, -2])" in capsys.readouterr().out


def test_a_closed_session_says_so(session: Session):
    session.close()
    with pytest.raises(Exception, match="closed"):
        session.move_hand(translation=[0, 0, 1])


# --- the local backend's own life --------------------------------------------------------------------


def test_a_saved_skill_survives_a_restart(tmp_path: Path):
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as first:
        first.move_hand(translation=[0, 0, 5])
        first.save_last_n_tasks("Lift", 1)
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as second:
        assert second.do_skill_from_library("Lift").ok
        first_task = second.show_last_n_tasks(3)[0]  # the first session's: every session's tasks are shown
        assert first_task["signature"] == "move_hand(translation=[0, 0, 5])"


def test_a_graph_only_session_sees_the_same_history(tmp_path: Path):
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as local:
        local.move_hand(translation=[0, 0, 5])
        with Session(data_dir=tmp_path, robot=None) as graph_only:
            assert graph_only.agent == "panda"
            assert graph_only.move_hand(translation=[0, 0, -5]).ok  # run by the other session's controller
            assert len(graph_only.show_last_n_tasks(2)) == 2


def test_grasp_release_locate_and_forget_skill_the_same_here_and_remote(session: Session, world: LocalBackend):
    located = session.locate("red")
    assert located.ok and located.value["centroid"] == session.state()["objects"]["red"]["centroid"]
    assert set(located.value) == {"name", "centroid", "orientation", "held", "key_point", "affordances", "source"}
    assert located.to_dict()["value"] == located.value
    assert session.move_by_object("red").ok
    assert session.grasp().ok and session.state()["robot"]["held_object"] is not None
    assert session.release().ok and session.state()["robot"]["held_object"] is None
    assert session.grasp().value is None  # only locate gives a value
    saved = session.save_last_n_tasks("LocateGrab", 4)
    assert saved.ok, saved.reason
    assert session.release().ok  # let red go before the skill takes blue (a held red would hit it)
    assert session.do_skill_from_library("LocateGrab", {"red": "blue"}).ok
    with pytest.raises(ValidationError, match="a skill may not be named 'red': that is the name of an object"):
        session.save_last_n_tasks("red", 1)
    with pytest.raises(ValidationError, match="undo is a built-in control skill and cannot be removed"):
        session.forget_skill("undo")
    assert session.forget_skill("LocateGrab").ok
    assert "LocateGrab" not in [s["name"] for s in session.skills()]
    assert [r.signature for r in session.execute("locate('blue'); release()")] == ["locate('blue')", "release()"]


def test_two_sessions_on_one_robot_keep_their_histories_apart(tmp_path: Path):
    with (
        Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as alice,
        Session(data_dir=tmp_path, robot=None) as bob,
    ):
        assert alice.id != bob.id
        alice.move_hand(translation=[0, 0, 5])
        bob.move_hand(translation=[0, 5, 0])  # run by alice's controller, recorded as bob's
        alice.move_hand(translation=[0, 0, -5])
        store = alice.local.store
        assert [t.session for t in store.last_tasks(3)] == [alice.id, bob.id, alice.id]
        mine = [r["signature"] for r in alice.show_last_n_tasks(5, mine=True)]
        assert mine == ["move_hand(translation=[0, 0, 5])", "move_hand(translation=[0, 0, -5])"]
        assert [r["signature"] for r in bob.show_last_n_tasks(5, mine=True)] == ["move_hand(translation=[0, 5, 0])"]
        everyone = alice.show_last_n_tasks(5)
        assert [r["session_id"] for r in everyone][:3] == [alice.id, bob.id, alice.id]
        assert [r["session"] for r in everyone][:3] == ["you", bob.id[:8], "you"]
        assert "session" in everyone.columns and "session" not in alice.show_last_n_tasks(5, mine=True).columns
        saved = alice.save_last_n_tasks("UpDown", 2)  # alice's two moves, not bob's between them
        assert saved.ok and "from tasks #1, #3" in saved.reason
        with pytest.raises(ValidationError, match="this session's history holds only 1 robot tasks"):
            bob.save_last_n_tasks("Two", 2)
        both = bob.save_last_n_tasks("Three", 3, everyone=True)
        assert both.ok and "from tasks #1, #2, #3" in both.reason
        assert both.signature == "save_last_n_tasks('Three', 3, everyone=True)"
        assert store.task(both.element_id).session == bob.id


def test_two_clients_of_one_service_keep_their_histories_apart(tmp_path: Path):
    with (
        Session(data_dir=tmp_path / "data", robot=FakeRobot(OBJECTS, ticks=1), echo=False) as served,
        ThreadService(served) as service,
        instructo.connect(service.url, service.token, cache_dir=tmp_path / "a") as alice,
        instructo.connect(service.url, service.token, cache_dir=tmp_path / "b") as bob,
    ):
        assert len({alice.id, bob.id, served.id}) == 3
        alice.move_hand(translation=[0, 0, 5])
        bob.pickup_brick("red")
        alice.move_hand(translation=[0, 0, -2])  # bob holds red: not down into the table
        assert [t.session for t in served.local.store.last_tasks(3)] == [alice.id, bob.id, alice.id]
        assert [r["seq"] for r in alice.show_last_n_tasks(5, mine=True)] == [1, 3]
        assert [r["seq"] for r in bob.show_last_n_tasks(5, mine=True)] == [2]
        assert [r["seq"] for r in bob.show_last_n_tasks(5)] == [1, 2, 3, 4, 5]  # the shows too
        assert "from tasks #1, #3" in alice.save_last_n_tasks("UpDown", 2).reason


def test_the_history_prints_once_in_a_script_and_shows_as_the_value_at_a_prompt(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
):
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as s:
        s.move_hand(translation=[0, 0, 5])
        capsys.readouterr()
        table = s.show_last_n_tasks(3)
        assert capsys.readouterr().out.count("move_hand(translation=[0, 0, 5])") == 1  # a script: printed
        monkeypatch.setattr("sys.ps1", ">>> ", raising=False)
        again = s.show_last_n_tasks(3)
        assert capsys.readouterr().out == ""  # the prompt echoes the result: not printed besides
        assert "move_hand(translation=[0, 0, 5])" in repr(again) and len(again) == len(table) + 1

