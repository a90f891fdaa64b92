"""The graph store: the one interface through which instructo reads and writes its knowledge graph.

Everything is validated before it is written, and each write is one atomic
query, so a refused write changes nothing and an acknowledged write is whole.
The Cypher lives in ``cypher.py``; the database behind it is a ``GraphBackend``.

``GraphStore`` keeps the agents, objects, skills and tasks; what else the graph stores has a
part of its own, on the same backend, reached as an attribute of the store:

    GraphStore ── agents, objects, skills, tasks          (this module)
      ├── .observations  Observed events of the entities   (observations.py)
      ├── .request_keys  the service's idempotency keys    (request_keys.py)
      ├── .recordings    the tasks' tree status changes    (recordings.py)
      └── .frames        which tasks' camera frames went   (frames.py)
           all of them ──► GraphBackend (backend.py) running the queries of cypher.py,
                           their records checked and encoded by codec.py

A new task is also announced: ``insert_task`` publishes its agent's name on the graph's
``tasks`` channel once the task is written, and ``watch_tasks`` hears it (a controller wakes on
it instead of waiting for its next poll). Announcements are best effort; polling finds every task.
"""

from __future__ import annotations

import dataclasses
import math
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from instructo.errors import GraphError, ValidationError
from instructo.kg import codec, cypher
from instructo.kg.backend import GraphBackend, Listener, QueryResult
from instructo.kg.frames import FrameMarks
from instructo.kg.observations import Observations
from instructo.kg.recordings import Recordings
from instructo.kg.records import (
    ALLOWED_TRANSITIONS,
    OBJECT_SHAPES,
    AgentRecord,
    ContextObject,
    ObjectRecord,
    SkillKind,
    SkillRecord,
    TaskContext,
    TaskRecord,
    TaskRequest,
    TaskStatus,
    reference_parts,
)
from instructo.kg.request_keys import RequestKeys

_INSERTABLE_STATUSES = (TaskStatus.QUEUED, TaskStatus.SUCCEEDED, TaskStatus.FAILED)
TASKS_CHANNEL = "tasks"  # insert_task announces each new queued task here, with its agent's name


