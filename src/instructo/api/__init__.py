"""The instruction API: ``Session``, the command table, and the default session (the bare functions
of the paper's commands are ``instructo``'s, made from the table by ``api.default.bare_functions``)."""

from instructo.api.commands import COMMANDS, command
from instructo.api.default import close_default_session, default_session, set_default_session
from instructo.api.results import Table, TaskResult
from instructo.api.session import Session
from instructo.api.spec import CommandSpec, CommandTable, Param, Trait

__all__ = [
    "COMMANDS",
    "CommandSpec",
    "CommandTable",
    "Param",
    "Session",
    "Table",
    "TaskResult",
    "Trait",
    "close_default_session",
    "command",
    "default_session",
    "set_default_session",
]
