"""The default session behind ``from instructo import *``: started on first use, closed at exit.

Its data folder is ``$INSTRUCTO_DATA_DIR`` or ``./.instructo/``; its graph is
``$INSTRUCTO_GRAPH`` or the embedded one; its robot is the Drake twin.
"""

from __future__ import annotations

import atexit
import functools
import threading
from collections.abc import Callable
from typing import Any

from instructo.api.session import Session

_session: Session | None = None
_lock = threading.Lock()


def default_session() -> Session:
    """The default session, started on first use."""
    global _session
    with _lock:
        if _session is None or _session._closed:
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


def forwarder(cls: type, name: str, get: Callable[[], Any]) -> Callable[..., Any]:
    """A bare function calling method ``name`` of the object ``get()`` returns (its help is the method's)."""
    method = getattr(cls, name)

    @functools.wraps(method)
    def call(*args: Any, **kwargs: Any) -> Any:
        return getattr(get(), name)(*args, **kwargs)

    call.__wrapped__ = method  # type: ignore[attr-defined]
    return call


def _on_default(name: str) -> Callable[..., Any]:
    return forwarder(Session, name, default_session)


pickup_brick = _on_default("pickup_brick")
drop_brick = _on_default("drop_brick")
move_hand = _on_default("move_hand")
move_by_object = _on_default("move_by_object")
save_last_n_tasks = _on_default("save_last_n_tasks")
do_skill_from_library = _on_default("do_skill_from_library")
show_last_n_tasks = _on_default("show_last_n_tasks")
stop = _on_default("stop")
undo = _on_default("undo")
skills = _on_default("skills")
state = _on_default("state")
translate = _on_default("translate")
say = _on_default("say")
