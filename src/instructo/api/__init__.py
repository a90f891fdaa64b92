"""The instruction API: ``Session`` and the paper's commands."""

from instructo.api.default import (
    close_default_session,
    default_session,
    do_skill_from_library,
    drop_brick,
    move_by_object,
    move_hand,
    pickup_brick,
    save_last_n_tasks,
    say,
    set_default_session,
    show_last_n_tasks,
    skills,
    state,
    stop,
    translate,
    undo,
)
from instructo.api.results import TaskResult
from instructo.api.session import Session

__all__ = [
    "Session",
    "TaskResult",
    "close_default_session",
    "default_session",
    "do_skill_from_library",
    "drop_brick",
    "move_by_object",
    "move_hand",
    "pickup_brick",
    "save_last_n_tasks",
    "say",
    "set_default_session",
    "show_last_n_tasks",
    "skills",
    "state",
    "stop",
    "translate",
    "undo",
]
