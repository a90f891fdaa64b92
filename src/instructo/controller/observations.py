"""Robot observations into the graph: one Observed event per entity, written in batches."""

from __future__ import annotations

import threading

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
    """Collects observations from the robot's thread; the controller flushes them to the graph."""

    def __init__(self, store: GraphStore, agent: str) -> None:
        self.store, self.agent = store, agent
        self._pending: list[Observation] = []
        self._lock = threading.Lock()
        self.written = 0

    def __call__(self, observation: Observation) -> None:
        with self._lock:
            self._pending.append(observation)

    def flush(self) -> int:
        with self._lock:
            batch, self._pending = self._pending, []
        if not batch:
            return 0
        records = [r for observation in batch for r in observation_records(self.agent, observation)]
        try:
            self.written += self.store.write_observations(records)
        except Exception:
            with self._lock:  # keep them for the next flush
                self._pending[:0] = batch
            raise
        return len(records)
