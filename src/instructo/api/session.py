"""A programming session: the graph, the robot (or its twin) and the task controller, wired once.

Every instruction is validated, written to the graph as a Tasked event, run
by the controller, and (by default) waited for. A session with ``robot=None``
only talks to the graph: a controller elsewhere (``instructo serve``, another
process) runs its tasks.
"""

from __future__ import annotations

import inspect
import logging
import os
import time
from collections.abc import Mapping
from contextvars import ContextVar
from datetime import datetime
from pathlib import Path
from typing import Any

from instructo.api import commands
from instructo.api.commands import Instruction, ObjectCatalog
from instructo.api.results import Table, TaskResult, format_rows
from instructo.api.text import COMMANDS, Call
from instructo.api.text import allowed as allowed_commands
from instructo.api.text import parse as parse_instructions
from instructo.errors import RobotError, TaskFailedError, ValidationError
from instructo.kg import open_store
from instructo.kg.connect import default_data_dir
from instructo.kg.records import AgentRecord, ObjectRecord, SkillKind, SkillRecord, TaskRequest, TaskStatus
from instructo.robot.interface import Robot
from instructo.skills.custom import skill_from_tasks
from instructo.skills.library import ensure_library

log = logging.getLogger("instructo")

#: Commands that take ``wait=``; all but stop also take ``strict=``.
WAITABLE = frozenset(
    {
        "pickup_brick",
        "drop_brick",
        "move_hand",
        "move_by_object",
        "do_skill_from_library",
        "stop",
        "undo",
    }
)
STRICTABLE = WAITABLE - {"stop"}
#: Commands that write a Tasked event, so that a retry with the same request id can find it.
TASKED = WAITABLE | {"save_last_n_tasks"}

# The request id of the command ``submit`` is running, taken by the first Tasked event it writes.
_request_id: ContextVar[str | None] = ContextVar("instructo_request_id", default=None)

STILL_QUEUED_HINT_S = 15.0


