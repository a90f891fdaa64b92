"""The default session behind ``from instructo import *``: started on first use, closed at exit.

Its data folder is ``$INSTRUCTO_DATA_DIR`` or ``./.instructo/``; its graph is
``$INSTRUCTO_GRAPH`` or the embedded one; its robot is the Drake twin. ``bare_functions``
makes the module-level commands (``instructo`` installs them on this session, ``instructo.remote``
on a service's).
"""

from __future__ import annotations

import atexit
import functools
import inspect
import threading
from collections.abc import Callable
from typing import Any

from instructo.api.commands import COMMANDS
from instructo.api.session import Session
from instructo.api.spec import CommandSpec, CommandTable

#: Session methods that are bare functions too, besides the commands of the table.
LANGUAGE = ("translate", "say")

_session: Session | None = None
_lock = threading.Lock()


def default_session() -> Session:
    """The default session, started on first use."""
    global _session
    with _lock:
        if _session is None or _session.closed:
            _session = Session()
            atexit.register(close_default_session)
        return _session


def set_default_session(session: Session | None) -> Session | None:
    """Make ``session`` the one the bare functions use (``None``: start one on next use).

    Returns the previous default session, not closed: a notebook or a test that made its own
    session (on its own robot or data folder) hands it to ``from instructo import *`` this way."""
    global _session
    with _lock:
        previous, _session = _session, session
        return previous


def close_default_session() -> None:
    global _session
    with _lock:
        if _session is not None:
            _session.close()
            _session = None


def forwarder(name: str, get: Callable[[], Session]) -> Callable[..., Any]:
    """A bare function calling method ``name`` of the session ``get()`` returns (its help is the method's)."""
    method = getattr(Session, name)

    @functools.wraps(method)
    def call(*args: Any, **kwargs: Any) -> Any:
        return getattr(get(), name)(*args, **kwargs)

    signature = inspect.signature(method)
    call.__signature__ = signature.replace(parameters=list(signature.parameters.values())[1:])  # type: ignore[attr-defined]
    return call


def command_function(spec: CommandSpec, get: Callable[[], Session]) -> Callable[..., Any]:
    """The bare function of command ``spec`` on the session ``get()`` returns: its signature and help are the spec's."""

    def call(*args: Any, **kwargs: Any) -> Any:
        return getattr(get(), spec.name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = spec.name
    call.__doc__ = spec.doc
    call.__signature__ = spec.python_signature()  # type: ignore[attr-defined]
    return call


def bare_functions(get: Callable[[], Session], commands: CommandTable = COMMANDS) -> dict[str, Callable[..., Any]]:
    """The module-level functions: every command of ``commands``, then translate and say, on ``get()``
    (``from instructo import *`` on the default session, ``from instructo.remote import *`` on a service's)."""
    functions = {spec.name: command_function(spec, get) for spec in commands.values()}
    return functions | {name: forwarder(name, get) for name in LANGUAGE}


def function_names(commands: CommandTable = COMMANDS) -> list[str]:
    return [*commands, *LANGUAGE]
