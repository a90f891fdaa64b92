"""The local backend: the graph (embedded or external), the robot or twin, and the task controller, wired once.

A command is validated against the graph's objects and skills, written as a Tasked event, and
run by the controller; meta instructions (save, show) are answered here and recorded as done;
queries (skills, state) write nothing. With ``robot=None`` only the graph is here: a controller
elsewhere (``instructo serve``, another process) runs the tasks.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import time
import uuid
from collections.abc import Callable, Mapping
from datetime import datetime
from pathlib import Path
from typing import Any

from instructo.api.catalog import ObjectCatalog
from instructo.api.results import Table, TaskResult
from instructo.api.spec import CommandKind, CommandSpec, Instruction
from instructo.api.translation import Translation, Translator, default_translator
from instructo.errors import InstructoError, RobotError, ValidationError
from instructo.geometry import Pose
from instructo.kg import GraphStore, open_store
from instructo.kg.codec import iso_time
from instructo.kg.connect import default_data_dir
from instructo.kg.records import (
    AgentRecord,
    ObjectRecord,
    ObservationRecord,
    SkillKind,
    SkillRecord,
    TaskRecord,
    TaskRequest,
    TaskStatus,
)
from instructo.robot.interface import ObjectSpec, Robot
from instructo.skills.custom import skill_from_tasks
from instructo.skills.library import ensure_library
from instructo.skills.world import CLOSED, RESET, observation_records
from instructo.storage.frames import FrameBound

log = logging.getLogger("instructo")

WORLDS = ("auto", "resume", "fresh")  # where a twin begins: see LocalBackend

POLL_S = 0.02
HISTORY_COLUMNS = ["seq", "time", "signature", "status", "undone", "duration", "reason"]


class LocalBackend:
    """A robot (or none) and its knowledge graph, in this process.

    ``data_dir``: the embedded graph, model caches and camera frames (default ``./.instructo/``).
    ``graph``: an external graph URL instead of the embedded one. ``robot``: ``"twin"`` (started
    here), a ``Robot`` object (its owner closes it), or None (a controller elsewhere serves the graph).
    ``frame_bound``: how many camera frames the data folder keeps, and their total size (default
    ``FrameBound.from_env()``: ``$INSTRUCTO_MAX_FRAMES``, ``$INSTRUCTO_MAX_FRAME_MB``, else 500 and 200 MB).
    ``session_id``: who this backend's tasks are from, written on each Tasked event (default: a new
    uuid); ``submit`` takes another for a service's client. The history commands read the caller's
    own tasks unless asked for everyone's.

    ``world``: where a twin started here begins. ``"resume"``: the world the graph last recorded
    (the bricks and the arm where the latest observations put them, a held brick held), so that the
    queued tasks run on the same world; ``"fresh"``: the scene file's world, recorded in the graph
    as a reset (an Observed event of every entity, source "reset"); ``"auto"`` (the default):
    resume after a crash (the last session on this graph never closed), else fresh.
    """

    def __init__(
        self,
        data_dir: str | Path | None = None,
        graph: str | None = None,
        robot: str | Robot | None = "twin",
        *,
        scene: str | Path | None = None,
        realtime: float | None = None,
        meshcat: bool = False,
        agent: str | None = None,
        source: str = "python",
        translator: Translator | None = None,
        frame_bound: FrameBound | None = None,
        session_id: str | None = None,
        world: str = "auto",
    ) -> None:
        if world not in WORLDS:
            raise ValidationError(f"world must be one of {', '.join(WORLDS)}, not {world!r}")
        self.session_id = session_id or uuid.uuid4().hex
        self.data_dir = Path(data_dir) if data_dir is not None else default_data_dir()
        self.frames_dir = self.data_dir / "frames"
        self.source = source
        self._translator = translator
        self.robot: Robot | None = None
        self._owns_robot = isinstance(robot, str)  # a Robot object passed in is the caller's to close
        self.controller: Any = None
        self.resumed: str | None = None  # when the world a twin resumed was recorded (ISO time)
        self.store = open_store(graph, data_dir=self.data_dir)
        try:
            self.robot = _make_robot(robot, self.data_dir, scene, realtime, meshcat)
            if self.robot is not None:
                spec = self.robot.agent
                observation = self.robot.observe()
                self.store.register_scene(
                    AgentRecord(spec.name, spec.joint_names, observation.tip.translation, observation.tip.orientation),
                    [_object_record(o) for o in self.robot.objects()],
                )
                self._agent = spec.name
                if robot == "twin" or world != "auto":
                    self.resumed = start_world(self.store, self.robot, world)
            else:
                self._agent = agent or self._only_agent()
            self._library: dict[str, SkillRecord] = {s.name: s for s in ensure_library(self.store)}
            self._catalog = ObjectCatalog(self.store.objects())
            if self.robot is not None:
                from instructo.controller.loop import TaskController

                self.controller = TaskController(
                    self.store,
                    self.robot,
                    agent=self._agent,
                    frames_dir=self.frames_dir,
                    undo_dir=self.data_dir / "undo" / self._agent,
                    frame_bound=frame_bound,
                ).start()
        except BaseException:
            self.close()
            raise

    # --- what validation reads (api.spec.World)

    @property
    def catalog(self) -> ObjectCatalog:
        return self._catalog

    @property
    def library(self) -> Mapping[str, SkillRecord]:
        return self._library

    # --- Backend

    @property
    def agent(self) -> str:
        return self._agent

    @property
    def location(self) -> str:
        return self.store.location

    @property
    def meshcat_url(self) -> str | None:
        url = getattr(self.robot, "meshcat_url", None)
        return str(url) if url else None

    def submit(
        self, spec: CommandSpec, arguments: Mapping[str, Any], request_id: str | None, session: str | None = None
    ) -> Any:
        """``session``: the session the command is from (a service's client), else this backend's own."""
        caller = session or self.session_id
        existing = self.store.request_keys.task(request_id) if request_id is not None and spec.tasked else None
        if existing is not None and spec.returns == "task" and existing.signature == spec.signature(arguments):
            return self.result(existing)  # a retry: the task its first attempt wrote, nothing new
        instruction = self.check(spec, arguments)
        if existing is not None:
            if existing.signature != instruction.signature:
                raise ValidationError(
                    f"request id {request_id!r} was used for task #{existing.seq}, {existing.signature}; "
                    f"send {instruction.signature} with a new one"
                )
            if spec.returns == "task":
                return self.result(existing)
            request_id = None  # a retried show_last_n_tasks: answered again, recorded once
        if spec.kind is CommandKind.QUERY:
            return self._answers()[spec.name](instruction)
        if spec.kind is CommandKind.META:
            return self._answers()[spec.name](instruction, request_id, caller, existing is None)
        return self.result(self._insert(instruction, request_id, caller))

    def check(self, spec: CommandSpec, arguments: Mapping[str, Any]) -> Instruction:
        """The Instruction ``arguments`` make against the graph as it is now; writes nothing."""
        try:
            return spec.instruction(self, arguments)
        except ValidationError:  # a newly added object or saved skill, perhaps
            self.refresh()
            return spec.instruction(self, arguments)

    def task(self, seq: int, wait: float) -> TaskResult:
        deadline = time.monotonic() + wait
        element_id = self.store.task_by_seq(seq).element_id
        while True:
            task = self.store.task(element_id)
            if task.status.terminal or time.monotonic() >= deadline:
                return self.result(task)
            time.sleep(POLL_S)

    def translate(self, text: str) -> Translation:
        translator = self._translator or default_translator()
        return translator(text, self)

    def tree(self) -> str:
        if self.controller is None:
            raise RobotError("this session runs no controller; ask the process that serves the robot")
        return str(self.controller.tree_ascii())

    def close(self) -> None:
        """Stop what this backend started: controller, twin, embedded graph server."""
        if self.controller is not None:
            self.controller.close()
            self.controller = None
        if self.robot is not None and self._owns_robot:
            with contextlib.suppress(InstructoError):  # the next twin on this graph starts afresh
                record_world(self.store, self.robot, CLOSED)
            self.robot.close()
        self.store.close()

    # --- reading

    def result(self, task: TaskRecord) -> TaskResult:
        return TaskResult.from_record(task, self.frames_dir)

    def refresh(self) -> None:
        """Read the objects and the library again (another session may have added to them)."""
        self._catalog = ObjectCatalog(self.store.objects())
        self._library = {s.name: s for s in self.store.library()}

    def state(self) -> dict[str, Any]:
        """The robot and every object, as plain data in metres, world frame."""
        if self.robot is not None:
            observation = self.robot.observe()
            robot = {
                "tip_translation": list(observation.tip.translation),
                "tip_orientation": list(observation.tip.orientation),
                "vacuum": observation.suction,
                "held_object": observation.held_object,
                "joint_positions": list(observation.joint_positions),
                "time": observation.time,
            }
            poses = {s.name: (s.pose.translation, s.pose.orientation, s.held) for s in observation.objects}
        else:
            latest = self.store.observations.latest()
            agent = latest.get(self.agent)
            robot = {
                "tip_translation": list(agent.translation) if agent else None,
                "tip_orientation": list(agent.orientation) if agent else None,
                "vacuum": bool(agent.suction) if agent else None,
                "held_object": agent.held_object if agent else None,
                "joint_positions": list(agent.joint_positions) if agent else None,
                "time": agent.robot_time if agent else None,
            }
            poses = {n: (o.translation, o.orientation, bool(o.held)) for n, o in latest.items() if n != self.agent}
        colors = {name: o.color for name, o in self.catalog.objects.items()}
        return {
            "robot": robot,
            "objects": {
                name: {
                    "color": colors.get(name, name),
                    "centroid": list(translation),
                    "orientation": list(orientation),
                    "held": held,
                }
                for name, (translation, orientation, held) in poses.items()
            },
        }

    def skills(self) -> Table:
        """The skill library with signatures (the base skills are the controller's, not the user's)."""
        self.refresh()
        rows = [
            {
                "name": s.name,
                "kind": s.kind.value,
                "signature": s.signature,
                "description": s.description,
                "roles": list(s.roles),
                "success_rate": s.evaluation.get("success_rate") if s.evaluation else None,
                "evaluated_scenes": s.evaluation.get("scenes") if s.evaluation else None,
            }
            for s in self.library.values()
            if s.kind is not SkillKind.BASE
        ]
        return Table(rows, ["name", "kind", "signature", "description", "success_rate"])

    # --- the answers to meta instructions and queries

    def _answers(self) -> dict[str, Callable[..., Any]]:
        return {
            "save_last_n_tasks": self._save_last_n_tasks,
            "forget_skill": self._forget_skill,
            "show_last_n_tasks": self._show_last_n_tasks,
            "skills": lambda _instruction: self.skills(),
            "state": lambda _instruction: self.state(),
        }

    def _save_last_n_tasks(
        self, instruction: Instruction, request_id: str | None, caller: str, write: bool
    ) -> TaskResult:
        """Save the skill from ``caller``'s tasks (``write`` is always true: a retried save returned its record)."""
        name, n = instruction.params["name"], instruction.params["n"]
        everyone = instruction.params.get("everyone", False)
        session = None if everyone else caller
        tasks = self.store.last_tasks(n, include_meta=False, session=session, include_undone=False)
        if len(tasks) < n:
            whose = "" if everyone else "this session's "
            raise ValidationError(
                f"{whose}history holds only {len(tasks)} robot tasks that were not undone; cannot save {n}"
                + ("" if everyone else " (everyone=True saves from every session's tasks)")
            )
        colors = {o.name: o.color for o in self.catalog.objects.values()}
        skill = skill_from_tasks(name, tasks, self.library, colors=colors)
        stored = self.store.add_skill(skill)
        self._library = {**self._library, stored.name: stored}  # a new dict: other threads may be reading
        roles = ", ".join(stored.roles)
        reason = f"saved {name} from tasks {', '.join(f'#{t.seq}' for t in tasks)}; roles {roles}"
        record = self.result(self._insert(instruction, request_id, caller, TaskStatus.SUCCEEDED, reason))
        log.info("saved skill %s (%d tasks, roles %s)", name, len(stored.children), roles)
        return record

    def _forget_skill(self, instruction: Instruction, request_id: str | None, caller: str, write: bool) -> TaskResult:
        """Take a saved skill out of the library; the tasks that used it keep it (see GraphStore.forget_skill)."""
        skill: SkillRecord = instruction.params["name"]
        self.store.forget_skill(skill.name)
        self._library = {n: s for n, s in self._library.items() if n != skill.name}  # a new dict, as in save
        reason = f"forgot {skill.name}; the tasks that ran it keep their history"
        record = self._insert(
            Instruction(instruction.skill, instruction.signature, {"name": skill.name}),
            request_id,
            caller,
            TaskStatus.SUCCEEDED,
            reason,
        )
        log.info("forgot skill %s", skill.name)
        return self.result(record)

    def _show_last_n_tasks(self, instruction: Instruction, request_id: str | None, caller: str, write: bool) -> Table:
        """The history as a table; recorded unless ``write`` is false (a retry of a recorded one)."""
        everyone = instruction.params.get("everyone", False)
        tasks = self.store.last_tasks(instruction.params["n"], session=None if everyone else caller)
        rows = [
            {
                "seq": t.seq,
                "time": datetime.fromtimestamp(t.timestamp).strftime("%H:%M:%S"),
                "signature": t.signature,
                "status": t.status.value,
                "undone": f"by #{t.undone_by}" if t.undone else None,
                "duration": t.duration,
                "reason": t.reason,
                "timestamp": t.timestamp,
                "undone_by": t.undone_by,
                "session": t.session,
                "warnings": "; ".join(t.warnings),
            }
            for t in tasks
        ]
        if write:
            self._insert(instruction, request_id, caller, TaskStatus.SUCCEEDED, f"showed {len(rows)} tasks")
        columns = [*HISTORY_COLUMNS[:2], "session", *HISTORY_COLUMNS[2:]] if everyone else list(HISTORY_COLUMNS)
        if any(t.warnings for t in tasks):
            columns.append("warnings")
        return Table(rows, columns)

    def _insert(
        self,
        instruction: Instruction,
        request_id: str | None,
        session: str,
        status: TaskStatus = TaskStatus.QUEUED,
        reason: str = "",
    ) -> TaskRecord:
        request = TaskRequest(
            instruction.skill,
            instruction.signature,
            self.agent,
            instruction.params,
            instruction.objects,
            source=self.source,
            status=status,
            reason=reason,
            session=session,
        )
        return self.store.insert_task(request, request_id=request_id)

    def _only_agent(self) -> str:
        agents = [a.name for a in self.store.agents()]
        if len(agents) != 1:
            raise ValidationError(
                f"the graph at {self.store.location} has agents {agents or 'none'}; pass agent= one of them"
                if agents
                else f"the graph at {self.store.location} knows no robot yet; start one with "
                "Session(robot='twin') or `instructo serve`"
            )
        return agents[0]

    def __repr__(self) -> str:
        robot = type(self.robot).__name__ if self.robot is not None else "no robot here"
        return f"{self.agent} on {self.store.location}, {robot}"


def _make_robot(
    robot: str | Robot | None, data_dir: Path, scene: str | Path | None, realtime: float | None, meshcat: bool
) -> Robot | None:
    if robot is None:
        return None
    if robot == "twin":
        from instructo.robot.twin import DrakeTwin, TwinConfig

        cache = os.environ.get("INSTRUCTO_CACHE") or data_dir / "cache"
        twin: Robot = DrakeTwin(TwinConfig(scene=scene, cache_dir=cache, realtime_rate=realtime, meshcat=meshcat))
        return twin
    if isinstance(robot, str) and robot.startswith("ros2:"):
        from instructo.robot.ros2 import robot_from_spec

        return robot_from_spec(robot)
    if isinstance(robot, str):
        raise ValidationError(f"robot must be 'twin', 'ros2:NAMESPACE', a Robot object or None, not {robot!r}")
    return robot


def start_world(store: GraphStore, robot: Robot, world: str) -> str | None:
    """Begin ``robot``'s world as ``world`` says (see ``LocalBackend``): the time (ISO) of the
    record it resumed, or None when it starts from its scene (a reset, recorded if the graph knew
    this robot before)."""
    latest = store.observations.latest()
    last = latest.get(robot.agent.name)
    crashed = last is not None and last.source not in (CLOSED, RESET)
    if last is not None and (world == "resume" or (world == "auto" and crashed)):
        return resume_recorded_world(latest, robot)
    if last is not None or world == "fresh":
        record_world(store, robot, RESET)
    return None


def resume_recorded_world(latest: Mapping[str, ObservationRecord], twin: Any) -> str | None:
    """Put ``twin``'s world where the graph's ``latest`` observations put it; when they were taken
    (ISO time), or None if they hold no record of this robot (the scene file's world)."""
    if not callable(getattr(twin, "resume", None)):
        raise ValidationError(
            f"{type(twin).__name__} cannot be put where a record says (world='resume'): only a twin can; "
            "a real robot's world is where it is"
        )
    robot = latest.get(twin.agent.name)
    if robot is None:
        return None
    names = {spec.name for spec in twin.objects()}
    objects = {name: Pose(r.translation, r.orientation) for name, r in latest.items() if name in names}
    held = robot.held_object if robot.suction and robot.held_object in names else None
    twin.resume(objects, robot.joint_positions or None, held)
    when = iso_time(max(r.timestamp for r in latest.values()))
    log.info("resumed the world the graph recorded at %s%s", when, f" (holding {held})" if held else "")
    return when


def record_world(store: GraphStore, robot: Robot, source: str) -> None:
    """Every entity as the robot reads it now, in the graph with ``source``: RESET (the world
    starts afresh from its scene) or CLOSED (the session ended cleanly, nothing to resume)."""
    reading = robot.observe()
    store.observations.write(
        [dataclasses.replace(r, source=source) for r in observation_records(robot.agent.name, reading)]
    )


def _object_record(spec: ObjectSpec) -> ObjectRecord:
    return ObjectRecord(
        name=spec.name,
        color=spec.color,
        size=spec.size,
        centroid=spec.centroid,
        affordances=spec.affordances,
        mesh=spec.mesh,
        mass=spec.mass,
    )
