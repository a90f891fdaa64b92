"""The graph store: the one interface through which instructo reads and writes its knowledge graph.

Everything is validated before it is written, and each write is one atomic
query, so a refused write changes nothing and an acknowledged write is whole.
The Cypher lives in ``cypher.py``; the database behind it is a ``GraphBackend``.
"""

from __future__ import annotations

import json
import math
import re
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from datetime import UTC, datetime
from typing import Any

from instructo.errors import GraphError, ValidationError
from instructo.kg import cypher
from instructo.kg.backend import GraphBackend, QueryResult
from instructo.kg.records import (
    ALLOWED_TRANSITIONS,
    AgentRecord,
    ContextObject,
    ObjectRecord,
    ObservationRecord,
    SkillKind,
    SkillNode,
    SkillRecord,
    TaskContext,
    TaskRecord,
    TaskRequest,
    TaskStatus,
)

_SESSION_ID = re.compile(r"[A-Za-z0-9_.:-]{1,64}")
_INSERTABLE_STATUSES = (TaskStatus.QUEUED, TaskStatus.SUCCEEDED, TaskStatus.FAILED)
_SKILL_NODE_KINDS = ("step", "condition", "sequence")


class GraphStore:
    """Typed reads and writes of the skill-centric knowledge graph."""

    def __init__(self, backend: GraphBackend, *, on_close: Callable[[], None] | None = None) -> None:
        self._backend = backend
        self._on_close = on_close
        self._entity_kinds: dict[str, str] = {}
        self.ensure_schema()

    @property
    def location(self) -> str:
        return self._backend.location

    def ensure_schema(self) -> None:
        """Indexes, the schema version (a version 1 graph is migrated) and the id counters (idempotent)."""
        for label, prop in cypher.INDEXES:
            self._backend.ensure_index(label, prop)
        (version,), *_ = self._backend.query(cypher.ENSURE_SCHEMA_VERSION, {"version": cypher.SCHEMA_VERSION}).rows
        if version == 1:  # counters on the nodes: moved onto their edges before anything counts
            self._backend.query(cypher.MIGRATE_1_TO_2)
            version = 2
        if version != cypher.SCHEMA_VERSION:
            raise GraphError(
                f"the graph at {self.location} has schema version {version}; this instructo "
                f"reads version {cypher.SCHEMA_VERSION}"
            )
        self._backend.query(cypher.ENSURE_COUNTERS)

    def close(self) -> None:
        self._backend.close()
        if self._on_close is not None:
            self._on_close()
            self._on_close = None

    def __enter__(self) -> GraphStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def cypher(self, query: str, params: Mapping[str, Any] | None = None, *, write: bool = False) -> QueryResult:
        """Run a query of the user's own (``instructo graph``); read-only unless ``write``."""
        return self._backend.query(query, params, read_only=not write)

    def drop(self) -> None:
        """Delete every node and edge, then recreate the schema (tests and resets)."""
        self._backend.drop_graph()
        self._entity_kinds.clear()
        self.ensure_schema()

    # --- agents and objects ----------------------------------------------------------------

    def add_agent(self, agent: AgentRecord) -> AgentRecord:
        props = {
            "name": _name(agent.name, "agent name"),
            "joint_names": [_name(j, "joint name") for j in agent.joint_names],
            "tip_translation": _vector(agent.tip_translation, 3, "tip_translation"),
            "tip_orientation": _vector(agent.tip_orientation, 4, "tip_orientation"),
        }
        rows = self._backend.query(cypher.ADD_AGENT, {"name": agent.name, "props": props}).rows
        if not rows:
            raise self._duplicate_entity(agent.name)
        self._entity_kinds[agent.name] = "agent"
        return _agent(rows[0][0])

    def add_object(self, obj: ObjectRecord) -> ObjectRecord:
        if not isinstance(obj.mass, int | float) or not obj.mass > 0:
            raise ValidationError(f"object mass must be a positive number of kg, got {obj.mass!r}")
        props = {
            "name": _name(obj.name, "object name"),
            "color": _name(obj.color, "object color"),
            "size": _vector(obj.size, 3, "size"),
            "centroid": _vector(obj.centroid, 3, "centroid"),
            "affordances": _flat_points(obj.affordances, "affordances"),
            "mesh": _flat_points(obj.mesh, "mesh"),
            "mass": float(obj.mass),
        }
        rows = self._backend.query(cypher.ADD_OBJECT, {"name": obj.name, "props": props}).rows
        if not rows:
            raise self._duplicate_entity(obj.name)
        self._entity_kinds[obj.name] = "object"
        return _object(rows[0][0])

    def register_scene(
        self, agent: AgentRecord, objects: Iterable[ObjectRecord]
    ) -> tuple[AgentRecord, list[ObjectRecord]]:
        """Add the agent and objects the graph does not know yet; keep the ones it does."""
        known_agents = {a.name: a for a in self.agents()}
        known_objects = {o.name: o for o in self.objects()}
        stored_agent = known_agents.get(agent.name) or self.add_agent(agent)
        stored = [known_objects.get(o.name) or self.add_object(o) for o in objects]
        return stored_agent, stored

    def agents(self) -> list[AgentRecord]:
        return [_agent(row[0]) for row in self._backend.query(cypher.LIST_AGENTS).rows]

    def objects(self) -> list[ObjectRecord]:
        return [_object(row[0]) for row in self._backend.query(cypher.LIST_OBJECTS).rows]

    def _duplicate_entity(self, name: str) -> ValidationError:
        return ValidationError(
            f"the graph already has an agent or object named {name!r}; names must be unique "
            f"(known: {', '.join(sorted(self._refresh_entities())) or 'none'})"
        )

    def _refresh_entities(self) -> dict[str, str]:
        self._entity_kinds = {a.name: "agent" for a in self.agents()}
        self._entity_kinds.update({o.name: "object" for o in self.objects()})
        return self._entity_kinds

    # --- skills ----------------------------------------------------------------------------

    def add_skill(self, skill: SkillRecord) -> SkillRecord:
        """Store a skill and its tree; refuses a name the library already has."""
        if not isinstance(skill.kind, SkillKind):
            raise ValidationError(f"skill kind must be one of {[k.value for k in SkillKind]}")
        props = {
            "name": _name(skill.name, "skill name"),
            "kind": skill.kind.value,
            "signature": _text(skill.signature, "signature"),
            "description": _text(skill.description, "description"),
            "params_json": _json(skill.params, "skill params"),
            "roles": [_name(r, "role") for r in skill.roles],
            "learned_from": [_int(t, "learned_from task id") for t in skill.learned_from],
            "timestamp": time.time(),
        }
        nodes = _flatten_tree(skill.children)
        params: dict[str, Any] = {"name": skill.name, "props": props}
        if nodes:
            params |= {"nodes": nodes, "size": 1 + len(nodes), "learned_from": props["learned_from"]}
            result = self._backend.query(cypher.ADD_SKILL, params)
            created = result.nodes_created > 0
        else:
            created = bool(self._backend.query(cypher.ADD_LEAF_SKILL, params).rows)
        if not created:
            raise ValidationError(
                f"the library already has a skill named {skill.name!r}; choose another name "
                f"(taken: {', '.join(s.name for s in self.library())})"
            )
        stored = self.skill(skill.name)
        assert stored is not None
        return stored

    def skill(self, name: str) -> SkillRecord | None:
        rows = self._backend.query(cypher.GET_SKILL, {"name": name}).rows
        return _skill(rows[0][0], rows[0][1]) if rows else None

    def forget_skill(self, name: str) -> SkillRecord:
        """Remove the saved (custom) skill ``name`` from the library; refuses a built-in one.

        The tasks that used it keep their history: the skill stays in the graph, out of the
        library, as a ``ForgottenSkill`` with its tree, its ``USES`` and ``LEARNED_FROM`` edges."""
        skill = self.skill(_name(name, "skill name"))
        if skill is None:
            raise ValidationError(f"the library has no skill named {name!r}")
        if skill.kind is not SkillKind.CUSTOM:
            raise ValidationError(f"{name} is a built-in {skill.kind.value} skill; only saved skills can be forgotten")
        rows = self._backend.query(cypher.FORGET_SKILL, {"name": name, "now": time.time()}).rows
        if not rows:  # forgotten by another session meanwhile
            raise ValidationError(f"the library has no skill named {name!r}")
        return skill

    def library(self) -> list[SkillRecord]:
        """Every skill with its tree, in the order they were added."""
        skills = [_skill(row[0], row[1]) for row in self._backend.query(cypher.LOAD_LIBRARY).rows]
        return sorted(skills, key=lambda s: s.element_id or 0)

    def record_evaluation(self, name: str, summary: Mapping[str, Any]) -> None:
        """Keep an evaluation's summary on the skill (``success_rate`` in it, 0-1); the last one wins."""
        rate = summary.get("success_rate")
        if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0.0 <= rate <= 1.0:
            raise ValidationError(f"an evaluation needs a success_rate from 0 to 1, got {rate!r}")
        params = {
            "name": _name(name, "skill name"),
            "evaluation_json": _json(summary, "evaluation"),
            "success_rate": float(rate),
            "now": time.time(),
        }
        if not self._backend.query(cypher.RECORD_EVALUATION, params).rows:
            raise ValidationError(f"no skill {name!r}; the library has {[s.name for s in self.library()]}")

    # --- tasks -----------------------------------------------------------------------------

    def insert_task(self, request: TaskRequest, *, request_id: str | None = None) -> TaskRecord:
        """Write a Tasked event linked to its agent, skill and objects.

        ``request_id`` makes the insert idempotent: retrying with the same id returns the task
        the first attempt made instead of a second one.
        """
        if request.status not in _INSERTABLE_STATUSES:
            raise ValidationError(
                f"a new task may start as {[s.value for s in _INSERTABLE_STATUSES]}, not {request.status!r}"
            )
        names = [_name(name, "object name") for _, name in request.objects]
        roles = {name: _name(role, "object role") for role, name in request.objects}
        if len(roles) != len(names):
            raise ValidationError(f"an object may play one role in a task; got {request.objects}")
        now = time.time()
        request_id = request_id or uuid.uuid4().hex
        props = {
            "skill": _name(request.skill, "skill name"),
            "signature": _text(request.signature, "signature"),
            "agent": _name(request.agent, "agent name"),
            "params_json": _json(request.params, "task params"),
            "objects": names,
            "roles": [role for role, _ in request.objects],
            "status": request.status.value,
            "reason": _text(request.reason, "reason"),
            "source": _name(request.source, "source"),
            "session": _session(request.session) if request.session else "",
            "timestamp": now,
            "time_iso": iso_time(now),
            "updated": now,
            "request_id": request_id,
        }
        if request.status.terminal:
            props |= {"started": now, "finished": now}
        params = {
            "request_id": request_id,
            "agent": request.agent,
            "skill": request.skill,
            "object_names": names,
            "roles": roles,
            "props": props,
        }
        _check_keys(props, cypher.TASK_PROPERTIES)
        rows = self._backend.query(cypher.INSERT_TASK, params).rows
        if rows:  # the reply is kept short: the rest of the record is what we sent
            element_id, seq, kind = rows[0]
            return _task({**props, "element_id": element_id, "seq": seq, "kind": kind})
        existing = self._backend.query(cypher.FIND_TASK_BY_REQUEST, {"request_id": request_id}).rows
        if existing:
            return _task(existing[0][0])
        raise self._unknown_references(request)

    def _unknown_references(self, request: TaskRequest) -> ValidationError:
        agents = [a.name for a in self.agents()]
        if request.agent not in agents:
            return ValidationError(f"unknown agent {request.agent!r}; the graph knows {agents}")
        skills = [s.name for s in self.library()]
        if request.skill not in skills:
            return ValidationError(f"unknown skill {request.skill!r}; the library has {skills}")
        objects = [o.name for o in self.objects()]
        missing = [name for _, name in request.objects if name not in objects]
        return ValidationError(f"unknown object(s) {missing}; the graph knows {objects}")

    def task(self, element_id: int) -> TaskRecord:
        rows = self._backend.query(cypher.GET_TASK, {"id": _int(element_id, "task id")}).rows
        if not rows:
            raise ValidationError(f"no task with element id {element_id}")
        return _task(rows[0][0])

    def task_by_request(self, request_id: str) -> TaskRecord | None:
        """The task an ``insert_task(..., request_id=...)`` made, if any."""
        rows = self._backend.query(cypher.FIND_TASK_BY_REQUEST, {"request_id": _name(request_id, "request id")}).rows
        return _task(rows[0][0]) if rows else None

    def claim_request_key(self, key: str, fingerprint: str, request: str) -> tuple[str, str]:
        """Bind ``key`` to ``fingerprint`` (and a description, ``request``) unless it is bound already;
        the (fingerprint, request) it is bound to, atomically (one write: two claims cannot both win)."""
        params = {
            "key": _name(key, "request key"),
            "fingerprint": _name(fingerprint, "fingerprint"),
            "request": _text(request, "request"),
            "now": time.time(),
        }
        (bound, described), *_ = self._backend.query(cypher.CLAIM_REQUEST_KEY, params).rows
        return str(bound), str(described)

    def task_by_seq(self, seq: int) -> TaskRecord:
        rows = self._backend.query(cypher.GET_TASK_BY_SEQ, {"seq": _int(seq, "task number")}).rows
        if not rows:
            raise ValidationError(f"no task #{seq}")
        return _task(rows[0][0])

    def poll_tasks(
        self,
        after: int = 0,
        *,
        agent: str | None = None,
        statuses: Sequence[TaskStatus] | None = None,
        limit: int = 100,
    ) -> list[TaskRecord]:
        """Tasks with element id above the cursor ``after``, in the order the graph got them."""
        params = {
            "after": _int(after, "cursor"),
            "agent": agent,
            "statuses": [TaskStatus(s).value for s in statuses] if statuses is not None else None,
            "limit": _int(limit, "limit"),
        }
        return [_task(row[0]) for row in self._backend.query(cypher.POLL_TASKS, params).rows]

    def tasks_changed(self, since: float, *, limit: int = 1000) -> list[TaskRecord]:
        """Tasks written or changed at or after ``since`` (epoch s, the writer's clock), oldest first.

        A watcher polls this with a little overlap and drops what it has seen: a change made on
        another machine with a slower clock, or committed just after a poll, is still found."""
        if isinstance(since, bool) or not isinstance(since, int | float) or not math.isfinite(since):
            raise ValidationError(f"since must be a finite number of epoch seconds, got {since!r}")
        params = {"since": float(since), "limit": _int(limit, "limit")}
        return [_task(row[0]) for row in self._backend.query(cypher.TASKS_CHANGED, params).rows]

    def task_versions_changed(self, since: float, *, limit: int = 1000) -> list[tuple[int, float | None, str]]:
        """``tasks_changed`` as (element id, updated, status) only: which tasks, not the tasks."""
        if isinstance(since, bool) or not isinstance(since, int | float) or not math.isfinite(since):
            raise ValidationError(f"since must be a finite number of epoch seconds, got {since!r}")
        params = {"since": float(since), "limit": _int(limit, "limit")}
        return [(row[0], row[1], row[2]) for row in self._backend.query(cypher.TASK_VERSIONS_CHANGED, params).rows]

    def tasks_by_id(self, element_ids: Sequence[int]) -> list[TaskRecord]:
        """The tasks with these element ids (those that exist), in no particular order."""
        ids = [_int(i, "task id") for i in element_ids]
        return [_task(row[0]) for row in self._backend.query(cypher.GET_TASKS, {"ids": ids}).rows] if ids else []

    def update_task(
        self,
        element_id: int,
        status: TaskStatus,
        reason: str = "",
        *,
        started: float | None = None,
        finished: float | None = None,
        result: Mapping[str, Any] | None = None,
        warnings: Sequence[str] | None = None,
    ) -> TaskRecord:
        """Move a task to ``status``; refuses transitions the lifecycle does not allow.
        ``warnings``: sentences kept on the Tasked event (a list of strings, ``t.warnings``)."""
        status = TaskStatus(status)
        allowed_from = [s.value for s, nexts in ALLOWED_TRANSITIONS.items() if status in nexts]
        extra: dict[str, Any] = {}
        if started is not None:
            extra["started"] = float(started)
        if finished is not None:
            extra["finished"] = float(finished)
        if result is not None:
            extra["result_json"] = _json(result, "task result")
            if isinstance(result.get("frame"), str):
                extra["frame"] = result["frame"]  # its camera frame's file name, found by mark_frames_pruned
        if warnings:
            extra["warnings"] = [_text(w, "warning") for w in warnings]
        params = {
            "id": _int(element_id, "task id"),
            "allowed_from": allowed_from,
            "status": status.value,
            "reason": _text(reason, "reason"),
            "now": time.time(),
            "extra": extra,
        }
        rows = self._backend.query(cypher.UPDATE_TASK_STATUS, params).rows
        if rows:
            return _task(rows[0][0])
        current = self.task(element_id)  # raises for an unknown id
        raise ValidationError(
            f"task {element_id} is {current.status.value}; it cannot become {status.value} (only from {allowed_from})"
        )

    def mark_frames_pruned(self, names: Sequence[str], *, when: float | None = None) -> list[int]:
        """Record that the camera frames ``names`` (file names) were deleted; the seqs of their tasks.

        The tasks keep their records; each gets ``frame_pruned`` (epoch s), once."""
        params = {
            "names": [_name(n, "frame name") for n in names],
            "now": float(when) if when is not None else time.time(),
        }
        if not params["names"]:
            return []
        return [row[0] for row in self._backend.query(cypher.MARK_FRAMES_PRUNED, params).rows]

    def last_tasks(
        self, n: int, *, include_meta: bool = True, session: str | None = None, include_undone: bool = True
    ) -> list[TaskRecord]:
        """The last ``n`` tasks, oldest first; meta and control instructions only if ``include_meta``;
        only those ``session`` sent if it is given; undone ones only if ``include_undone``."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValidationError(f"n must be a whole number >= 0, got {n!r}")
        if session is not None:
            _session(session)
        window = n
        while True:
            params = {
                "n": n,
                "window": window,
                "include_meta": include_meta,
                "session": session,
                "include_undone": include_undone,
            }
            rows = self._backend.query(cypher.LAST_TASKS, params).rows
            if len(rows) == n or window >= self.count_tasks() or n == 0:
                return [_task(row[0]) for row in reversed(rows)]
            window *= 4

    def mark_undone(self, element_id: int, undo_id: int) -> TaskRecord:
        """Record that the undo() task ``undo_id`` undid task ``element_id``: an UNDID edge, and the
        undo's seq as the task's ``undone_by``. Refuses a task undone already, or an undo that is not one."""
        params = {"id": _int(element_id, "task id"), "undo": _int(undo_id, "undo task id"), "now": time.time()}
        rows = self._backend.query(cypher.MARK_UNDONE, params).rows
        if rows:
            return _task(rows[0][0])
        task, undo = self.task(element_id), self.task(undo_id)  # raise for unknown ids
        if undo.skill != "undo":
            raise ValidationError(f"task #{undo.seq} {undo.signature} is not an undo()")
        raise ValidationError(f"task #{task.seq} {task.signature} was undone already, by #{task.undone_by}")

    def task_context(self, element_id: int) -> TaskContext:
        """The task with its agent, skill, objects and the latest observation of each."""
        rows = self._backend.query(cypher.TASK_CONTEXT, {"id": _int(element_id, "task id")}).rows
        if not rows:
            raise ValidationError(f"no task with element id {element_id}")
        task_p, agent_p, agent_obs, skill_p, object_rows = rows[0]
        objects = [
            ContextObject(role, _object(obj), _observation(obs) if obs else None)
            for role, obj, obs in object_rows
            if obj
        ]
        task = _task(task_p)
        order = {name: i for i, (_, name) in enumerate(task.objects)}
        objects.sort(key=lambda c: order.get(c.record.name, len(order)))
        return TaskContext(
            task=task,
            agent=_agent(agent_p),
            agent_latest=_observation(agent_obs) if agent_obs else None,
            skill=_skill(skill_p, []),
            objects=tuple(objects),
        )

    def count_tasks(self) -> int:
        return int(self._backend.query(cypher.COUNT_TASKS).rows[0][0])

    # --- observations ----------------------------------------------------------------------

    def write_observations(self, records: Sequence[ObservationRecord]) -> int:
        """Store a batch of Observed events, each chained after its entity's previous one."""
        if not records:
            return 0
        kinds = self._entity_kinds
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
                encoded.append({"index": index, "props": _observation_props(record)})
            last = rows[-1]
            entity_props = (
                {"tip_translation": list(last.translation), "tip_orientation": list(last.orientation)}
                if kinds[entity] == "agent"
                else {}
            )
            chains.append({"entity": entity, "rows": encoded, "entity_props": entity_props})
        self._backend.query(cypher.WRITE_OBSERVATIONS, {"count": index, "chains": chains})
        return index

    def latest_observations(self) -> dict[str, ObservationRecord]:
        rows = self._backend.query(cypher.LATEST_OBSERVATIONS).rows
        return {name: _observation(props) for name, props in rows}

    def latest_sighting(self, entity: str, sources: Sequence[str]) -> ObservationRecord | None:
        """The newest Observed event of ``entity`` written by perception (its ``source`` one of ``sources``)."""
        params = {"entity": _name(entity, "entity name"), "sources": [_name(s, "source") for s in sources]}
        rows = self._backend.query(cypher.LATEST_SIGHTING, params).rows
        return _observation(rows[0][0]) if rows else None

    def observation_history(self, entity: str, *, since: float = 0.0, limit: int = 1000) -> list[ObservationRecord]:
        params = {"entity": entity, "since": float(since), "limit": _int(limit, "limit")}
        rows = self._backend.query(cypher.OBSERVATION_HISTORY, params).rows
        return [_observation(row[0]) for row in rows]

    def observation_at(self, entity: str, at: float) -> ObservationRecord | None:
        """The newest observation of ``entity`` taken at or before ``at`` (epoch s), if any."""
        params = {"entity": _name(entity, "entity name"), "at": float(at)}
        rows = self._backend.query(cypher.OBSERVATION_AT, params).rows
        return _observation(rows[0][0]) if rows else None

    def count_observations(self) -> int:
        return int(self._backend.query(cypher.COUNT_OBSERVATIONS).rows[0][0])