class GraphStore:
    """Typed reads and writes of the skill-centric knowledge graph."""

    def __init__(self, backend: GraphBackend, *, on_close: Callable[[], None] | None = None) -> None:
        self._backend = backend
        self._on_close = on_close
        self.observations = Observations(backend)
        self.request_keys = RequestKeys(backend)
        self.frames = FrameMarks(backend)
        self.recordings = Recordings(backend)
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

    def copy_to(self, name: str) -> None:
        """Copy this graph whole (nodes, edges, indexes) to a new graph ``name`` on the same server."""
        self._backend.copy_graph(name)

    def delete(self) -> None:
        """Delete the graph whole, schema too (an evaluated scene's graph, once judged); use no more."""
        self._backend.drop_graph()

    def drop(self) -> None:
        """Delete every node and edge, then recreate the schema (tests and resets)."""
        self._backend.drop_graph()
        self.observations.forget_entities()
        self.ensure_schema()

    # --- agents and objects ----------------------------------------------------------------

    def add_agent(self, agent: AgentRecord) -> AgentRecord:
        props = {
            "name": codec.name(agent.name, "agent name"),
            "joint_names": [codec.name(j, "joint name") for j in agent.joint_names],
            "tip_translation": codec.vector(agent.tip_translation, 3, "tip_translation"),
            "tip_orientation": codec.vector(agent.tip_orientation, 4, "tip_orientation"),
        }
        rows = self._backend.query(cypher.ADD_AGENT, {"name": agent.name, "props": props}).rows
        if not rows:
            raise self._duplicate_entity(agent.name)
        return codec.agent_record(rows[0][0])

    def add_object(self, obj: ObjectRecord) -> ObjectRecord:
        props = _object_props(obj)
        rows = self._backend.query(cypher.ADD_OBJECT, {"name": obj.name, "props": props}).rows
        if not rows:
            raise self._duplicate_entity(obj.name)
        return codec.object_record(rows[0][0])

    def register_scene(
        self, agent: AgentRecord, objects: Iterable[ObjectRecord]
    ) -> tuple[AgentRecord, list[ObjectRecord]]:
        """Make the graph's objects the robot's scene: add the agent and the objects the graph does not
        know, bring the known ones' attributes up to date (a retired one is known again), and retire
        every other object (switching cells: its node and history stay, but it is no longer listed,
        resolved or observed). Every object is checked before anything is written."""
        given = list(objects)
        props = {o.name: _object_props(o) for o in given}  # raises before any write
        names = [o.name for o in given]
        if len(set(names)) != len(names):
            raise ValidationError(f"the scene names an object twice: {names}")
        known_agents = {a.name: a for a in self.agents()}
        known_objects = {o.name: o for o in self.objects()}
        stored_agent = known_agents.get(agent.name) or self.add_agent(agent)
        self._backend.query(cypher.RETIRE_OBJECTS, {"keep": names})
        self.observations.forget_entities()
        stored = []
        for obj in given:
            if obj.name in known_objects:
                if dataclasses.replace(known_objects[obj.name], element_id=None) == dataclasses.replace(
                    obj, element_id=None
                ):
                    stored.append(known_objects[obj.name])
                    continue
                rows = self._backend.query(cypher.UPDATE_OBJECT, {"name": obj.name, "props": props[obj.name]}).rows
            else:
                rows = self._backend.query(cypher.REVIVE_OBJECT, {"name": obj.name, "props": props[obj.name]}).rows
            stored.append(codec.object_record(rows[0][0]) if rows else self.add_object(obj))
        return stored_agent, stored

    def agents(self) -> list[AgentRecord]:
        return [codec.agent_record(row[0]) for row in self._backend.query(cypher.LIST_AGENTS).rows]

    def objects(self) -> list[ObjectRecord]:
        return [codec.object_record(row[0]) for row in self._backend.query(cypher.LIST_OBJECTS).rows]

    def _duplicate_entity(self, name: str) -> ValidationError:
        return ValidationError(
            f"the graph already has an agent or object named {name!r}; names must be unique "
            f"(known: {', '.join(sorted(self._entity_names())) or 'none'})"
        )

    def _entity_names(self) -> list[str]:
        return [a.name for a in self.agents()] + [o.name for o in self.objects()]

    # --- skills ----------------------------------------------------------------------------

    def reword_built_in_skill(self, skill: SkillRecord) -> None:
        """Give a built-in skill the signature, description and parameters ``skill`` has (its tree
        is kept): a graph made by an older instructo shows what the command table says now."""
        params = {
            "name": codec.name(skill.name, "skill name"),
            "signature": codec.text(skill.signature, "signature"),
            "description": codec.text(skill.description, "description"),
            "params_json": codec.to_json(skill.params, "skill params"),
        }
        if not self._backend.query(cypher.REWORD_BUILT_IN_SKILL, params).rows:
            raise ValidationError(f"no built-in skill named {skill.name!r} to reword")

    def add_skill(self, skill: SkillRecord) -> SkillRecord:
        """Store a skill and its tree; refuses a name the library already has."""
        if not isinstance(skill.kind, SkillKind):
            raise ValidationError(f"skill kind must be one of {[k.value for k in SkillKind]}")
        props = {
            "name": codec.name(skill.name, "skill name"),
            "kind": skill.kind.value,
            "signature": codec.text(skill.signature, "signature"),
            "description": codec.text(skill.description, "description"),
            "params_json": codec.to_json(skill.params, "skill params"),
            "roles": [codec.name(r, "role") for r in skill.roles],
            "learned_from": [codec.whole(t, "learned_from task id") for t in skill.learned_from],
            "timestamp": time.time(),
        }
        nodes = codec.flatten_tree(skill.children)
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
        return codec.skill_record(rows[0][0], rows[0][1]) if rows else None

    def forget_skill(self, name: str) -> SkillRecord:
        """Remove the saved (custom) skill ``name`` from the library; refuses a built-in one.

        The tasks that used it keep their history: the skill stays in the graph, out of the
        library, as a ``ForgottenSkill`` with its tree, its ``USES`` and ``LEARNED_FROM`` edges."""
        skill = self.skill(codec.name(name, "skill name"))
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
        skills = [codec.skill_record(row[0], row[1]) for row in self._backend.query(cypher.LOAD_LIBRARY).rows]
        return sorted(skills, key=lambda s: s.element_id or 0)

    def record_evaluation(self, name: str, summary: Mapping[str, Any]) -> None:
        """Keep an evaluation's summary on the skill (``success_rate`` in it, 0-1); the last one wins."""
        rate = summary.get("success_rate")
        if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0.0 <= rate <= 1.0:
            raise ValidationError(f"an evaluation needs a success_rate from 0 to 1, got {rate!r}")
        params = {
            "name": codec.name(name, "skill name"),
            "evaluation_json": codec.to_json(summary, "evaluation"),
            "success_rate": float(rate),
            "now": time.time(),
        }
        if not self._backend.query(cypher.RECORD_EVALUATION, params).rows:
            raise ValidationError(f"no skill {name!r}; the library has {[s.name for s in self.library()]}")

    def record_model(self, name: str, model: Mapping[str, Any]) -> None:
        """Keep a saved skill's learned model on its node (``skills.models.SkillModel.as_dict()``)."""
        params = {"name": codec.name(name, "skill name"), "model_json": codec.to_json(model, "skill model")}
        if not self._backend.query(cypher.RECORD_MODEL, params).rows:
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
        names = [codec.name(name, "object name") for _, name in request.objects]
        roles = {name: codec.name(role, "object role") for role, name in request.objects}
        if len(roles) != len(names):
            raise ValidationError(f"an object may play one role in a task; got {request.objects}")
        # a place ("tray.slot1") acts on its object's node; the Tasked node's objects keep the place
        nodes: dict[str, str] = {}
        for role, name in request.objects:
            nodes.setdefault(reference_parts(name)[0], role)
        now = time.time()
        request_id = request_id or uuid.uuid4().hex
        props = {
            "skill": codec.name(request.skill, "skill name"),
            "signature": codec.text(request.signature, "signature"),
            "agent": codec.name(request.agent, "agent name"),
            "params_json": codec.to_json(request.params, "task params"),
            "objects": names,
            "roles": [role for role, _ in request.objects],
            "status": request.status.value,
            "reason": codec.text(request.reason, "reason"),
            "source": codec.name(request.source, "source"),
            "session": codec.session(request.session) if request.session else "",
            "timestamp": now,
            "time_iso": codec.iso_time(now),
            "updated": now,
            "request_id": request_id,
        }
        if request.status.terminal:
            props |= {"started": now, "finished": now}
        params = {
            "request_id": request_id,
            "agent": request.agent,
            "skill": request.skill,
            "object_names": list(nodes),
            "roles": nodes,
            "props": props,
        }
        codec.check_keys(props, cypher.TASK_PROPERTIES)
        rows = self._backend.query(cypher.INSERT_TASK, params).rows
        if rows:  # the reply is kept short: the rest of the record is what we sent
            element_id, seq, kind = rows[0]
            if request.status is TaskStatus.QUEUED:  # written: whoever runs the agent's tasks may look now
                self._backend.publish(TASKS_CHANNEL, request.agent)
            return codec.task_record({**props, "element_id": element_id, "seq": seq, "kind": kind})
        existing = self._backend.query(cypher.FIND_TASK_BY_REQUEST, {"request_id": request_id}).rows
        if existing:
            return codec.task_record(existing[0][0])
        raise self._unknown_references(request)

    def _unknown_references(self, request: TaskRequest) -> ValidationError:
        agents = [a.name for a in self.agents()]
        if request.agent not in agents:
            return ValidationError(f"unknown agent {request.agent!r}; the graph knows {agents}")
        skills = [s.name for s in self.library()]
        if request.skill not in skills:
            return ValidationError(f"unknown skill {request.skill!r}; the library has {skills}")
        objects = [o.name for o in self.objects()]
        missing = [name for _, name in request.objects if reference_parts(name)[0] not in objects]
        return ValidationError(f"unknown object(s) {missing}; the graph knows {objects}")

    def task(self, element_id: int) -> TaskRecord:
        rows = self._backend.query(cypher.GET_TASK, {"id": codec.whole(element_id, "task id")}).rows
        if not rows:
            raise ValidationError(f"no task with element id {element_id}")
        return codec.task_record(rows[0][0])

    def task_by_seq(self, seq: int) -> TaskRecord:
        rows = self._backend.query(cypher.GET_TASK_BY_SEQ, {"seq": codec.whole(seq, "task number")}).rows
        if not rows:
            raise ValidationError(f"no task #{seq}")
        return codec.task_record(rows[0][0])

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
            "after": codec.whole(after, "cursor"),
            "agent": agent,
            "statuses": [TaskStatus(s).value for s in statuses] if statuses is not None else None,
            "limit": codec.whole(limit, "limit"),
        }
        return [codec.task_record(row[0]) for row in self._backend.query(cypher.POLL_TASKS, params).rows]

    def watch_tasks(self, agent: str, on_task: Callable[[], None]) -> Listener:
        """Call ``on_task()`` soon after any writer of this graph (any process) inserts a queued task
        for ``agent``, on the backend's listener thread (keep it short: set an event). Best effort: a
        task written while the listener was not connected is not announced, so keep polling too.
        ``close()`` the result to stop."""
        name = codec.name(agent, "agent name")

        def heard(message: str) -> None:
            if message == name:
                on_task()

        return self._backend.listen(TASKS_CHANNEL, heard)

    def tasks_changed(self, since: float, *, limit: int = 1000) -> list[TaskRecord]:
        """Tasks written or changed at or after ``since`` (epoch s, the writer's clock), oldest first.

        A watcher polls this with a little overlap and drops what it has seen: a change made on
        another machine with a slower clock, or committed just after a poll, is still found."""
        if isinstance(since, bool) or not isinstance(since, int | float) or not math.isfinite(since):
            raise ValidationError(f"since must be a finite number of epoch seconds, got {since!r}")
        params = {"since": float(since), "limit": codec.whole(limit, "limit")}
        return [codec.task_record(row[0]) for row in self._backend.query(cypher.TASKS_CHANGED, params).rows]

    def task_versions_changed(self, since: float, *, limit: int = 1000) -> list[tuple[int, float | None, str]]:
        """``tasks_changed`` as (element id, updated, status) only: which tasks, not the tasks."""
        if isinstance(since, bool) or not isinstance(since, int | float) or not math.isfinite(since):
            raise ValidationError(f"since must be a finite number of epoch seconds, got {since!r}")
        params = {"since": float(since), "limit": codec.whole(limit, "limit")}
        return [(row[0], row[1], row[2]) for row in self._backend.query(cypher.TASK_VERSIONS_CHANGED, params).rows]

    def tasks_by_id(self, element_ids: Sequence[int]) -> list[TaskRecord]:
        """The tasks with these element ids (those that exist), in no particular order."""
        ids = [codec.whole(i, "task id") for i in element_ids]
        if not ids:
            return []
        return [codec.task_record(row[0]) for row in self._backend.query(cypher.GET_TASKS, {"ids": ids}).rows]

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
            extra["result_json"] = codec.to_json(result, "task result")
            if isinstance(result.get("frame"), str):
                extra["frame"] = result["frame"]  # its camera frame's file name, found by frames.mark_pruned
        if warnings:
            extra["warnings"] = [codec.text(w, "warning") for w in warnings]
        params = {
            "id": codec.whole(element_id, "task id"),
            "allowed_from": allowed_from,
            "status": status.value,
            "reason": codec.text(reason, "reason"),
            "now": time.time(),
            "extra": extra,
        }
        rows = self._backend.query(cypher.UPDATE_TASK_STATUS, params).rows
        if rows:
            return codec.task_record(rows[0][0])
        current = self.task(element_id)  # raises for an unknown id
        raise ValidationError(
            f"task {element_id} is {current.status.value}; it cannot become {status.value} (only from {allowed_from})"
        )

    def last_tasks(
        self, n: int, *, include_meta: bool = True, session: str | None = None, include_undone: bool = True
    ) -> list[TaskRecord]:
        """The last ``n`` tasks, oldest first; meta and control instructions only if ``include_meta``;
        only those ``session`` sent if it is given; undone ones only if ``include_undone``."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValidationError(f"n must be a whole number >= 0, got {n!r}")
        if session is not None:
            codec.session(session)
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
                return [codec.task_record(row[0]) for row in reversed(rows)]
            window *= 4

    def link_planned(self, plan_id: int, task_ids: Sequence[int]) -> int:
        """Link an achieve's record to the tasks its plans made, in order (``PLANNED`` edges)."""
        tasks = [codec.whole(t, "task id") for t in task_ids]
        if not tasks:
            return 0
        rows = self._backend.query(cypher.LINK_PLANNED, {"plan": codec.whole(plan_id, "plan id"), "tasks": tasks}).rows
        return int(rows[0][0]) if rows else 0

    def mark_undone(self, element_id: int, undo_id: int) -> TaskRecord:
        """Record that the undo() task ``undo_id`` undid task ``element_id``: an UNDID edge, and the
        undo's seq as the task's ``undone_by``. Refuses a task undone already, or an undo that is not one."""
        params = {
            "id": codec.whole(element_id, "task id"),
            "undo": codec.whole(undo_id, "undo task id"),
            "now": time.time(),
        }
        rows = self._backend.query(cypher.MARK_UNDONE, params).rows
        if rows:
            return codec.task_record(rows[0][0])
        task, undo = self.task(element_id), self.task(undo_id)  # raise for unknown ids
        if self._backend.query(cypher.TASK_KIND, {"id": undo.element_id}).rows[0][0] != SkillKind.CONTROL.value:
            raise ValidationError(f"task #{undo.seq} {undo.signature} is not an undo (not a control task)")
        raise ValidationError(f"task #{task.seq} {task.signature} was undone already, by #{task.undone_by}")

    def task_context(self, element_id: int) -> TaskContext:
        """The task with its agent, skill, objects and the latest observation of each."""
        rows = self._backend.query(cypher.TASK_CONTEXT, {"id": codec.whole(element_id, "task id")}).rows
        if not rows:
            raise ValidationError(f"no task with element id {element_id}")
        task_p, agent_p, agent_obs, skill_p, object_rows = rows[0]
        task = codec.task_record(task_p)
        nodes = {
            obj["name"]: (codec.object_record(obj), codec.observation_record(obs) if obs else None)
            for _, obj, obs in object_rows
            if obj
        }
        objects = []  # in the task's order, one per role: a place's role gets its object's node
        for role, name in task.objects:
            node, place = reference_parts(name)
            if node in nodes:
                objects.append(ContextObject(role, *nodes[node], place=place))
        return TaskContext(
            task=task,
            agent=codec.agent_record(agent_p),
            agent_latest=codec.observation_record(agent_obs) if agent_obs else None,
            skill=codec.skill_record(skill_p, []),
            objects=tuple(objects),
        )

    def count_tasks(self) -> int:
        return int(self._backend.query(cypher.COUNT_TASKS).rows[0][0])