class Session:
    """Instructions for one robot, through one knowledge graph.

    ``data_dir``: where the embedded graph, model caches and camera frames live (default
    ``./.instructo/``). ``graph``: an external graph URL instead of the embedded one.
    ``robot``: ``"twin"`` (the Drake digital twin, started here), a ``Robot`` object (yours to
    close), or None (run nothing here; a controller elsewhere serves the graph).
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
        echo: bool = True,
    ) -> None:
        self.data_dir = Path(data_dir) if data_dir is not None else default_data_dir()
        self.frames_dir = self.data_dir / "frames"
        self.source = source
        self.echo = echo  # show_last_n_tasks prints its table (a service turns this off)
        self._closed = False
        self.robot: Robot | None = None
        self._owns_robot = robot == "twin"  # a Robot object passed in is the caller's to close
        self.controller: Any = None
        self.store = open_store(graph, data_dir=self.data_dir)
        try:
            self.robot = self._make_robot(robot, scene, realtime, meshcat)
            if self.robot is not None:
                spec = self.robot.agent
                observation = self.robot.observe()
                self.store.register_scene(
                    AgentRecord(spec.name, spec.joint_names, observation.tip.translation, observation.tip.orientation),
                    [_object_record(o) for o in self.robot.objects()],
                )
                self.agent = spec.name
            else:
                self.agent = agent or self._only_agent()
            self.library: dict[str, SkillRecord] = {s.name: s for s in ensure_library(self.store)}
            self.catalog = ObjectCatalog(self.store.objects())
            if self.robot is not None:
                from instructo.controller.loop import TaskController

                self.controller = TaskController(
                    self.store, self.robot, agent=self.agent, frames_dir=self.frames_dir
                ).start()
        except BaseException:
            self.close()
            raise

    # --- the paper's instructions ------------------------------------------------------------

    def pickup_brick(self, obj: str, offset: float = 3, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """Pick up a brick (by color or name): approach ``offset`` cm above its key point, descend with
        suction on until grasped, rise ``offset`` cm. Succeeds only if holding."""
        return self._run(lambda: commands.pickup_brick(self.catalog, obj, offset), wait, strict)

    def drop_brick(
        self,
        orientation: list[float] = (0, 0, 0),
        offset: float = 3,
        *,
        wait: bool = True,
        strict: bool = False,
    ) -> TaskResult:
        """Rotate the held brick by ``orientation`` (degrees, roll-pitch-yaw about world axes through
        the tip), lower it ``offset`` cm, release it, rise ``offset`` cm."""
        return self._run(lambda: commands.drop_brick(orientation, offset), wait, strict)

    def move_hand(
        self,
        orientation: list[float] = (0, 0, 0),
        translation: list[float] = (0, 0, 0),
        *,
        wait: bool = True,
        strict: bool = False,
    ) -> TaskResult:
        """Move the tip by ``translation`` (cm, world axes: x forward, y left, z up) and rotate it by
        ``orientation`` (degrees, roll-pitch-yaw about world axes through the tip)."""
        return self._run(lambda: commands.move_hand(orientation, translation), wait, strict)

    def move_by_object(
        self, obj: str, translation: list[float] = (0, 0, 0), *, wait: bool = True, strict: bool = False
    ) -> TaskResult:
        """Put the tip at the object's key point plus ``translation`` (cm, world axes), keeping the
        tip's orientation."""
        return self._run(lambda: commands.move_by_object(self.catalog, obj, translation), wait, strict)

    def do_skill_from_library(
        self, name: str, mapping: Mapping[str, str] | None = None, *, wait: bool = True, strict: bool = False
    ) -> TaskResult:
        """Run a saved skill with its objects substituted: ``{'yellow': 'orange', 'red': 'green'}``."""
        self._refresh_library(name)
        return self._run(
            lambda: commands.do_skill_from_library(self.catalog, self.library, name, mapping), wait, strict
        )

    def save_last_n_tasks(self, name: str, n: int) -> TaskResult:
        """Save the last ``n`` robot tasks as the object-centric skill ``name``."""
        self._refresh_library()
        instruction = commands.save_last_n_tasks(self.library, name, n)
        tasks = self.store.last_tasks(instruction.params["n"], include_meta=False)
        if len(tasks) < instruction.params["n"]:
            raise ValidationError(f"the history holds only {len(tasks)} robot tasks; cannot save {n}")
        colors = {o.name: o.color for o in self.catalog.objects.values()}
        skill = skill_from_tasks(name, tasks, self.library, colors=colors)
        stored = self.store.add_skill(skill)
        self.library = {**self.library, stored.name: stored}  # a new dict: other threads may be reading
        steps = len(stored.children)
        record = self._record_meta(
            instruction,
            f"saved {name} from tasks {', '.join(f'#{t.seq}' for t in tasks)}; roles {', '.join(stored.roles)}",
        )
        log.info("saved skill %s (%d tasks, roles %s)", name, steps, ", ".join(stored.roles))
        return record

    def show_last_n_tasks(self, n: int = 10) -> Table:
        """Print the last ``n`` tasks and return them as dicts, oldest first."""
        instruction = commands.show_last_n_tasks(n)
        tasks = self.store.last_tasks(instruction.params["n"])
        rows = [
            {
                "seq": t.seq,
                "time": datetime.fromtimestamp(t.timestamp).strftime("%H:%M:%S"),
                "signature": t.signature,
                "status": t.status.value,
                "duration": t.duration,
                "reason": t.reason,
                "timestamp": t.timestamp,
            }
            for t in tasks
        ]
        table = Table(rows, ["seq", "time", "signature", "status", "duration", "reason"])
        if self.echo:
            print(format_rows(rows, table.columns))
        self._record_meta(instruction, f"showed {len(rows)} tasks")
        return table

    # --- control ---------------------------------------------------------------------------

    def stop(self, *, wait: bool = True) -> TaskResult:
        """Interrupt the running task (and cancel queued ones); the robot holds still."""
        return self._run(lambda: commands.control("stop"), wait, strict=False)

    def undo(self, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """Restore the robot and scene to before the last task."""
        return self._run(lambda: commands.control("undo"), wait, strict)

    def execute(self, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
        """Run instructions given as text (parsed, never executed as Python); one result per call.

        Everything is parsed and checked before the first call runs."""
        return execute_text(self, text, wait=wait, strict=strict)

    def submit(
        self,
        name: str,
        arguments: Mapping[str, Any] | None = None,
        *,
        wait: bool = True,
        strict: bool = False,
        request_id: str | None = None,
    ) -> Any:
        """Run one command by name with its arguments by name (what ``execute`` and the service use).

        ``wait`` and ``strict`` go to the commands that take them. With ``request_id`` a retry is
        safe: if a task with that id exists, its result is returned and nothing new is written."""
        bound = bind_arguments(type(self), name, arguments)
        if request_id is not None and name in TASKED:
            existing = self.store.task_by_request(request_id)
            if existing is not None:
                if wait and name in WAITABLE:
                    return self._wait(existing.element_id, None, strict and name in STRICTABLE)
                return TaskResult.from_record(existing, self.frames_dir)
        if name in WAITABLE:
            bound["wait"] = wait
        if name in STRICTABLE:
            bound["strict"] = strict
        token = _request_id.set(request_id)
        try:
            return getattr(self, name)(**bound)
        finally:
            _request_id.reset(token)

    def check(self, name: str, arguments: Mapping[str, Any] | None = None) -> None:
        """Validate one command as ``submit`` would, writing nothing: raises ValidationError with the
        reason, or returns. (What the service uses to refuse a text before queueing any of it.)

        save_last_n_tasks checks its name here; whether the history holds n tasks, when it runs."""
        bound = bind_arguments(type(self), name, arguments)
        if name in ("do_skill_from_library", "save_last_n_tasks"):
            self._refresh_library(bound.get("name") if name == "do_skill_from_library" else None)
        builders: dict[str, Any] = {
            "pickup_brick": lambda: commands.pickup_brick(self.catalog, **bound),
            "drop_brick": lambda: commands.drop_brick(**bound),
            "move_hand": lambda: commands.move_hand(**bound),
            "move_by_object": lambda: commands.move_by_object(self.catalog, **bound),
            "do_skill_from_library": lambda: commands.do_skill_from_library(self.catalog, self.library, **bound),
            "save_last_n_tasks": lambda: commands.save_last_n_tasks(self.library, **bound),
            "show_last_n_tasks": lambda: commands.show_last_n_tasks(**bound),
        }
        build = builders.get(name)
        if build is None:  # stop, undo, skills, state: nothing to check beyond their (no) arguments
            return
        try:
            build()
        except ValidationError:
            self.catalog = ObjectCatalog(self.store.objects())  # a newly added object, perhaps
            build()

    # --- natural language --------------------------------------------------------------------

    def translate(self, text: str) -> list[str]:
        """The instruction calls plain English ``text`` means, checked, without running anything.

        ``translate("put the red brick on the blue one")`` -> ``["pickup_brick('red', offset=3)", ...]``.
        When the text is unclear, unknown or unsafe the list is empty, and its ``reason`` and
        ``candidates`` say why and what may have been meant (``instructo.nl`` for the details)."""
        from instructo.nl import translate_for
        from instructo.nl.translation import Calls

        return Calls(translate_for(self, text))

    def say(self, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
        """Translate plain English ``text``, show the calls, run them (as ``execute`` does); one result per call.

        Raises ValidationError with the reason (and what may have been meant) when it finds no call."""
        return say_text(self, text, wait=wait, strict=strict)

    # --- looking -----------------------------------------------------------------------------

    def skills(self) -> Table:
        """The skill library with signatures."""
        self._refresh_library()
        rows = [
            {
                "name": s.name,
                "kind": s.kind.value,
                "signature": s.signature,
                "description": s.description,
                "roles": list(s.roles),
            }
            for s in self.library.values()
            if s.kind is not SkillKind.BASE
        ]
        return Table(rows, ["name", "kind", "signature", "description"])

    def state(self) -> dict[str, Any]:
        """The robot and every object, as plain data in metres, world frame."""
        if self.robot is not None:
            observation = self.robot.observe()
            objects = {s.name: {"pose": s.pose, "held": s.held} for s in observation.objects}
            robot = {
                "tip_translation": list(observation.tip.translation),
                "tip_orientation": list(observation.tip.orientation),
                "vacuum": observation.suction,
                "held_object": observation.held_object,
                "joint_positions": list(observation.joint_positions),
                "time": observation.time,
            }
            poses = {name: (o["pose"].translation, o["pose"].orientation, o["held"]) for name, o in objects.items()}
        else:
            latest = self.store.latest_observations()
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
        return {
            "robot": robot,
            "objects": {
                name: {
                    "color": self.catalog.objects[name].color if name in self.catalog.objects else name,
                    "centroid": list(translation),
                    "orientation": list(orientation),
                    "held": held,
                }
                for name, (translation, orientation, held) in poses.items()
            },
        }

    def result(self, seq_or_result: int | TaskResult) -> TaskResult:
        """A task's result now, by its sequence number."""
        seq = seq_or_result.seq if isinstance(seq_or_result, TaskResult) else seq_or_result
        return TaskResult.from_record(self.store.task_by_seq(seq), self.frames_dir)

    def wait(self, result: TaskResult, timeout: float | None = None, *, strict: bool = False) -> TaskResult:
        """Wait until a queued task ends (Ctrl-C stops the robot)."""
        return self._wait(result.element_id, timeout, strict)

    def tree(self) -> str:
        """The controller's behaviour tree with each node's status (local sessions)."""
        if self.controller is None:
            raise RobotError("this session runs no controller; ask the process that serves the robot")
        return self.controller.tree_ascii()

    @property
    def meshcat_url(self) -> str | None:
        return getattr(self.robot, "meshcat_url", None)

    # --- life ------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop what this session started: controller, twin, embedded graph server."""
        if self._closed:
            return
        self._closed = True
        if self.controller is not None:
            self.controller.close()
        if self.robot is not None and self._owns_robot:
            self.robot.close()
        self.store.close()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        robot = type(self.robot).__name__ if self.robot is not None else "no robot here"
        return f"<Session {self.agent} on {self.store.location}, {robot}>"

    # --- internals ---------------------------------------------------------------------------

    def _run(self, make: Any, wait: bool, strict: bool) -> TaskResult:
        if self._closed:
            raise RobotError("this session is closed; start a new Session()")
        try:
            instruction: Instruction = make()
        except ValidationError:
            self.catalog = ObjectCatalog(self.store.objects())  # a newly added object, perhaps
            instruction = make()
        task = self._insert(instruction)
        if not wait:
            return TaskResult.from_record(task, self.frames_dir)
        return self._wait(task.element_id, None, strict)

    def _wait(self, element_id: int, timeout: float | None, strict: bool) -> TaskResult:
        start = time.monotonic()
        hinted = False
        try:
            while True:
                task = self.store.task(element_id)
                if task.status.terminal:
                    break
                waited = time.monotonic() - start
                if timeout is not None and waited > timeout:
                    return TaskResult.from_record(task, self.frames_dir)
                if not hinted and task.status is TaskStatus.QUEUED and waited > STILL_QUEUED_HINT_S:
                    hinted = True
                    log.warning(
                        "task #%d is still queued after %.0f s: is a controller running for %s on %s?",
                        task.seq,
                        waited,
                        self.agent,
                        self.store.location,
                    )
                time.sleep(0.02)
        except KeyboardInterrupt:
            self.stop(wait=False)
            raise
        result = TaskResult.from_record(task, self.frames_dir)
        if not result.ok:
            if strict:
                raise TaskFailedError(str(result), status=result.status, reason=result.reason)
            log.warning("%s", result)
        return result

    def _record_meta(self, instruction: Instruction, reason: str) -> TaskResult:
        """An instruction the session answered itself, recorded as done (the paper's Table III)."""
        return TaskResult.from_record(self._insert(instruction, TaskStatus.SUCCEEDED, reason), self.frames_dir)

    def _insert(self, instruction: Instruction, status: TaskStatus = TaskStatus.QUEUED, reason: str = "") -> Any:
        request = TaskRequest(
            instruction.skill,
            instruction.signature,
            self.agent,
            instruction.params,
            instruction.objects,
            source=self.source,
            status=status,
            reason=reason,
        )
        return self.store.insert_task(request, request_id=_take_request_id())

    def _refresh_library(self, name: Any = None) -> None:
        if not isinstance(name, str) or name not in self.library:
            self.library = {s.name: s for s in self.store.library()}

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

    def _make_robot(self, robot: Any, scene: Any, realtime: float | None, meshcat: bool) -> Robot | None:
        if robot is None:
            return None
        if robot == "twin":
            from instructo.robot.twin import DrakeTwin, TwinConfig

            cache = os.environ.get("INSTRUCTO_CACHE") or self.data_dir / "cache"
            return DrakeTwin(TwinConfig(scene=scene, cache_dir=cache, realtime_rate=realtime, meshcat=meshcat))
        if isinstance(robot, str):
            raise ValidationError(f"robot must be 'twin', a Robot object or None, not {robot!r}")
        return robot


def execute_text(session: Any, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
    """Parse ``text`` (never executed as Python), then submit each call to ``session`` in turn.

    Shared by the local Session and the remote one, so that both read text the same way."""
    calls = parse_instructions(text)
    return [session.submit(call.name, call.bound(), wait=wait, strict=strict) for call in calls]


def say_text(session: Any, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
    """Translate ``text`` with ``session.translate``, print the calls, run them: shared by both sessions."""
    calls = session.translate(text)
    if not calls:
        hint = f"; did you mean: {' | '.join(calls.candidates)}" if calls.candidates else ""
        raise ValidationError(f"no instruction understood: {calls.reason}{hint}")
    for call in calls:
        print(f">>> {call}")
    return session.execute("\n".join(calls), wait=wait, strict=strict)


def bind_arguments(cls: type, name: str, arguments: Any) -> dict[str, Any]:
    """``arguments`` of command ``name`` by parameter name, checked: no unknown or missing ones."""
    if name not in COMMANDS:
        raise ValidationError(f"unknown command {name!r}; allowed: {allowed_commands()}")
    if arguments is not None and not isinstance(arguments, Mapping):
        raise ValidationError(f"the arguments of {name} must be a mapping by name, got {type(arguments).__name__}")
    bound = Call(name, (), dict(arguments or {})).bound()
    parameters = inspect.signature(getattr(cls, name)).parameters
    missing = [p for p in COMMANDS[name] if p not in bound and parameters[p].default is inspect.Parameter.empty]
    if missing:
        raise ValidationError(f"{name} needs {', '.join(missing)}; call it like {name}({', '.join(COMMANDS[name])})")
    return bound


def _take_request_id() -> str | None:
    """The running ``submit``'s request id, once: a stop sent while waiting must not reuse it."""
    request_id = _request_id.get()
    _request_id.set(None)
    return request_id


def _object_record(spec: Any) -> ObjectRecord:
    return ObjectRecord(
        name=spec.name,
        color=spec.color,
        size=spec.size,
        centroid=spec.centroid,
        affordances=spec.affordances,
        mesh=spec.mesh,
        mass=spec.mass,
    )