# --- encoding and validation -------------------------------------------------------------------


def iso_time(epoch_seconds: float) -> str:
    return datetime.fromtimestamp(epoch_seconds, tz=UTC).isoformat(timespec="milliseconds")


def _name(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ValidationError(f"{what} must be a non-empty string, got {value!r}")
    return value


def _session(value: Any) -> str:
    """A session id: 1 to 64 letters, digits, '-', '_', '.' or ':' (a uuid, a client's name)."""
    if not isinstance(value, str) or not _SESSION_ID.fullmatch(value):
        raise ValidationError(
            f"a session id is 1 to 64 letters, digits, '-', '_', '.' or ':' (e.g. a uuid), got {value!r}"
        )
    return value


def _text(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise ValidationError(f"{what} must be a string, got {value!r}")
    return value


def _int(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValidationError(f"{what} must be a whole number, got {value!r}")
    return value


def _vector(values: Any, n: int, what: str) -> list[float]:
    try:
        floats = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ValidationError(f"{what} must be {n} numbers, got {values!r}") from None
    if len(floats) != n or not all(math.isfinite(v) for v in floats):
        raise ValidationError(f"{what} must be {n} finite numbers, got {values!r}")
    return floats


def _finite(value: Any, what: str) -> float:
    return _vector([value], 1, what)[0]


def _flat_points(points: Any, what: str) -> list[float]:
    flat: list[float] = []
    for point in points:
        flat.extend(_vector(point, 3, f"each point of {what}"))
    return flat


def _points(flat: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    return tuple((flat[i], flat[i + 1], flat[i + 2]) for i in range(0, len(flat), 3))


def _json(value: Any, what: str) -> str:
    if not isinstance(value, Mapping):
        raise ValidationError(f"{what} must be a mapping, got {type(value).__name__}")
    try:
        return json.dumps(value, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValidationError(f"{what} must hold plain JSON values (finite numbers): {exc}") from None


def _check_keys(props: Mapping[str, Any], known: tuple[str, ...]) -> None:
    """The queries create nodes with the properties they name; a property they do not name would be lost."""
    unknown = set(props) - set(known)
    if unknown:
        raise GraphError(f"the graph's queries do not write the properties {sorted(unknown)} (cypher.py)")


def _flatten_tree(children: Sequence[SkillNode]) -> list[dict[str, Any]]:
    """Tree nodes in pre-order (parents before children); parent 0 is the skill itself."""
    out: list[dict[str, Any]] = []

    def visit(nodes: Sequence[SkillNode], parent: int) -> None:
        for order, node in enumerate(nodes):
            if node.kind not in _SKILL_NODE_KINDS:
                raise ValidationError(f"skill node kind must be one of {_SKILL_NODE_KINDS}, got {node.kind!r}")
            index = len(out) + 1
            props = {
                "kind": node.kind,
                "name": _name(node.name, "skill node name"),
                "data_json": _json(node.data, f"data of skill node {node.name!r}"),
            }
            if node.base_skill is not None:
                props["base_skill"] = _name(node.base_skill, "base skill name")
            out.append(
                {
                    "index": index,
                    "parent": parent,
                    "order": order,
                    "base_skill": node.base_skill or "",
                    "props": props,
                }
            )
            visit(node.children, index)

    visit(children, 0)
    return out


def _agent(p: Mapping[str, Any]) -> AgentRecord:
    return AgentRecord(
        name=p["name"],
        joint_names=tuple(p.get("joint_names", ())),
        tip_translation=tuple(p["tip_translation"]),
        tip_orientation=tuple(p["tip_orientation"]),
        element_id=p["element_id"],
    )


def _object(p: Mapping[str, Any]) -> ObjectRecord:
    return ObjectRecord(
        name=p["name"],
        color=p["color"],
        size=tuple(p["size"]),
        centroid=tuple(p["centroid"]),
        affordances=_points(p.get("affordances", [])),
        mesh=_points(p.get("mesh", [])),
        mass=p["mass"],
        element_id=p["element_id"],
    )


def _skill(p: Mapping[str, Any], node_rows: Sequence[Sequence[Any]]) -> SkillRecord:
    children: dict[int, list[tuple[int, int, Mapping[str, Any]]]] = {}
    for parent_id, order, props in node_rows:
        if props:
            children.setdefault(parent_id, []).append((order, props["element_id"], props))

    def build(parent_id: int) -> tuple[SkillNode, ...]:
        return tuple(
            SkillNode(
                kind=props["kind"],
                name=props["name"],
                base_skill=props.get("base_skill"),
                data=json.loads(props["data_json"]),
                children=build(node_id),
            )
            for _, node_id, props in sorted(children.get(parent_id, []), key=lambda c: c[0])
        )

    return SkillRecord(
        name=p["name"],
        kind=SkillKind(p["kind"]),
        signature=p["signature"],
        description=p.get("description", ""),
        params=json.loads(p.get("params_json", "{}")),
        roles=tuple(p.get("roles", ())),
        children=build(p["element_id"]),
        learned_from=tuple(p.get("learned_from", ())),
        element_id=p["element_id"],
        timestamp=p.get("timestamp"),
        evaluation=json.loads(p["evaluation_json"]) if p.get("evaluation_json") else None,
    )


def _task(p: Mapping[str, Any]) -> TaskRecord:
    return TaskRecord(
        element_id=p["element_id"],
        seq=p["seq"],
        skill=p["skill"],
        signature=p["signature"],
        agent=p["agent"],
        params=json.loads(p["params_json"]),
        objects=tuple(zip(p.get("roles", ()), p.get("objects", ()), strict=True)),
        status=TaskStatus(p["status"]),
        reason=p.get("reason", ""),
        timestamp=p["timestamp"],
        time_iso=p["time_iso"],
        source=p.get("source", "python"),
        started=p.get("started"),
        finished=p.get("finished"),
        result=json.loads(p.get("result_json", "{}")),
        updated=p.get("updated", p["timestamp"]),
        frame_pruned=p.get("frame_pruned"),
        session=p.get("session") or "",
        undone_by=p.get("undone_by"),
        warnings=tuple(p.get("warnings") or ()),
    )


def _observation_props(r: ObservationRecord) -> dict[str, Any]:
    props: dict[str, Any] = {
        "entity": r.entity,
        "timestamp": float(r.timestamp),
        "time_iso": iso_time(r.timestamp),
        "robot_time": float(r.robot_time),
        "translation": _vector(r.translation, 3, "observed translation"),
        "orientation": _vector(r.orientation, 4, "observed orientation"),
    }
    if r.joint_positions:
        props["joint_positions"] = _vector(r.joint_positions, len(r.joint_positions), "joints")
    if r.suction is not None:
        props["suction"] = bool(r.suction)
    if r.held is not None:
        props["held"] = bool(r.held)
    if r.held_object is not None:
        props["held_object"] = r.held_object
    if r.source is not None:
        props["source"] = _name(r.source, "observation source")
    if r.residual is not None:
        props["residual"] = _finite(r.residual, "observation residual")
    _check_keys(props, cypher.OBSERVATION_PROPERTIES)
    return props


def _observation(p: Mapping[str, Any]) -> ObservationRecord:
    return ObservationRecord(
        entity=p["entity"],
        timestamp=p["timestamp"],
        robot_time=p["robot_time"],
        translation=tuple(p["translation"]),
        orientation=tuple(p["orientation"]),
        joint_positions=tuple(p.get("joint_positions", ())),
        suction=p.get("suction"),
        held=p.get("held"),
        held_object=p.get("held_object"),
        element_id=p["element_id"],
        source=p.get("source"),
        residual=p.get("residual"),
    )
