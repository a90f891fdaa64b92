"""The instruction API on the real Drake twin: the paper's commands, skills from history, undo, stop."""

from __future__ import annotations

import math
import threading
import time

import pytest

from instructo import Session, ValidationError
from instructo.demo.experiment import tilt_of
from instructo.geometry import Pose


@pytest.fixture
def session(tmp_path, twin):
    with Session(data_dir=tmp_path, robot=twin) as s:
        yield s


def horizontal(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def test_stacking_red_on_blue_with_the_papers_commands(session: Session, twin):
    assert session.pickup_brick("red", offset=3).ok
    assert session.state()["objects"]["red"]["held"] is True
    assert session.move_by_object("blue", translation=[0, 0, 8]).ok
    dropped = session.drop_brick(offset=3)
    assert dropped.ok, dropped.reason
    state = session.state()["objects"]
    red, blue = state["red"], state["blue"]
    assert not red["held"]
    assert horizontal(red["centroid"], blue["centroid"]) < 0.01
    assert red["centroid"][2] == pytest.approx(0.075, abs=0.003)  # on top of a 5 cm brick
    assert math.degrees(tilt_of(twin.observe().object("red").pose)) < 5


def test_move_hand_moves_and_turns_the_tip_in_world_axes(session: Session):
    before = session.state()["robot"]["tip_translation"]
    assert session.move_hand(orientation=[0, 0, -90], translation=[0, 10, -5]).ok
    tip = session.state()["robot"]
    assert tip["tip_translation"] == pytest.approx([before[0], before[1] + 0.10, before[2] - 0.05], abs=0.0025)
    assert math.degrees(Pose((0, 0, 0), tip["tip_orientation"]).angle_to(Pose())) == pytest.approx(90, abs=1.5)


def test_validation_errors_change_nothing_in_the_graph(session: Session, twin):
    nodes = session.local.store.cypher("MATCH (n) RETURN count(n)").rows[0][0]
    for bad in (
        lambda: session.pickup_brick("pink"),
        lambda: session.move_hand(translation=[0, 0, 500]),
        lambda: session.move_by_object("red", translation="up"),
        lambda: session.save_last_n_tasks("9lives", 1),
        lambda: session.do_skill_from_library("NoSuchSkill", {"red": "blue"}),
    ):
        with pytest.raises(ValidationError):
            bad()
    assert session.local.store.cypher("MATCH (n) RETURN count(n)").rows[0][0] == nodes


def test_a_saved_skill_applied_with_a_mapping_moves_the_other_brick(session: Session, twin):
    goals = twin.scene.targets
    assert session.pickup_brick("yellow", offset=3).ok
    assert session.move_by_object("red", translation=[0, -10, 8]).ok
    assert session.drop_brick(offset=3).ok
    assert session.save_last_n_tasks("AlignBrick", 3).ok
    run = session.do_skill_from_library("AlignBrick", {"yellow": "orange", "red": "green"})
    assert run.ok, run.reason
    for name in ("yellow", "orange"):
        pose = twin.observe().object(name).pose
        assert horizontal(pose.translation, goals[name]) < 0.01
        assert math.degrees(tilt_of(pose)) < 5


def test_undo_returns_the_exact_previous_state(session: Session):
    before = session.state()
    assert session.pickup_brick("green", offset=3).ok
    assert session.state() != before
    undone = session.undo()
    assert undone.ok and "pickup_brick('green', offset=3)" in undone.reason
    after = session.state()
    assert after["objects"] == before["objects"]
    assert after["robot"]["tip_translation"] == before["robot"]["tip_translation"]


def test_stop_from_another_thread_ends_a_running_move(session: Session):
    result: dict = {}
    worker = threading.Thread(target=lambda: result.update(r=session.move_hand(translation=[0, -40, 0])))
    worker.start()
    while session.local.controller.status().running_task is None:
        time.sleep(0.005)
    time.sleep(0.2)  # the move takes 4 s of robot time, about 1 s here
    stop = session.stop()
    worker.join(30)
    assert stop.ok and result["r"].status == "stopped"
    assert session.move_hand(translation=[0, 0, 2]).ok


# --- the base skills as instructions: the paper's own teaching sequence ----------------------------

TEACHING = (
    "move_by_object('yellow', translation=[0, 0, 0])",
    "grasp()",
    "move_hand(translation=[0, 0, 3])",
    "move_by_object('red', translation=[0, -10, 8])",
    "move_hand(translation=[0, 0, -3])",
    "release()",
)


def test_the_papers_teaching_sequence_saved_and_replayed_puts_every_tall_brick_at_its_goal(session: Session, twin):
    goals = twin.scene.targets
    taught = session.execute("\n".join(TEACHING))
    assert [r.signature for r in taught] == list(TEACHING)
    assert all(r.ok for r in taught), [str(r) for r in taught if not r.ok]
    saved = session.save_last_n_tasks("AlignByHand", 6)
    assert saved.ok and saved.reason.endswith("roles yellow, red"), saved.reason
    for mapping in ({"yellow": "orange", "red": "green"}, {"yellow": "purple", "red": "blue"}):
        run = session.do_skill_from_library("AlignByHand", mapping)
        assert run.ok, run.reason
        assert [s["name"] for s in run.steps].count("Grasp") == 1 and run.steps[-1]["name"] == "Release"
    for name in ("yellow", "orange", "purple"):
        pose = twin.observe().object(name).pose
        assert horizontal(pose.translation, goals[name]) < 0.01, name
        assert math.degrees(tilt_of(pose)) < 5, name
        assert not twin.observe().object(name).held


def test_grasp_locks_at_the_key_point_and_fails_naming_the_nearest_object_when_nothing_is_there(session: Session):
    missed = session.grasp()  # the tip starts 25 cm above the bricks
    assert missed.status == "failed"
    assert "nothing to grasp within 2 s: the nearest object, 'orange', is " in missed.reason
    assert "mm from the suction tip" in missed.reason
    assert session.release().ok  # suction off again: nothing was held
    assert session.move_by_object("yellow", translation=[0, 0, 0]).ok
    tip = session.state()["robot"]["tip_translation"]
    assert tip == pytest.approx(session.locate("yellow").value["key_point"], abs=0.002)  # within the 2 mm seal
    held = session.grasp()
    assert held.ok, held.reason
    assert session.state()["robot"]["held_object"] == "yellow"
    released = session.release()
    assert released.ok and session.state()["robot"]["held_object"] is None


def test_locate_gives_the_pose_as_state_does_and_writes_the_sighting_to_the_graph(session: Session):
    located = session.locate("red")
    assert located.ok and located.signature == "locate('red')"
    value, seen = located.value, session.state()["objects"]["red"]
    assert value["centroid"] == pytest.approx(seen["centroid"], abs=1e-6)
    assert value["orientation"] == pytest.approx(seen["orientation"], abs=1e-6)
    assert value["held"] is False and value["key_point"][2] == pytest.approx(0.05, abs=0.001)  # the top centre
    assert len(value["affordances"]) > 1 and value["key_point"] in value["affordances"]
    assert value["source"] in ("camera", "simulator")  # how the pose is known
    session.local.controller.world.flush()
    sighting = session.local.store.observations.latest_sighting("red", [value["source"]])
    assert sighting is not None and sighting.translation == pytest.approx(value["centroid"])
    assert session.result(located).value == value  # read back from the graph


def test_a_skill_named_like_a_color_is_refused_and_forget_skill_removes_a_saved_one(session: Session):
    assert session.move_hand(translation=[0, 0, 2]).ok
    nodes = session.local.store.cypher("MATCH (n) RETURN count(n)").rows[0][0]
    for name in ("blue", "Yellow", "pink", "Grasp", "state"):
        with pytest.raises(ValidationError, match=f"a skill may not be named '{name}'"):
            session.save_last_n_tasks(name, 1)
    assert session.local.store.cypher("MATCH (n) RETURN count(n)").rows[0][0] == nodes
    assert session.save_last_n_tasks("Up2", 1).ok
    ran = session.do_skill_from_library("Up2")
    assert ran.ok
    with pytest.raises(ValidationError, match="pickup_brick is a built-in composite skill and cannot be removed"):
        session.forget_skill("pickup_brick")
    forgot = session.forget_skill("Up2")
    assert forgot.ok and forgot.reason == "forgot Up2; the tasks that ran it keep their history"
    assert "Up2" not in [s["name"] for s in session.skills()]
    with pytest.raises(ValidationError, match="no saved skill named 'Up2'"):
        session.do_skill_from_library("Up2")
    history = [t["signature"] for t in session.show_last_n_tasks(3)]
    assert history == ["save_last_n_tasks('Up2', 1)", "do_skill_from_library('Up2', {})", "forget_skill('Up2')"]
    assert session.local.store.task_context(ran.element_id).skill.name == "Up2"


class RecordingClient:
    """An action client that notes every goal before passing it on."""

    def __init__(self, client, goals: list) -> None:
        self.client, self.goals = client, goals

    def send_goal(self, goal):
        self.goals.append(goal)
        return self.client.send_goal(goal)


class RecordingRobot:
    """The twin, with every goal sent to its three servers noted in ``goals``."""

    def __init__(self, robot) -> None:
        self.robot, self.goals = robot, []
        self.cartesian = RecordingClient(robot.cartesian, self.goals)
        self.gripper = RecordingClient(robot.gripper, self.goals)
        self.perception = RecordingClient(robot.perception, self.goals)

    def __getattr__(self, name: str):
        return getattr(self.robot, name)


def test_a_second_pickup_while_holding_is_refused_naming_what_is_held_and_nothing_moves(tmp_path, twin):
    recorder = RecordingRobot(twin)
    with Session(data_dir=tmp_path, robot=recorder) as s:
        assert s.pickup_brick("red", offset=3).ok
        before, sent = twin.observe(), len(recorder.goals)
        again = s.pickup_brick("blue", offset=3)
    assert again.status == "failed"
    assert "step 1/6 'Locate' failed: pre-condition not met: the gripper already holds red" in again.reason
    assert len(recorder.goals) == sent  # not one goal was sent: nothing moved
    after = twin.observe()
    assert after.held_object == "red" and after.tip.distance_to(before.tip) < 1e-3  # (settling only)
    assert after.object("blue").pose.distance_to(before.object("blue").pose) < 1e-6


def test_a_saved_skill_replays_the_goals_it_was_taught_with(tmp_path, twin):
    from instructo.robot.interface import CartesianGoal, PerceptionGoal

    recorder = RecordingRobot(twin)
    start = twin.snapshot()
    with Session(data_dir=tmp_path, robot=recorder) as s:
        recorder.goals.clear()  # the controller's survey at start
        assert s.pickup_brick("yellow", offset=3).ok
        assert s.move_by_object("red", translation=[0, -10, 8]).ok
        assert s.drop_brick(offset=3).ok
        taught = list(recorder.goals)
        assert s.save_last_n_tasks("AlignBrick", 3).ok
        twin.restore(start)
        recorder.goals.clear()
        assert s.do_skill_from_library("AlignBrick", {}).ok  # the same objects, from the same start
        replayed = list(recorder.goals)
        twin.restore(start)
        recorder.goals.clear()
        assert s.do_skill_from_library("AlignBrick", {"yellow": "orange", "red": "green"}).ok
        mapped = list(recorder.goals)
    assert [type(g) for g in replayed] == [type(g) for g in taught] == [type(g) for g in mapped]
    speeds = [g.speed for g in taught if isinstance(g, CartesianGoal)]
    assert 0.06 in speeds and 0.03 in speeds  # drop_brick's and the descent's own speeds were sent
    for was, now, other in zip(taught, replayed, mapped, strict=True):
        if isinstance(was, CartesianGoal):
            assert (now.speed, now.angular_speed) == (was.speed, was.angular_speed)
            assert now.stop_on_grasp == was.stop_on_grasp
            assert (other.speed, other.stop_on_grasp) == (was.speed, was.stop_on_grasp)
            # the same targets: positions to the physics' round-off; orientations, which a move keeps from
            # the tip as it is, to the tip's tracking (under 0.06 degrees)
            assert now.target.distance_to(was.target) < 1e-4 and now.target.angle_to(was.target) < 1e-3
        elif isinstance(was, PerceptionGoal):
            assert now == was
            assert other.object_name == {"yellow": "orange", "red": "green"}[was.object_name]
        else:
            assert now == was == other  # suction, waiting for the grasp, timeouts


def test_an_undone_task_is_marked_in_the_history_and_left_out_of_a_saved_skill(session: Session):
    assert session.pickup_brick("yellow", offset=3).ok
    wrong = session.move_by_object("red", translation=[0, 10, 8])
    undone = session.undo()
    assert undone.ok and f"before task #{wrong.seq}" in undone.reason
    assert session.move_by_object("red", translation=[0, -10, 8]).ok
    assert session.drop_brick(offset=3).ok
    history = session.show_last_n_tasks(10)
    row = next(r for r in history if r["seq"] == wrong.seq)
    assert row["undone_by"] == undone.seq and row["undone"] == f"by #{undone.seq}"
    assert f"by #{undone.seq}" in str(history)
    saved = session.save_last_n_tasks("AlignBrick", 3)
    assert saved.ok and f"#{wrong.seq}" not in saved.reason, saved.reason
    skill = session.local.store.skill("AlignBrick")
    assert [c.name for c in skill.children] == [
        "pickup_brick('yellow', offset=3)",
        "move_by_object('red', translation=[0, -10, 8])",
        "drop_brick(offset=3)",
    ]


def test_undo_works_after_the_session_restarts(tmp_path, session_twin):
    twin, start = session_twin
    twin.restore(start)
    home = twin.observe().tip
    with Session(data_dir=tmp_path, robot=twin) as first:
        assert first.move_hand(translation=[0, 0, 5]).ok
        assert twin.wait_until_idle(30)
        before = twin.observe()  # the state before the pickup: the arm 5 cm up
        picked = first.pickup_brick("green", offset=3)
        assert picked.ok
    twin.restore(start)  # a new process's twin starts from the scene; the new controller remembers nothing
    with Session(data_dir=tmp_path, robot=twin) as second:
        undone = second.undo()  # from the snapshot kept in the data folder
        assert undone.ok and f"before task #{picked.seq} pickup_brick('green', offset=3)" in undone.reason
        after = twin.observe()
        assert after.held_object is None and after.objects == before.objects  # bitwise
        assert after.tip.distance_to(before.tip) < 1e-9 and after.tip.distance_to(home) > 0.04
        assert second.local.store.task(picked.element_id).undone_by == undone.seq
        assert "before task #1 move_hand" in second.undo().reason  # and the one before it
    assert list((tmp_path / "undo" / twin.agent.name).iterdir()) == []
