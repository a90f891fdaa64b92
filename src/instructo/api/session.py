"""``Session``: the instructions, for one robot, here or behind a service (one class over a backend).

    Session(...)                      -> LocalBackend: the graph, controller and twin (or robot) here
    instructo.connect(url, token)     -> Session over HttpBackend: a service elsewhere

The command methods (``pickup_brick``, ``move_hand``, ...) come from the command table
(``api.commands``): typed, generated into ``api/methods.py``; a session on a table with more
commands (``commands=COMMANDS.extended(spec)``) has those too, made from their specs. Every call
is validated, written to the graph as a Tasked event, run by the controller and (by default)
waited for (until it ends, or pauses: a breakpoint); ``wait=False`` queues and returns;
``strict=True`` raises on failure; Ctrl-C while waiting stops the robot.
"""

from __future__ import annotations

import builtins
import logging
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from instructo.api.backend import Backend
from instructo.api.commands import COMMANDS
from instructo.api.local import LocalBackend
from instructo.api.methods import COMMAND_NAMES, CommandMethods
from instructo.api.results import Table, TaskResult
from instructo.api.spec import CommandSpec, CommandTable, Trait
from instructo.api.text import parse as parse_instructions
from instructo.api.translation import Calls, Translator
from instructo.errors import RobotError, ServiceError, TaskFailedError, ValidationError
from instructo.kg.records import TaskStatus
from instructo.robot.interface import Robot
from instructo.storage.frames import FrameBound

log = logging.getLogger("instructo")

LONG_POLL_S = 25.0  # one wait on the backend; a longer wait is several
STILL_QUEUED_HINT_S = 15.0


