"""Robot observations into the graph: one Observed event per entity, written in batches."""

from __future__ import annotations

import threading
import time

from instructo.kg.records import ObservationRecord
from instructo.kg.store import GraphStore
from instructo.robot.interface import Observation


def observation_records(agent: str, observation: Observation) -> list[ObservationRecord]:
    """The robot's reading and each object's, as graph records."""
    records = [
        ObservationRecord(
            entity=agent,
            timestamp=observation.wall_time,
            robot_time=observation.time,
            translation=observation.tip.translation,
            orientation=observation.tip.orientation,
            joint_positions=observation.joint_positions,
            suction=observation.suction,
            held_object=observation.held_object,
        )
    ]
    records += [
        ObservationRecord(
            entity=state.name,
            timestamp=observation.wall_time,
            robot_time=observation.time,
            translation=state.pose.translation,
            orientation=state.pose.orientation,
            held=state.held,
        )
        for state in observation.objects
    ]
    return records


class ObservationWriter:
    """Collects observations from the robot's thread; the controller flushes them to the graph,
    every ``interval_s`` seconds (wall clock) and whenever a task ends."""

    def __init__(self, store: GraphStore, agent: str, interval_s: float = 0.5) -> None:
        self.store, self.agent, self.interval_s = store, agent, interval_s
        self._pending: list[Observation | ObservationRecord] = []
        self._lock = threading.Lock()
        self._last_flush = time.monotonic()
        self.written = 0

    def __call__(self, observation: Observation) -> None:
        with self._lock:
            self._pending.append(observation)

    def add(self, record: ObservationRecord) -> None:
        """One more record (what a Perception step saw), written in order with the robot's readings."""
        with self._lock:
            self._pending.append(record)

    def flush_due(self) -> int:
        """Flush if ``interval_s`` has passed since the last flush; the records written."""
        if time.monotonic() - self._last_flush < self.interval_s:
            return 0
        return self.flush()

    def flush(self) -> int:
        """Write every pending observation to the graph now; the records written.

        If the graph refuses them they stay pending for the next flush."""
        self._last_flush = time.monotonic()
        with self._lock:
            batch, self._pending = self._pending, []
        if not batch:
            return 0
        records = [
            r
            for item in batch
            for r in ([item] if isinstance(item, ObservationRecord) else observation_records(self.agent, item))
        ]
        try:
            self.written += self.store.write_observations(records)
        except Exception:
            with self._lock:  # keep them for the next flush
                self._pending[:0] = batch
            raise
        return len(records)
