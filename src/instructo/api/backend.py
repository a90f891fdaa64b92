"""The seam under ``Session``: what a session needs from wherever its robot is.

    Session (the commands, waiting, strict, Ctrl-C)
       │ Backend: submit, task, translate, tree, close
       ├── LocalBackend (api/local.py): the graph here, the controller and robot (or twin) here
       └── HttpBackend  (api/http.py):  an ``instructo serve`` service elsewhere

Arguments reach a backend bound by name (never validated by the session: the backend that
owns the world validates against it, so local and remote refuse with the same words).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

from instructo.api.results import TaskResult
from instructo.api.spec import CommandSpec, CommandTable
from instructo.api.translation import Translation


class Backend(Protocol):
    """One robot and its graph, here or behind a service."""

    @property
    def agent(self) -> str:
        """The robot's name in the graph."""
        ...

    @property
    def location(self) -> str:
        """Where the graph (or the service) is, for messages."""
        ...

    @property
    def meshcat_url(self) -> str | None: ...

    @property
    def commands(self) -> CommandTable:
        """The commands it takes."""
        ...

    @property
    def session_id(self) -> str:
        """Who this backend's commands are from: written on every Tasked event it sends."""
        ...

    def submit(
        self, spec: CommandSpec, arguments: Mapping[str, Any], request_id: str | None, session: str | None = None
    ) -> Any:
        """Validate and run (or queue) one command; a TaskResult, a Table or a plain dict.

        With ``request_id``, a command that was written before under that id is not written again:
        its task is returned. ``session``: whose command it is, if not this backend's own (a
        service passes its client's)."""
        ...

    def task(self, seq: int, wait: float) -> TaskResult:
        """Task number ``seq`` now, or once it has ended if that is within ``wait`` s."""
        ...

    def translate(self, text: str) -> Translation: ...

    def tree(self) -> str:
        """The behaviour tree with each node's status."""
        ...

    def close(self) -> None: ...
