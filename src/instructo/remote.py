"""Program a robot that another machine serves (``instructo serve``), with the local commands.

    import instructo
    robot = instructo.connect("http://127.0.0.1:8765", token="...")   # the URL and token serve printed
    robot.pickup_brick('red', offset=3)
    robot.show_last_n_tasks(5)

    # or, with INSTRUCTO_URL and INSTRUCTO_TOKEN set, the bare functions:
    from instructo.remote import *
    pickup_brick('red', offset=3)

``connect`` returns a ``Session`` (the one class with the commands) over the service's HTTP
backend (``api.http``): the same arguments, return types and errors, so a script runs
unchanged on either.
"""

from __future__ import annotations

import os
import threading
from typing import Any

from instructo.api import default as _default
from instructo.api.results import TaskResult
from instructo.api.session import Session
from instructo.errors import (
    GraphError,
    GraphUnavailableError,
    InstructoError,
    RobotError,
    ServiceError,
    SkillError,
    TaskFailedError,
    ValidationError,
)


def connect(url: str, token: str, *, echo: bool = True, **options: Any) -> Session:
    """A session on the robot that ``instructo serve`` runs at ``url``, with its ``token``.

    ``options`` go to the HTTP backend: ``cache_dir`` (camera frames), ``frames`` (False: download
    none), ``timeout`` (s for one request)."""
    from instructo.api.http import HttpBackend

    return Session(backend=HttpBackend(url, token, **options), echo=echo)


_default_remote: Session | None = None
_lock = threading.Lock()


def default_remote() -> Session:
    """The session on ``$INSTRUCTO_URL`` with ``$INSTRUCTO_TOKEN``, connected on first use."""
    global _default_remote
    with _lock:
        if _default_remote is None or _default_remote.closed:
            url, token = os.environ.get("INSTRUCTO_URL"), os.environ.get("INSTRUCTO_TOKEN")
            if not url or not token:
                raise ServiceError(
                    "set INSTRUCTO_URL and INSTRUCTO_TOKEN (both printed by `instructo serve`) to use the "
                    "functions of instructo.remote, or call instructo.connect(url, token)"
                )
            _default_remote = connect(url, token)
        return _default_remote


def close_default_remote() -> None:
    global _default_remote
    with _lock:
        if _default_remote is not None:
            _default_remote.close()
            _default_remote = None


globals().update(_default.bare_functions(default_remote))

#: What ``from instructo.remote import *`` gives: what ``from instructo import *`` gives, remotely.
__all__ = [
    "GraphError",
    "GraphUnavailableError",
    "InstructoError",
    "RobotError",
    "ServiceError",
    "Session",
    "SkillError",
    "TaskFailedError",
    "TaskResult",
    "ValidationError",
    "connect",
]
__all__ += _default.function_names()  # the commands of the table, then translate and say
