"""The task queue against the real graph: arrival order, stops jumping it, cancelling, recovery."""

from __future__ import annotations

from instructo.controller.queue import INTERRUPTED, TaskQueue
from instructo.kg import GraphStore, TaskRequest, TaskStatus

MOVE = TaskRequest("move_hand", "move_hand(translation=[0, 0, 1])", "panda", {"translation": [0, 0, 0.01]})
STOP = TaskRequest("stop", "stop()", "panda")


def is_stop(skill: str) -> bool:  # the controller asks its library (a control skill's record says)
    return skill == STOP.skill


def test_poll_queues_in_arrival_order_and_hands_back_the_stops(graph: GraphStore):
    queue = TaskQueue(graph, "panda", is_stop)
    first, stop, second = graph.insert_task(MOVE), graph.insert_task(STOP), graph.insert_task(MOVE)
    assert [t.element_id for t in queue.poll()] == [stop.element_id]
    assert len(queue) == 2 and queue.cursor == second.element_id
    assert queue.poll() == []  # the cursor moved past them
    taken = queue.take()
    assert taken is not None and taken.element_id == first.element_id and taken.status is TaskStatus.RUNNING
    assert graph.task(first.element_id).status is TaskStatus.RUNNING


def test_take_skips_a_task_stopped_elsewhere_meanwhile(graph: GraphStore):
    queue = TaskQueue(graph, "panda", is_stop)
    gone, kept = graph.insert_task(MOVE), graph.insert_task(MOVE)
    queue.poll()
    graph.update_task(gone.element_id, TaskStatus.STOPPED, "cancelled by another client")
    taken = queue.take()
    assert taken is not None and taken.element_id == kept.element_id
    assert queue.take() is None and len(queue) == 0


def test_cancel_stops_every_queued_task_with_the_reason(graph: GraphStore):
    queue = TaskQueue(graph, "panda", is_stop)
    tasks = [graph.insert_task(MOVE) for _ in range(3)]
    queue.poll()
    assert queue.cancel("cancelled by stop() (task #9) before it ran") == [t.seq for t in tasks]
    assert len(queue) == 0
    for task in tasks:
        record = graph.task(task.element_id)
        assert record.status is TaskStatus.STOPPED and record.reason.startswith("cancelled by stop() (task #9)")


def test_recover_fails_what_a_dead_controller_left_running_and_queues_the_rest(graph: GraphStore):
    running, waiting = graph.insert_task(MOVE), graph.insert_task(MOVE)
    graph.update_task(running.element_id, TaskStatus.RUNNING)
    queue = TaskQueue(graph, "panda", is_stop)
    failed = queue.recover()
    assert [t.element_id for t in failed] == [running.element_id]
    assert graph.task(running.element_id).reason == INTERRUPTED
    assert len(queue) == 1 and queue.cursor == waiting.element_id
    assert queue.poll() == [] and len(queue) == 1  # not queued twice
    taken = queue.take()
    assert taken is not None and taken.element_id == waiting.element_id