def _object_props(obj: ObjectRecord) -> dict[str, Any]:
    """An Object node's properties (see cypher.py), checked."""
    if not isinstance(obj.mass, int | float) or not obj.mass > 0:
        raise ValidationError(f"object mass must be a positive number of kg, got {obj.mass!r}")
    if obj.shape not in OBJECT_SHAPES:
        raise ValidationError(f"object {obj.name!r}: unknown shape {obj.shape!r}; known: {', '.join(OBJECT_SHAPES)}")
    props: dict[str, Any] = {
        "name": codec.name(obj.name, "object name"),
        "color": codec.name(obj.color, "object color"),
        "size": codec.vector(obj.size, 3, "size"),
        "centroid": codec.vector(obj.centroid, 3, "centroid"),
        "affordances": codec.flat_points(obj.affordances, "affordances"),
        "mesh": codec.flat_points(obj.mesh, "mesh"),
        "mass": float(obj.mass),
        "shape": obj.shape,
        "rgba": codec.vector(obj.rgba, 4, "rgba") if obj.rgba else [],
        "fixed": bool(obj.fixed),
        "place_names": [codec.name(place, "place name") for place, _ in obj.places],
        "places": codec.flat_points([point for _, point in obj.places], "places"),
    }
    if obj.shape == "cylinder":
        props["radius"], props["height"] = props["size"][0] / 2.0, props["size"][2]
    return props