class Session(CommandMethods):
    """Instructions for one robot, through one knowledge graph.

    ``data_dir``: where the embedded graph, model caches and camera frames live (default
    ``./.instructo/``). ``graph``: an external graph URL instead of the embedded one.
    ``robot``: ``"twin"`` (the Drake digital twin, started here), ``"ros2:NS"`` (a robot behind
    ROS 2, e.g. ``instructo ros2-twin``), a ``Robot`` object (yours to close), or None (run
    nothing here; a controller elsewhere serves the graph).
    ``translator``: what ``translate`` and ``say`` use (default: instructo.nl's offline one).
    ``frame_bound``: how many camera frames the data folder keeps (``storage.frames.FrameBound``).
    ``world``: where a twin started here begins: ``"auto"`` (the recorded world after a crash, else
    the scene file's), ``"resume"`` or ``"fresh"`` (see ``LocalBackend``).
    ``commands``: the command table (default: ``api.commands.COMMANDS``; ``COMMANDS.extended(spec)``
    adds commands of one's own). ``backend``: a ready backend instead (``instructo.connect`` passes
    the service's).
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
        translator: Translator | None = None,
        frame_bound: FrameBound | None = None,
        world: str = "auto",
        commands: CommandTable = COMMANDS,
        backend: Backend | None = None,
    ) -> None:
        self.echo = echo  # show_last_n_tasks prints its table (a service turns this off)
        self._closed = False
        self.backend: Backend = backend or LocalBackend(
            data_dir,
            graph,
            robot,
            scene=scene,
            realtime=realtime,
            meshcat=meshcat,
            agent=agent,
            source=source,
            translator=translator,
            frame_bound=frame_bound,
            world=world,
            commands=commands,
        )

    @property
    def commands(self) -> CommandTable:
        """The commands this session takes (its methods, its parser's, its service's)."""
        return self.backend.commands

    def __getattr__(self, name: str) -> Callable[..., Any]:
        """A command of this session's table beyond the default one's (their methods are generated)."""
        if name.startswith("_") or "backend" not in self.__dict__:
            raise AttributeError(name)
        spec = self.commands.get(name)
        if spec is None:
            raise AttributeError(f"Session has no command or attribute {name!r}; commands: {self.commands.allowed()}")
        return _method(self, spec)

    def __dir__(self) -> list[str]:
        return sorted({*super().__dir__(), *self.commands})

    def _command(self, name: str, arguments: dict[str, Any], wait: bool, strict: bool) -> Any:
        """Run command ``name`` of this session's table: what every command method calls."""
        spec = self.commands.command(name)
        return self._run(spec, spec.complete(spec.bind((), arguments)), wait=wait, strict=strict, request_id=None)

    # --- running commands ------------------------------------------------------------------------

    def submit(
        self,
        name: str,
        arguments: Mapping[str, Any] | None = None,
        *,
        wait: bool = True,
        strict: bool = False,
        request_id: str | None = None,
        session_id: str | None = None,
    ) -> Any:
        """Run one command by name with its arguments by name (what ``execute`` and the service use).

        ``wait`` and ``strict`` go to the commands that take them. With ``request_id`` a retry is
        safe: if a task with that id exists, its result is returned and nothing new is written.
        ``session_id``: the session the command is from, if not this one (a service's client)."""
        spec, bound = _by_name(self.commands, name, arguments)
        return self._run(spec, bound, wait=wait, strict=strict, request_id=request_id, session_id=session_id)

    def check(self, name: str, arguments: Mapping[str, Any] | None = None) -> None:
        """Validate one command as ``submit`` would, writing nothing: raises ValidationError with the
        reason, or returns (what the service uses to refuse a text before queueing any of it).

        save_last_n_tasks checks its name here; whether the history holds n tasks, when it runs.
        A local session's (the graph is here)."""
        self.local.check(*_by_name(self.commands, name, arguments))

    def execute(self, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
        """Run instructions given as text (parsed, never executed as Python); one result per call.

        Everything is parsed and checked before the first call runs."""
        calls = parse_instructions(text, self.commands)
        return [self.submit(call.name, call.bound(), wait=wait, strict=strict) for call in calls]

    # --- natural language ------------------------------------------------------------------------

    def translate(self, text: str) -> Calls:
        """The instruction calls plain English ``text`` means, checked, without running anything.

        ``translate("put the red brick on the blue one")`` -> ``["pickup_brick('red', offset=3)", ...]``.
        When the text is unclear, unknown or unsafe the list is empty, and its ``reason`` and
        ``candidates`` say why and what may have been meant (``instructo.nl`` for the details)."""
        self._check_open()
        return Calls(self.backend.translate(text))

    def say(self, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
        """Translate plain English ``text``, show the calls, run them (as ``execute`` does); one result per call.

        Raises ValidationError with the reason (and what may have been meant) when it finds no call."""
        calls = self.translate(text)
        if not calls:
            hint = f"; did you mean: {' | '.join(calls.candidates)}" if calls.candidates else ""
            raise ValidationError(f"no instruction understood: {calls.reason}{hint}")
        for call in calls:
            print(f">>> {call}")
        return self.execute("\n".join(calls), wait=wait, strict=strict)

    # --- looking -----------------------------------------------------------------------------

    def result(self, seq_or_result: int | TaskResult) -> TaskResult:
        """A task's result now, by its sequence number."""
        self._check_open()
        seq = seq_or_result.seq if isinstance(seq_or_result, TaskResult) else seq_or_result
        return self.backend.task(seq, 0)

    def wait(self, result: TaskResult, timeout: float | None = None, *, strict: bool = False) -> TaskResult:
        """Wait until a queued task ends or pauses (Ctrl-C stops the robot)."""
        return self._wait(result, timeout, strict)

    def tree(self) -> str:
        """The controller's behaviour tree with each node's status."""
        self._check_open()
        return self.backend.tree()

    @property
    def agent(self) -> str:
        """The robot's name in the graph."""
        return self.backend.agent

    @property
    def id(self) -> str:
        """This session's id (a uuid), written on each of its Tasked events: ``show_last_n_tasks`` and
        ``save_last_n_tasks`` read its own tasks unless given ``everyone=True``."""
        return self.backend.session_id

    @property
    def meshcat_url(self) -> str | None:
        return self.backend.meshcat_url

    @property
    def local(self) -> LocalBackend:
        """The graph, controller and robot of a local session (a remote one has none here)."""
        if not isinstance(self.backend, LocalBackend):
            raise ServiceError(f"this session runs on the service at {self.backend.location}: nothing of it is here")
        return self.backend

    # --- life ------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop what this session started (controller, twin, embedded graph server), or close its connection."""
        if self._closed:
            return
        self._closed = True
        self.backend.close()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<Session {self.backend!r}>"

    # --- internals ---------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise RobotError("this session is closed; start a new Session() (or connect again)")

    def _run(
        self,
        spec: CommandSpec,
        bound: Mapping[str, Any],
        *,
        wait: bool,
        strict: bool,
        request_id: str | None,
        session_id: str | None = None,
    ) -> Any:
        self._check_open()
        result = self.backend.submit(spec, {k: _plain(v) for k, v in bound.items()}, request_id, session_id)
        if isinstance(result, Table) and self.echo and spec.has(Trait.PRINTS) and not _at_a_prompt():
            print(result)  # at a prompt, the result's own echo shows it: once
        if isinstance(result, TaskResult) and wait and spec.waits:
            return self._wait(result, None, strict and spec.takes_strict)
        return result

    def _wait(self, result: TaskResult, timeout: float | None, strict: bool) -> TaskResult:
        start = time.monotonic()
        hinted = False
        try:
            while True:
                waited = time.monotonic() - start
                left = None if timeout is None else timeout - waited
                chunk = LONG_POLL_S if left is None else max(0.0, min(LONG_POLL_S, left))
                if not hinted and waited > STILL_QUEUED_HINT_S:
                    chunk = min(chunk, 1.0)
                result = self.backend.task(result.seq, chunk)
                if result.status.settled or (left is not None and left <= chunk):
                    break
                if not hinted and result.status is TaskStatus.QUEUED and waited > STILL_QUEUED_HINT_S:
                    hinted = True
                    log.warning(
                        "task #%d is still queued after %.0f s: is a controller running for %s on %s?",
                        result.seq,
                        waited,
                        self.agent,
                        self.backend.location,
                    )
        except KeyboardInterrupt:
            for stop in self.commands.with_trait(Trait.STOPS):
                self._run(stop, {}, wait=False, strict=False, request_id=None)
            raise
        if result.status is TaskStatus.PAUSED:  # held by pause(), a breakpoint or step(): the call returns
            log.info("%s (resume(), step() or stop())", result)
        elif result.status.terminal and not result.ok:
            if strict:
                raise TaskFailedError(str(result), status=result.status, reason=result.reason)
            log.warning("%s", result)
        elif result.warnings:  # it succeeded, but moved what it was not told to
            if strict:
                message = f"{result} (strict: a task with warnings fails)"
                raise TaskFailedError(message, status=result.status, reason="; ".join(result.warnings))
            log.warning("%s", result)
        return result


def _by_name(
    table: CommandTable, name: str, arguments: Mapping[str, Any] | None
) -> tuple[CommandSpec, dict[str, Any]]:
    """Command ``name``'s spec and its arguments by name, every one of them (what submit and check take)."""
    spec = table.command(name)
    if arguments is not None and not isinstance(arguments, Mapping):
        raise ValidationError(f"the arguments of {name} must be a mapping by name, got {type(arguments).__name__}")
    return spec, spec.complete(spec.bind((), arguments or {}))


def _plain(value: Any) -> Any:
    """An argument as plain data: NumPy arrays and numbers become lists and numbers."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def _at_a_prompt() -> bool:
    """Whether this runs at an interactive prompt (Python's, IPython's), which shows each result itself."""
    return hasattr(sys, "ps1") or bool(sys.flags.interactive) or bool(getattr(builtins, "__IPYTHON__", False))


def _method(session: Session, spec: CommandSpec) -> Callable[..., Any]:
    """The method of a command beyond the generated ones, bound to ``session``, from its spec."""

    def method(*args: Any, **kwargs: Any) -> Any:
        wait = kwargs.pop("wait", True) if spec.waits else True
        strict = kwargs.pop("strict", False) if spec.takes_strict else False
        bound = spec.complete(spec.bind(args, kwargs))
        return session._run(spec, bound, wait=wait, strict=strict, request_id=None)

    method.__name__ = spec.name
    method.__qualname__ = f"Session.{spec.name}"
    method.__doc__ = spec.doc
    method.__signature__ = spec.python_signature()  # type: ignore[attr-defined]
    return method


for _name in COMMAND_NAMES:  # the generated methods are the Session's: so their errors and help say
    getattr(Session, _name).__qualname__ = f"Session.{_name}"
