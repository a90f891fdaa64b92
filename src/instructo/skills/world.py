"""The world model: the latest Observed record of the robot and of each object, as the graph holds them.

The skills read the world through it, never the robot: conditions (``Holding?``, a target
reached) read the robot's latest record, and object-centric targets the object's latest sighting
(what perception saw of it) with the object's model from its Object node. It is the graph's
write-through cache::

    robot.subscribe ──► WorldModel.__call__ ─┐            ┌─► latest(entity), robot
    tick's reading  ──► WorldModel.note ─────┼─► cache ───┤   sighting(name) ─► located(name, model)
                                             │    │       │   last_seen() ─► a Perception goal's data
    Perception step ──► WorldModel.sighted ──┘    │       └─ a miss reads the graph (path traversal)
                                                  └─ pending ─► flush ─► Observations.write (the graph's)

What is added with ``__call__`` and ``sighted`` goes to the graph (in batches, every ``interval_s``
and whenever a task ends); the reading the controller takes for each tick (``note``) only
refreshes the cache, so that the graph gets the robot at its observation rate, not the tick rate.
A refused batch stays pending for the next flush, so nothing is lost while the graph is away.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterable, Mapping

from instructo.geometry import Pose, Vector3
from instructo.kg.observations import Observations
from instructo.kg.records import ObjectRecord, ObservationRecord
from instructo.perception.model import key_point
from instructo.robot.interface import Observation, PerceivedObject

__all__ = [
    "CLOSED",
    "RESET",
    "ROBOT",
    "SIGHTING_SOURCES",
    "WorldModel",
    "observation_records",
    "perceived_at",
    "robot_record",
    "sighting_record",
]

ROBOT = "robot"  # the source of the robot's own readings (joints, tip, suction; and the simulator's objects)
RESET = "reset"  # the world as it starts afresh from its scene (``Session(world="fresh")``, ``instructo demo``)
CLOSED = "closed"  # the world as a session that closed cleanly left it (the next one starts afresh)
#: The sources of sightings: perception from the camera's images, the simulator's ground truth, or a
#: held object's pose known from the grasp (the tool's pose and the lock).
SIGHTING_SOURCES = ("camera", "simulator", "grasp", "perception")


def robot_record(agent: str, observation: Observation) -> ObservationRecord:
    """The robot's own part of a reading (tip, joints, suction, what it holds), as a graph record."""
    return ObservationRecord(
        entity=agent,
        timestamp=observation.wall_time,
        robot_time=observation.time,
        translation=observation.tip.translation,
        orientation=observation.tip.orientation,
        joint_positions=observation.joint_positions,
        suction=observation.suction,
        held_object=observation.held_object,
        source=ROBOT,
    )


def observation_records(agent: str, observation: Observation) -> list[ObservationRecord]:
    """The robot's reading and each object's, as graph records (source "robot")."""
    records = [robot_record(agent, observation)]
    records += [
        ObservationRecord(
            entity=state.name,
            timestamp=observation.wall_time,
            robot_time=observation.time,
            translation=state.pose.translation,
            orientation=state.pose.orientation,
            held=state.held,
            source=ROBOT,
        )
        for state in observation.objects
    ]
    return records


def sighting_record(seen: PerceivedObject, reading: Observation) -> ObservationRecord:
    """What perception saw of an object, as an Observed record stamped with the robot's reading."""
    return ObservationRecord(
        entity=seen.name,
        timestamp=reading.wall_time,
        robot_time=reading.time,
        translation=seen.pose.translation,
        orientation=seen.pose.orientation,
        held=seen.held,
        source=seen.source,
        residual=seen.residual,
    )


def perceived_at(sighting: ObservationRecord, model: ObjectRecord) -> PerceivedObject:
    """The object where ``sighting`` puts it, with the affordances and key point of ``model``
    (its Object node's attributes, in the object's frame) carried to that pose."""
    X_WO = Pose(sighting.translation, sighting.orientation)
    affordances: tuple[Vector3, ...] = tuple(X_WO.transform_point(p_O) for p_O in model.affordances)
    return PerceivedObject(
        name=sighting.entity,
        pose=X_WO,
        affordances=affordances,
        key_point=key_point(affordances),
        held=bool(sighting.held),
        source=sighting.source or "perception",
        residual=sighting.residual,
    )


