"""The world model: the graph's latest records, written through in batches, read back by the skills."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import pytest

from instructo.errors import GraphUnavailableError
from instructo.geometry import Pose
from instructo.kg.records import ObjectRecord, ObservationRecord
from instructo.robot.interface import PerceivedObject
from instructo.skills.world import ROBOT, WorldModel

from ..fakes import FakeRobot

RED = ObjectRecord("red", "red", (0.04, 0.04, 0.05), affordances=((0.0, 0.0, 0.025), (0.02, 0.0, 0.0)))


class Store:
    """The three members of the graph's Observations the world model writes and reads through."""

    def __init__(
        self,
        latest: dict[str, ObservationRecord] | None = None,
        sightings: dict[str, ObservationRecord] | None = None,
    ) -> None:
        self.batches: list[list[ObservationRecord]] = []
        self.down = False
        self.records, self.sightings = latest or {}, sightings or {}
        self.sighting_reads: list[str] = []

    def write(self, records: list[ObservationRecord]) -> int:
        if self.down:
            raise GraphUnavailableError("graph down")
        self.batches.append(records)
        return len(records)

    def latest(self) -> dict[str, ObservationRecord]:
        return dict(self.records)

    def latest_sighting(self, entity: str, sources: Any) -> ObservationRecord | None:
        self.sighting_reads.append(entity)
        record = self.sightings.get(entity)
        return record if record is not None and record.source in sources else None


def world(store: Store, interval_s: float = 60) -> WorldModel:
    return WorldModel(store, "panda", interval_s)  # type: ignore[arg-type]


def test_flush_due_waits_for_the_interval_and_flush_writes_at_once():
    store, robot = Store(), FakeRobot()
    observations = world(store)
    observations(robot.observe())
    assert observations.flush_due() == 0 and store.batches == []
    assert observations.flush() == 2  # the robot and the one brick
    assert [(r.entity, r.source) for r in store.batches[0]] == [("panda", ROBOT), ("red", ROBOT)]


def test_a_refused_batch_stays_pending_for_the_next_flush():
    store, robot = Store(), FakeRobot()
    observations = world(store, interval_s=0)
    observations(robot.observe())
    store.down = True
    with pytest.raises(GraphUnavailableError):
        observations.flush_due()
    store.down = False
    time.sleep(0.001)
    observations(robot.observe())
    assert observations.flush_due() == 4 and observations.written == 4


def test_the_cache_is_written_through_and_a_tick_reading_stays_in_process():
    store, robot = Store(), FakeRobot()
    model = world(store)
    model.note(robot.observe())
    assert model.robot is not None and model.robot.translation == robot.tip.translation
    robot.held = "red"
    model.note(robot.observe())
    assert model.robot.held_object == "red"  # read back at once ...
    assert model.flush() == 0  # ... and not sent: the graph gets the robot's own stream


def test_targets_come_from_the_latest_sighting_with_the_object_nodes_affordances():
    store, robot = Store(), FakeRobot()
    model = world(store)
    turned = Pose((0.5, 0.1, 0.025), (0.0, 0.0, 0.7071068, 0.7071068))  # a quarter turn about z
    seen = PerceivedObject("red", turned, (), (0.0, 0.0, 0.0), False, source="camera", residual=0.0004)
    model.sighted(seen, robot.observe())
    located = model.located("red", RED)
    assert located is not None and located.source == "camera" and located.residual == pytest.approx(0.0004)
    assert located.affordances[0] == pytest.approx((0.5, 0.1, 0.05))  # the top: carried to the pose
    assert located.affordances[1] == pytest.approx((0.5, 0.12, 0.025))  # +x of the brick is +y of W
    assert located.key_point == pytest.approx((0.5, 0.1, 0.05))
    model(robot.observe())  # the robot's newer reading of red does not replace the sighting
    assert model.located("red", RED).pose.translation == pytest.approx(turned.translation)  # type: ignore[union-attr]
    [batch] = [store.batches[0]] if model.flush() else [[]]
    assert [r.source for r in batch] == ["camera", ROBOT, ROBOT]


def test_a_sighting_this_process_has_not_seen_is_read_from_the_graph():
    sighting = ObservationRecord("red", 1.0, 1.0, (0.6, 0.0, 0.025), (0.0, 0.0, 0.0, 1.0), source="camera")
    reading = dataclasses.replace(sighting, timestamp=2.0, translation=(0.61, 0.0, 0.025), source=ROBOT)
    store = Store({"red": reading}, sightings={"red": sighting})
    model = world(store)
    assert model.latest("red") == reading  # seeded from the graph's latest records: no sighting among them
    located = model.located("red", RED)
    assert located is not None and located.pose.translation == sighting.translation
    assert store.sighting_reads == ["red"]  # read from the graph ...
    model.located("red", RED)
    assert store.sighting_reads == ["red"]  # ... once, then from the cache
    assert model.located("blue", RED) is None


def test_what_the_robot_held_after_its_sighting_is_known():
    store, robot = Store(), FakeRobot()
    model = world(store)
    seen = PerceivedObject("red", Pose((0.55, 0.2, 0.025)), (), (0.0, 0.0, 0.0), False, source="camera")
    sighting = model.sighted(seen, robot.observe())
    assert not model.held_since("red", sighting.timestamp)
    time.sleep(0.001)
    robot.held = "red"
    model(robot.observe())
    assert model.held_since("red", sighting.timestamp)


def test_last_seen_is_each_objects_sighting_or_else_its_latest_record():
    sighting = ObservationRecord("red", 1.0, 1.0, (0.6, 0.0, 0.025), (0.0, 0.0, 0.0, 1.0), source="camera")
    moved = dataclasses.replace(sighting, timestamp=2.0, translation=(0.3, 0.2, 0.025), source=ROBOT)
    reset = ObservationRecord("blue", 0.5, 0.0, (0.4, -0.1, 0.015), (0.0, 0.0, 0.0, 1.0), source="reset")
    store = Store({"red": moved, "blue": reset}, sightings={"red": sighting})
    last = world(store).last_seen()
    assert set(last) == {"red", "blue"}  # never the robot itself
    assert last["red"].translation == sighting.translation  # what the camera saw, not the robot's reading
    assert last["blue"].translation == reset.translation  # never sighted: where the scene put it
