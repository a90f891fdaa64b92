"""How a new task reaches the controller: the graph's announcement wakes it at once, and polling
still finds the task when the announcement is off or lost (a slow loop makes the two tell apart)."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest

from instructo.controller.loop import TaskController
from instructo.kg import GraphStore, TaskRequest, TaskStatus
from instructo.kg.falkordb_backend import FalkorDBBackend

from ..fakes import FakeRobot

MOVE = TaskRequest("move_hand", "move_hand(translation=[0, 0, 5])", "panda", {"translation": [0, 0, 0.05]}, ())
SLOW_HZ = 0.1  # a poll every 10 s: a task started within ANNOUNCED_S was woken, not polled


class Lossy(FalkorDBBackend):
    """A writer whose announcements never arrive (lost on the way, or a graph without them)."""

    def publish(self, channel: str, message: str) -> None:
        return None


@pytest.fixture
def quiet_writer(graph: GraphStore) -> Iterator[GraphStore]:
    """Another writer of the same graph (another process, say) that announces nothing."""
    location = graph.location  # falkordb+unix://<socket>?graph=<name>
    socket, name = location.removeprefix("falkordb+unix://").split("?graph=")
    writer = GraphStore(Lossy(name, unix_socket=socket))
    yield writer
    writer.close()


def started_within(store: GraphStore, task_id: int, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if store.task(task_id).status is not TaskStatus.QUEUED:
            return True
        time.sleep(0.01)
    return False


def test_the_store_announces_a_new_task_to_its_agents_listeners(graph: GraphStore, quiet_writer: GraphStore):
    heard, other = threading.Event(), threading.Event()
    panda, robot2 = graph.watch_tasks("panda", heard.set), graph.watch_tasks("robot2", other.set)
    try:
        quiet_writer.insert_task(MOVE)  # written without an announcement: nobody hears it
        assert not heard.wait(0.5)
        graph.insert_task(MOVE)
        assert heard.wait(5)
        assert not other.is_set()  # another agent's listener is not woken
    finally:
        panda.close()
        robot2.close()


def test_an_announced_task_starts_without_waiting_for_the_next_poll(graph: GraphStore):
    controller = TaskController(graph, FakeRobot(ticks=1), agent="panda", rate_hz=SLOW_HZ).start()
    try:
        time.sleep(0.2)  # the loop's first cycle is over: the next poll is 10 s away
        task = graph.insert_task(MOVE)
        assert started_within(graph, task.element_id, 3.0)
    finally:
        controller.close()


def test_a_lost_announcement_leaves_the_task_to_the_next_poll(graph: GraphStore, quiet_writer: GraphStore):
    controller = TaskController(graph, FakeRobot(ticks=1), agent="panda", rate_hz=2.0).start()
    try:
        time.sleep(0.2)
        task = quiet_writer.insert_task(MOVE)  # its announcement is lost
        assert started_within(graph, task.element_id, 5.0)  # polled, within a period or so
    finally:
        controller.close()


def test_with_notifications_off_the_controller_polls_only(graph: GraphStore):
    slow = TaskController(graph, FakeRobot(ticks=1), agent="panda", rate_hz=SLOW_HZ, notifications=False).start()
    try:
        time.sleep(0.2)
        task = graph.insert_task(MOVE)  # announced, but nobody listens: it waits for the next poll
        assert not started_within(graph, task.element_id, 1.0)
    finally:
        slow.close()
    polling = TaskController(graph, FakeRobot(ticks=1), agent="panda", rate_hz=25.0, notifications=False).start()
    try:
        assert started_within(graph, task.element_id, 5.0)  # the paper's polling alone runs it
    finally:
        polling.close()
