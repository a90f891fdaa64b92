"""The control loop's bookkeeping against the real graph (a kinematic fake robot keeps it fast;
the same behaviour on the Drake twin is in test_on_twin.py)."""

from __future__ import annotations

import threading
import time

from instructo.controller.loop import TaskController
from instructo.kg import GraphStore, TaskRequest, TaskStatus
from instructo.robot.interface import CameraFrame

from ..fakes import FakeRobot


def request(skill: str, signature: str, params: dict | None = None, objects=()) -> TaskRequest:
    return TaskRequest(skill, signature, "panda", params or {}, tuple(objects))


PICKUP = request("pickup_brick", "pickup_brick('red', offset=3)", {"offset": 0.03}, [("target", "red")])
MOVE = request("move_hand", "move_hand(translation=[0, 0, 5])", {"translation": [0, 0, 0.05], "orientation": [0, 0, 0]})


def run_until_idle(controller: TaskController, timeout: float = 10.0) -> None:
    """Cycle until no task is held (running, or its frame and record still being written)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        controller.cycle()
        if controller.status().running_task is None and not controller.queue:
            return
        time.sleep(0.001)
    raise AssertionError("controller did not go idle")


def test_tasks_run_in_order_and_every_status_lands_in_the_graph(graph: GraphStore, tmp_path):
    robot = FakeRobot(ticks=1)
    controller = TaskController(graph, robot, agent="panda", frames_dir=tmp_path)
    controller.reload_library()
    first, second = graph.insert_task(PICKUP), graph.insert_task(MOVE)
    run_until_idle(controller)
    done = [graph.task(first.element_id), graph.task(second.element_id)]
    assert [t.status for t in done] == [TaskStatus.SUCCEEDED, TaskStatus.SUCCEEDED]
    assert done[0].started < done[0].finished <= done[1].started
    assert [s["name"] for s in done[0].result["steps"]] == [
        "Locate",
        "Approach",
        "Suction on",
        "Descend",
        "Grasp",
        "Move up",
    ]
    assert (tmp_path / done[0].result["frame"]).exists()
    assert robot.held == "red"
    assert controller.tick_log[0].task_seq == first.seq  # the per-tick log
    assert "Task controller" in controller.tree_ascii() and "digraph" in controller.tree_dot()
    nodes = controller.tree_nodes()
    assert (nodes["name"], nodes["kind"], nodes["status"]) == ("Task controller", "selector", "INVALID")
    assert [c["name"] for c in nodes["children"]] == ["Chooser", "Custom skill subtree"]
    controller.close()


def test_a_failing_skill_fails_its_task_with_a_reason_and_the_queue_goes_on(graph: GraphStore):
    robot = FakeRobot(ticks=1)
    robot.graspable.clear()  # nothing will stick to the suction cup
    controller = TaskController(graph, robot, agent="panda")
    controller.reload_library()
    failing, after = graph.insert_task(PICKUP), graph.insert_task(MOVE)
    run_until_idle(controller)
    failed = graph.task(failing.element_id)
    assert failed.status is TaskStatus.FAILED
    assert failed.reason == "step 5/6 'Grasp' failed: Gripper goal aborted: nothing to grasp"
    assert graph.task(after.element_id).status is TaskStatus.SUCCEEDED


def test_stop_interrupts_the_running_task_and_cancels_the_queue(graph: GraphStore):
    robot = FakeRobot(ticks=10**9)  # goals that never finish by themselves
    controller = TaskController(graph, robot, agent="panda")
    controller.reload_library()
    running, queued = graph.insert_task(MOVE), graph.insert_task(PICKUP)
    for _ in range(3):
        controller.cycle()
    assert graph.task(running.element_id).status is TaskStatus.RUNNING
    goal = robot.cartesian.active
    stop = graph.insert_task(request("stop", "stop()"))
    controller.cycle()  # within one tick
    assert graph.task(running.element_id).status is TaskStatus.STOPPED
    assert graph.task(running.element_id).result["steps"] == []  # the one step was cut short: none finished
    assert goal.cancel_requested and robot.stops >= 1
    assert graph.task(queued.element_id).status is TaskStatus.STOPPED
    stop_done = graph.task(stop.element_id)
    assert stop_done.status is TaskStatus.SUCCEEDED
    assert stop_done.reason == f"stopped task #{running.seq}; cancelled queued tasks #{queued.seq}"
    robot.ticks = 1
    after = graph.insert_task(MOVE)  # the next instruction runs normally
    run_until_idle(controller)
    assert graph.task(after.element_id).status is TaskStatus.SUCCEEDED


def test_restart_fails_the_interrupted_task_and_carries_on_with_the_queue(graph: GraphStore):
    interrupted, waiting = graph.insert_task(MOVE), graph.insert_task(PICKUP)
    graph.update_task(interrupted.element_id, TaskStatus.RUNNING)  # a controller died here
    controller = TaskController(graph, FakeRobot(ticks=1), agent="panda")
    controller.reload_library()
    failed = controller.recover()
    assert [t.element_id for t in failed] == [interrupted.element_id]
    assert graph.task(interrupted.element_id).reason.startswith("interrupted: the controller stopped")
    run_until_idle(controller)
    assert graph.task(waiting.element_id).status is TaskStatus.SUCCEEDED


def test_undo_restores_the_state_before_the_last_task(graph: GraphStore):
    robot = FakeRobot(ticks=1)
    controller = TaskController(graph, robot, agent="panda")
    controller.reload_library()
    before = robot.snapshot()
    moved = graph.insert_task(MOVE)
    run_until_idle(controller)
    assert robot.snapshot() != before
    undo = graph.insert_task(request("undo", "undo()"))
    run_until_idle(controller)
    assert robot.snapshot() == before
    record = graph.task(undo.element_id)
    assert record.status is TaskStatus.SUCCEEDED and record.result["undid"] == moved.seq
    assert graph.task(moved.element_id).undone_by == undo.seq  # the record says so, and by which undo
    edges = graph.cypher("MATCH (u:Tasked)-[:UNDID]->(t:Tasked) RETURN u.seq, t.seq").rows
    assert edges == [[undo.seq, moved.seq]]
    assert [t.seq for t in graph.last_tasks(5, include_meta=False, include_undone=False)] == []
    again = graph.insert_task(request("undo", "undo()"))
    run_until_idle(controller)
    assert graph.task(again.element_id).reason.startswith("nothing to undo")


def test_undo_works_after_the_controller_restarts_from_the_data_folder(graph: GraphStore, tmp_path):
    robot = FakeRobot(ticks=1)
    first = TaskController(graph, robot, agent="panda", undo_dir=tmp_path / "undo")
    first.reload_library()
    before = robot.snapshot()
    moved = graph.insert_task(MOVE)
    run_until_idle(first)
    first.close()
    fresh = FakeRobot(ticks=1)  # a new process: a new robot, nothing in memory
    fresh.restore(robot.snapshot())
    second = TaskController(graph, fresh, agent="panda", undo_dir=tmp_path / "undo")
    second.reload_library()
    undo = graph.insert_task(request("undo", "undo()"))
    run_until_idle(second)
    assert graph.task(undo.element_id).result["undid"] == moved.seq
    assert fresh.snapshot() == before and graph.task(moved.element_id).undone_by == undo.seq
    assert list((tmp_path / "undo").iterdir()) == []  # undone: forgotten on disk too
    second.close()


def test_unknown_skill_in_the_graph_fails_without_moving(graph: GraphStore):
    robot = FakeRobot(ticks=1)
    controller = TaskController(graph, robot, agent="panda")
    controller.reload_library()
    graph._backend.query("MATCH (s:Skill {name: 'move_hand'}) SET s.kind = 'meta'")
    task = graph.insert_task(MOVE)
    controller.reload_library()
    run_until_idle(controller)
    assert graph.task(task.element_id).reason.endswith("is a meta instruction; the controller runs none")
    assert robot.cartesian.goals == []


class SlowCamera(FakeRobot):
    """A camera that renders only when the test lets it."""

    def __init__(self) -> None:
        super().__init__(ticks=1)
        self.release = threading.Event()

    def camera_frame(self) -> CameraFrame:
        assert self.release.wait(5), "the test never released the camera"
        return super().camera_frame()


def test_a_slow_frame_render_stalls_neither_the_cycles_nor_the_tree(graph: GraphStore, tmp_path):
    robot = SlowCamera()
    controller = TaskController(graph, robot, agent="panda", frames_dir=tmp_path)
    try:
        check_a_slow_render(graph, robot, controller, tmp_path)
    finally:
        robot.release.set()
        controller.close()


def check_a_slow_render(graph: GraphStore, robot: SlowCamera, controller: TaskController, tmp_path) -> None:
    controller.reload_library()
    first, second = graph.insert_task(MOVE), graph.insert_task(MOVE)
    deadline = time.monotonic() + 10
    while not controller.tick_log or controller.tree.progress() is not None:  # until the move ended in the tree
        assert time.monotonic() < deadline
        controller.cycle()
    slowest = 0.0
    for _ in range(20):  # the render is blocked: cycles and the tree go on
        start = time.perf_counter()
        controller.cycle()
        assert controller.tree_ascii().startswith("[o] Task controller [-]")  # idle
        slowest = max(slowest, time.perf_counter() - start)
    assert slowest < 0.5
    # the task is recorded finished only with its frame, and the next waits for that
    assert graph.task(first.element_id).status is TaskStatus.RUNNING
    assert graph.task(second.element_id).status is TaskStatus.QUEUED
    assert controller.status().running_task == first.element_id
    stop = graph.insert_task(request("stop", "stop()"))  # answered meanwhile: it cancels the queue
    controller.cycle()
    assert graph.task(second.element_id).status is TaskStatus.STOPPED
    robot.release.set()
    run_until_idle(controller)
    done = graph.task(first.element_id)
    assert done.status is TaskStatus.SUCCEEDED and (tmp_path / done.result["frame"]).exists()
    deadline = time.monotonic() + 10  # the stop's record follows the first task's on the recorder's thread
    while not graph.task(stop.element_id).status.terminal:
        assert time.monotonic() < deadline
        time.sleep(0.005)
    stopped = graph.task(stop.element_id)
    assert stopped.reason == f"nothing was running; cancelled queued tasks #{second.seq}"
    assert done.finished <= stopped.finished  # endings land in the order they happened
