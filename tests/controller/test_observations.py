"""Observations reach the graph in batches, on an interval and on demand; none is lost."""

from __future__ import annotations

import time
from typing import Any

import pytest

from instructo.controller.observations import ObservationWriter
from instructo.errors import GraphUnavailableError
from instructo.kg.records import ObservationRecord

from ..fakes import FakeRobot


class Store:
    def __init__(self) -> None:
        self.batches: list[list[ObservationRecord]] = []
        self.down = False

    def write_observations(self, records: list[ObservationRecord]) -> int:
        if self.down:
            raise GraphUnavailableError("graph down")
        self.batches.append(records)
        return len(records)


def writer(store: Store, interval_s: float) -> Any:
    return ObservationWriter(store, "panda", interval_s)  # type: ignore[arg-type]


def test_flush_due_waits_for_the_interval_and_flush_writes_at_once():
    store, robot = Store(), FakeRobot()
    observations = writer(store, interval_s=60)
    observations(robot.observe())
    assert observations.flush_due() == 0 and store.batches == []
    assert observations.flush() == 2  # the robot and the one brick
    assert [r.entity for r in store.batches[0]] == ["panda", "red"]


def test_a_refused_batch_stays_pending_for_the_next_flush():
    store, robot = Store(), FakeRobot()
    observations = writer(store, interval_s=0)
    observations(robot.observe())
    store.down = True
    with pytest.raises(GraphUnavailableError):
        observations.flush_due()
    store.down = False
    time.sleep(0.001)
    observations(robot.observe())
    assert observations.flush_due() == 4 and observations.written == 4
