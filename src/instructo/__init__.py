"""instructo: program robot manipulators by instructions.

    from instructo import *            # a default session: embedded graph + simulated Panda
    pickup_brick('red', offset=3)       # offsets and translations in cm, angles in degrees
    move_by_object('blue', translation=[0, 0, 8])
    drop_brick(offset=3)
    save_last_n_tasks('PileBrickOnBrick', 3)
    do_skill_from_library('PileBrickOnBrick', {'red': 'green', 'blue': 'yellow'})
    show_last_n_tasks(10)
    say("put the green brick on the yellow one")   # plain English: shown, checked, then run

The same commands are methods of ``Session``; ``connect(url, token)`` gives a Session on a robot
that ``instructo serve`` runs elsewhere (``from instructo.remote import *``: the bare functions).

This module is where the parts are composed: the instruction API gets its default translator
(``instructo.nl``'s, made on first use) here, so ``api`` imports nothing from ``nl``.
"""

from __future__ import annotations

from instructo.api import default as _default
from instructo.api.results import TaskResult
from instructo.api.session import Session
from instructo.api.translation import Translator, set_default_translator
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
from instructo.remote import connect

__version__ = "0.1.0"


def _nl_translator() -> Translator:
    from instructo.nl import SessionTranslator

    return SessionTranslator()


set_default_translator(_nl_translator)
globals().update(_default.bare_functions(_default.default_session))

#: What ``from instructo import *`` gives: the commands, the session, the errors.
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