class WorldModel:
    """The latest records of one robot's world (see the module docstring). Thread-safe."""

    def __init__(self, observations: Observations | None, agent: str, interval_s: float = 0.5) -> None:
        """``observations``: the graph's (``GraphStore.observations``); None: a world kept in process
        only (a tree driven without a graph, in tests)."""
        self.observations, self.agent, self.interval_s = observations, agent, interval_s
        self._lock = threading.Lock()
        self._latest: dict[str, ObservationRecord] = {}
        self._sightings: dict[str, ObservationRecord] = {}
        self._held: dict[str, float] = {}  # object -> when (epoch s) a record last showed it held
        self._pending: list[ObservationRecord] = []
        self._last_flush = time.monotonic()
        self.written = 0
        if observations is not None:
            self._add(observations.latest().values(), persist=False)

    # --- what comes in ------------------------------------------------------------------------

    def __call__(self, observation: Observation) -> None:
        """A reading from the robot's thread: into the cache, and queued for the graph."""
        self._add(observation_records(self.agent, observation), persist=True)

    def note(self, observation: Observation) -> None:
        """The robot's record of the reading taken for a tick (what the conditions read): into the
        cache only (the graph has the robot's stream, objects and all)."""
        self._add([robot_record(self.agent, observation)], persist=False)

    def sighted(self, seen: PerceivedObject, reading: Observation) -> ObservationRecord:
        """What a Perception step saw: the object's latest sighting, queued for the graph in order
        with the robot's readings."""
        record = sighting_record(seen, reading)
        self._add([record], persist=True)
        return record

    def add(self, record: ObservationRecord) -> None:
        """One more record, into the cache and queued for the graph."""
        self._add([record], persist=True)

    def _add(self, records: Iterable[ObservationRecord], *, persist: bool) -> None:
        with self._lock:
            for record in records:
                self._latest[record.entity] = record
                if record.source in SIGHTING_SOURCES:
                    self._sightings[record.entity] = record
                held = record.held_object if record.entity == self.agent else record.entity if record.held else None
                if held is not None:
                    self._held[held] = max(self._held.get(held, record.timestamp), record.timestamp)
                if persist:
                    self._pending.append(record)

    # --- what the skills read -------------------------------------------------------------------

    def latest(self, entity: str) -> ObservationRecord | None:
        """The newest record of ``entity`` (the robot or an object), whatever its source."""
        with self._lock:
            return self._latest.get(entity)

    @property
    def robot(self) -> ObservationRecord | None:
        """The robot's latest record: tip pose, joints, suction and what it holds."""
        return self.latest(self.agent)

    def sighting(self, name: str) -> ObservationRecord | None:
        """The newest sighting of object ``name`` (a record perception wrote); read from the graph
        when this process has seen none yet."""
        with self._lock:
            known = self._sightings.get(name)
        if known is not None or self.observations is None:
            return known
        found = self.observations.latest_sighting(name, SIGHTING_SOURCES)
        if found is not None:
            with self._lock:
                self._sightings.setdefault(name, found)
        return found

    def last_seen(self) -> dict[str, Pose]:
        """Where each object was last seen (its latest sighting; an object never sighted: its latest
        record of any source, such as the scene's at a reset), by name: what a Perception goal
        carries, so the camera can tell objects of one colour and shape apart."""
        with self._lock:
            names = [name for name in self._latest if name != self.agent]
        found: dict[str, Pose] = {}
        for name in names:
            record = self.sighting(name) or self.latest(name)
            if record is not None:
                found[name] = Pose(record.translation, record.orientation)
        return found

    def held_since(self, name: str, timestamp: float) -> bool:
        """Whether a record taken after ``timestamp`` (epoch s) showed ``name`` held (moved by the robot)."""
        with self._lock:
            return self._held.get(name, -math.inf) >= timestamp

    def located(self, name: str, model: ObjectRecord) -> PerceivedObject | None:
        """Object ``name`` where its latest sighting puts it, with the affordances and key point of
        ``model`` (its Object node's attributes, in the object's frame) carried to that pose."""
        record = self.sighting(name)
        return perceived_at(record, model) if record is not None else None

    def snapshot(self) -> Mapping[str, ObservationRecord]:
        """Every entity's newest record (a copy)."""
        with self._lock:
            return dict(self._latest)

    # --- to the graph ---------------------------------------------------------------------------

    def flush_due(self) -> int:
        """Flush if ``interval_s`` has passed since the last flush; the records written."""
        if time.monotonic() - self._last_flush < self.interval_s:
            return 0
        return self.flush()

    def flush(self) -> int:
        """Write every pending record to the graph now; the records written.

        If the graph refuses them they stay pending for the next flush."""
        self._last_flush = time.monotonic()
        with self._lock:
            batch, self._pending = self._pending, []
        if not batch or self.observations is None:
            return 0
        try:
            self.written += self.observations.write(batch)
        except Exception:
            with self._lock:  # keep them for the next flush
                self._pending[:0] = batch
            raise
        return len(batch)
