"""A task's recording in the real graph: batches appended, read back in order, refused when wrong."""

from __future__ import annotations

import pytest

from instructo.errors import ValidationError
from instructo.kg import GraphStore, NodeEvent, TaskRequest

PICK = TaskRequest("pickup_brick", "pickup_brick('red')", "panda", {"offset": 0.03}, (("target", "brick_red"),))


def event(index: int, status: str = "running", goal: dict | None = None) -> NodeEvent:
    return NodeEvent(index, 1000.0 + index, index, "Task controller/Chooser", "Chooser", "main", status, 1, "Locate",
                     "", goal)


def test_batches_read_back_in_index_order_whatever_order_they_were_written(scene: GraphStore):
    task = scene.insert_task(PICK)
    goal = {"from": "key_point", "object": "brick_red", "target": [0.5, 0.2, 0.08, 0.0, 0.0, 0.0, 1.0]}
    later, earlier = [event(3), event(4, "success")], [event(0), event(1, goal=goal), event(2)]
    assert scene.recordings.append(task.element_id, later) == 2  # a batch that was retried lands late
    assert scene.recordings.append(task.element_id, earlier) == 3
    events = scene.recordings.events(task.element_id)
    assert [e.index for e in events] == [0, 1, 2, 3, 4]
    assert events[1] == earlier[1] and events[1].goal == goal  # whole, goal and all
    assert scene.recordings.events(scene.insert_task(PICK).element_id) == []  # a task never run: none


def test_a_wrong_batch_is_refused_and_writes_nothing(scene: GraphStore):
    task = scene.insert_task(PICK)
    with pytest.raises(ValidationError, match="consecutive"):
        scene.recordings.append(task.element_id, [event(0), event(2)])
    bad_kind = NodeEvent(0, 1.0, 0, "x", "x", "leaf", "running")
    with pytest.raises(ValidationError, match="unknown node kind 'leaf'; known: main, skill, pre, action, post"):
        scene.recordings.append(task.element_id, [bad_kind])
    with pytest.raises(ValidationError, match="finite numbers"):
        scene.recordings.append(task.element_id, [event(0, goal={"target": [float("nan")]})])
    with pytest.raises(ValidationError, match="no task with element id 999999"):
        scene.recordings.append(999_999, [event(0)])
    assert scene.recordings.events(task.element_id) == []
