"""The local backend: commands validated and run against the parts wired here (``api/wiring.py``).

A command is validated against the graph's objects and skills, written as a Tasked event, and
run by the controller; a meta or query command is answered by its spec's ``answer``
(``api/answers.py``): meta ones are recorded as done, queries write nothing. With ``robot=None``
only the graph is here: a controller elsewhere (``instructo serve``, another process) runs the tasks.
"""

from __future__ import annotations

import contextlib
import logging
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from instructo.api.catalog import ObjectCatalog
from instructo.api.commands import COMMANDS, library_skills
from instructo.api.results import TaskResult
from instructo.api.spec import Asked, CommandKind, CommandSpec, CommandTable, Instruction
from instructo.api.translation import Translation, Translator, default_translator
from instructo.api.wiring import LocalParts, wire
from instructo.api.world import WORLDS, record_world
from instructo.errors import InstructoError, RobotError, ValidationError
from instructo.kg import GraphStore
from instructo.kg.records import SkillRecord, TaskRecord, TaskRequest, TaskStatus
from instructo.robot.interface import Robot
from instructo.skills.world import CLOSED
from instructo.storage.frames import FrameBound

if TYPE_CHECKING:
    from instructo.controller.loop import TaskController

log = logging.getLogger("instructo")

POLL_S = 0.02


class LocalBackend:
    """A robot (or none) and its knowledge graph, in this process.

    ``data_dir``: the embedded graph, model caches and camera frames (default ``./.instructo/``).
    ``graph``: an external graph URL instead of the embedded one. ``robot``: ``"twin"`` (started
    here), a ``Robot`` object (its owner closes it), or None (a controller elsewhere serves the graph).
    ``frame_bound``: how many camera frames the data folder keeps, and their total size (default
    ``FrameBound.from_env()``: ``$INSTRUCTO_MAX_FRAMES``, ``$INSTRUCTO_MAX_FRAME_MB``, else 500 and 200 MB).
    ``session_id``: who this backend's tasks are from, written on each Tasked event (default: a new
    uuid); ``submit`` takes another for a service's client. ``commands``: the command table.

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
        commands: CommandTable = COMMANDS,
    ) -> None:
        if world not in WORLDS:
            raise ValidationError(f"world must be one of {', '.join(WORLDS)}, not {world!r}")
        self.session_id = session_id or uuid.uuid4().hex
        self.source = source
        self._translator = translator
        self._commands = commands
        self._closed = False
        self.parts: LocalParts = wire(
            data_dir,
            graph,
            robot,
            built_in_skills=library_skills(commands),
            scene=scene,
            realtime=realtime,
            meshcat=meshcat,
            agent=agent,
            frame_bound=frame_bound,
            world=world,
        )
        self._library: dict[str, SkillRecord] = {s.name: s for s in self.parts.library}
        self._catalog = ObjectCatalog(self.store.objects())

    # --- the parts

    @property
    def store(self) -> GraphStore:
        return self.parts.store

    @property
    def robot(self) -> Robot | None:
        return self.parts.robot

    @property
    def controller(self) -> TaskController | None:
        return self.parts.controller

    @property
    def data_dir(self) -> Path:
        return self.parts.data_dir

    @property
    def frames_dir(self) -> Path:
        return self.parts.frames_dir

    @property
    def resumed(self) -> str | None:
        """When the world a twin resumed was recorded (ISO time); None if it started from its scene."""
        return self.parts.resumed

    # --- what validation reads (api.spec.World)

    @property
    def catalog(self) -> ObjectCatalog:
        return self._catalog

    @property
    def library(self) -> Mapping[str, SkillRecord]:
        return self._library

    @property
    def commands(self) -> CommandTable:
        return self._commands

    # --- Backend

    @property
    def agent(self) -> str:
        return self.parts.agent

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
        asked = Asked(instruction, request_id, caller, record=existing is None)
        if spec.answer is not None:
            return spec.answer(self, asked)
        assert spec.kind is CommandKind.TASK
        return self.result(self.insert(instruction, asked))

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
            if task.status.settled or time.monotonic() >= deadline:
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
        if self._closed:
            return
        self._closed = True
        if self.controller is not None:
            self.controller.close()
        if self.robot is not None and self.parts.owns_robot:
            with contextlib.suppress(InstructoError):  # the next twin on this graph starts afresh
                record_world(self.store, self.robot, CLOSED)
            self.robot.close()
        self.store.close()

    # --- what the answers use (api/answers.py)

    def result(self, task: TaskRecord) -> TaskResult:
        return TaskResult.from_record(task, self.frames_dir)

    def refresh(self) -> None:
        """Read the objects and the library again (another session may have added to them)."""
        self._catalog = ObjectCatalog(self.store.objects())
        self._library = {s.name: s for s in self.store.library()}

    def learned(self, skill: SkillRecord) -> None:
        """A skill just saved joins the library validation reads (a new dict: other threads may be reading)."""
        self._library = {**self._library, skill.name: skill}

    def forgot(self, name: str) -> None:
        self._library = {n: s for n, s in self._library.items() if n != name}

    def insert(
        self, instruction: Instruction, asked: Asked, status: TaskStatus = TaskStatus.QUEUED, reason: str = ""
    ) -> TaskRecord:
        """Write ``instruction`` as a Tasked event from ``asked.caller`` (queued, or already done)."""
        request = TaskRequest(
            instruction.skill,
            instruction.signature,
            self.agent,
            instruction.params,
            instruction.objects,
            source=self.source,
            status=status,
            reason=reason,
            session=asked.caller,
        )
        return self.store.insert_task(request, request_id=asked.request_id)

    def __repr__(self) -> str:
        robot = type(self.robot).__name__ if self.robot is not None else "no robot here"
        return f"{self.agent} on {self.store.location}, {robot}"
