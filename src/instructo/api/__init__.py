"""The instruction API: ``Session``, the command table, and the paper's commands as bare functions."""

from instructo.api import default as _default
from instructo.api.commands import COMMANDS, command
from instructo.api.default import close_default_session, default_session, function_names, set_default_session
from instructo.api.results import Table, TaskResult
from instructo.api.session import Session
from instructo.api.spec import CommandSpec, Param

globals().update({name: getattr(_default, name) for name in function_names()})

__all__ = [
    "COMMANDS",
    "CommandSpec",
    "Param",
    "Session",
    "Table",
    "TaskResult",
    "close_default_session",
    "command",
    "default_session",
    "set_default_session",
]
__all__ += function_names()  # the commands of the table, then translate and say

