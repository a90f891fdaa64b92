"""instructo: program robot manipulators by instructions.

    from instructo import *            # a default session: embedded graph + simulated Panda
    pickup_brick('red', offset=3)       # offsets and translations in cm, angles in degrees
    move_by_object('blue', translation=[0, 0, 8])
    drop_brick(offset=3)
    save_last_n_tasks('PileBrickOnBrick', 3)
    do_skill_from_library('PileBrickOnBrick', {'red': 'green', 'blue': 'yellow'})
    show_last_n_tasks(10)
    say("put the green brick on the yellow one")   # plain English: shown, checked, then run

The same commands are methods of ``Session``; ``connect(url, token)`` gives them for a robot
that ``instructo serve`` runs elsewhere (``from instructo.remote import *``: the bare functions).
"""

from instructo.api import (
    Session,
    TaskResult,
    do_skill_from_library,
    drop_brick,
    move_by_object,
    move_hand,
    pickup_brick,
    save_last_n_tasks,
    say,
    show_last_n_tasks,
    skills,
    state,
    stop,
    translate,
    undo,
)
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
    "do_skill_from_library",
    "drop_brick",
    "move_by_object",
    "move_hand",
    "pickup_brick",
    "save_last_n_tasks",
    "say",
    "show_last_n_tasks",
    "skills",
    "state",
    "stop",
    "translate",
    "undo",
]
