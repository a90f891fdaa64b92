"""The Observed events: where the robot and the objects were, each entity's chained in time order.

A part of the graph store (``GraphStore.observations``) on the store's backend; its queries are in
``cypher.py`` (``WRITE_OBSERVATIONS`` draws the chain).
"""

from __future__ import annotations

from collections.abc import Sequence

from instructo.errors import ValidationError
from instructo.kg import codec, cypher
from instructo.kg.backend import GraphBackend
from instructo.kg.records import ObservationRecord


class Observations:
    """Writes and reads of Observed events; the entities they are of must be in the graph."""

    def __init__(self, backend: GraphBackend) -> None:
        self._backend = backend
        self._kinds: dict[str, str] = {}  # entity name -> 'agent' or 'object', read when a name is new

    def forget_entities(self) -> None:
        """Read the entities from the graph again before the next write (the graph was dropped)."""
        self._kinds.clear()

    def write(self, records: Sequence[ObservationRecord]) -> int:
        """Store a batch of Observed events, each chained after its entity's previous one."""
        if not records:
            return 0
        kinds = self._kinds
        unknown = {r.entity for r in records} - kinds.keys()
        if unknown:
            kinds = self._refresh_entities()
            unknown -= kinds.keys()
        if unknown:
            raise ValidationError(
                f"observations of unknown entities {sorted(unknown)}; the graph knows {sorted(kinds)}"
            )
        by_entity: dict[str, list[ObservationRecord]] = {}
        for record in records:
            by_entity.setdefault(record.entity, []).append(record)
        chains, index = [], 0
        for entity, rows in by_entity.items():
            rows.sort(key=lambda r: (r.robot_time, r.timestamp))
            encoded = []
            for record in rows:
                index += 1
                encoded.append({"index": index, "props": codec.observation_props(record)})
            last = rows[-1]
            entity_props = (
                {"tip_translation": list(last.translation), "tip_orientation": list(last.orientation)}
                if kinds[entity] == "agent"
                else {}
            )
            chains.append({"entity": entity, "rows": encoded, "entity_props": entity_props})
        self._backend.query(cypher.WRITE_OBSERVATIONS, {"count": index, "chains": chains})
        return index

    def _refresh_entities(self) -> dict[str, str]:
        self._kinds = {str(name): str(kind) for name, kind in self._backend.query(cypher.ENTITY_KINDS).rows}
        return self._kinds

    def latest(self) -> dict[str, ObservationRecord]:
        """Each entity's newest observation, by entity name."""
        rows = self._backend.query(cypher.LATEST_OBSERVATIONS).rows
        return {name: codec.observation_record(props) for name, props in rows}

    def latest_sighting(self, entity: str, sources: Sequence[str]) -> ObservationRecord | None:
        """The newest Observed event of ``entity`` written by perception (its ``source`` one of ``sources``)."""
        params = {
            "entity": codec.name(entity, "entity name"),
            "sources": [codec.name(s, "source") for s in sources],
        }
        rows = self._backend.query(cypher.LATEST_SIGHTING, params).rows
        return codec.observation_record(rows[0][0]) if rows else None

    def history(self, entity: str, *, since: float = 0.0, limit: int = 1000) -> list[ObservationRecord]:
        """The observations of ``entity`` taken at or after ``since`` (epoch s), oldest first."""
        params = {"entity": entity, "since": float(since), "limit": codec.whole(limit, "limit")}
        rows = self._backend.query(cypher.OBSERVATION_HISTORY, params).rows
        return [codec.observation_record(row[0]) for row in rows]

    def at(self, entity: str, at: float) -> ObservationRecord | None:
        """The newest observation of ``entity`` taken at or before ``at`` (epoch s), if any."""
        params = {"entity": codec.name(entity, "entity name"), "at": float(at)}
        rows = self._backend.query(cypher.OBSERVATION_AT, params).rows
        return codec.observation_record(rows[0][0]) if rows else None

    def count(self) -> int:
        return int(self._backend.query(cypher.COUNT_OBSERVATIONS).rows[0][0])
