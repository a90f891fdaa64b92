"""Warnings travel with a task: record -> TaskResult (local), record -> TaskOut -> TaskResult (the service)."""

from __future__ import annotations

from instructo.api.results import TaskResult
from instructo.kg.records import TaskRecord, TaskStatus
from instructo.server.schemas import task_out

WARNED = TaskRecord(
    element_id=7,
    seq=3,
    skill="move_hand",
    signature="move_hand(translation=[-17, 0, 0])",
    agent="panda",
    params={},
    objects=(),
    status=TaskStatus.SUCCEEDED,
    reason="",
    timestamp=1.0,
    time_iso="",
    started=1.0,
    finished=2.0,
    warnings=("yellow moved 4.1 cm during this task",),
)


def test_a_tasks_warnings_reach_its_result_and_the_services_json():
    result = TaskResult.from_record(WARNED, None)
    assert result.ok and result.warnings == WARNED.warnings
    assert str(result).endswith("; warning: yellow moved 4.1 cm during this task")
    assert result.to_dict()["warnings"] == list(WARNED.warnings)
    out = task_out(WARNED, None)
    assert out.warnings == list(WARNED.warnings)
    assert "warnings" in out.model_json_schema()["properties"]
