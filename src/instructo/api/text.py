"""Instructions as text, parsed and never executed as Python.

Only calls of the commands in a command table (a session's, e.g. ``api.commands.COMMANDS``) with
literal arguments are accepted:
``pickup_brick('red', offset=3)``, several on separate lines or separated by
``;``. Anything else (imports, names, attribute access, arithmetic beyond a
negative number, loops, ...) is refused with a message naming what is allowed.
"""

from __future__ import annotations

import ast
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from instructo.api.spec import CommandSpec, CommandTable, call_signature
from instructo.errors import ValidationError

MAX_TEXT = 2000


@dataclass(frozen=True)
class Call:
    """One parsed instruction: a command and its literal arguments."""

    name: str
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = field(default_factory=dict)
    spec: CommandSpec | None = field(default=None, compare=False, repr=False)  # parse() sets it

    @property
    def command(self) -> CommandSpec:
        if self.spec is None:
            raise ValidationError(f"{self.name}: a call made by hand knows no command table; parse() gives one")
        return self.spec

    def bound(self) -> dict[str, Any]:
        """The arguments by parameter name."""
        return self.command.bind(self.args, self.kwargs)


def parse(text: str, commands: CommandTable) -> list[Call]:
    """The calls in ``text`` of the commands in ``commands``; raises ValidationError saying what is allowed."""
    allowed = commands.allowed
    if not isinstance(text, str):
        raise ValidationError(f"an instruction is text, got {type(text).__name__}")
    if len(text) > MAX_TEXT:
        raise ValidationError(f"an instruction is at most {MAX_TEXT} characters, got {len(text)}")
    if not text.strip():
        raise ValidationError(f"an empty instruction; allowed: {allowed()}")
    try:
        tree = ast.parse(text, mode="exec")
    except SyntaxError as exc:
        raise ValidationError(
            f"not a valid instruction ({exc.msg}); write calls like pickup_brick('red', offset=3)"
        ) from None
    except (ValueError, RecursionError, MemoryError):  # null bytes, or nesting too deep to parse
        raise ValidationError(
            "not a valid instruction (too deeply nested, or not plain text); "
            "write calls like pickup_brick('red', offset=3)"
        ) from None
    calls = [_call(statement, commands) for statement in tree.body]
    if not calls:
        raise ValidationError(f"no instruction found; allowed: {allowed()}")
    return calls


def _call(statement: ast.stmt, commands: CommandTable) -> Call:
    if not isinstance(statement, ast.Expr) or not isinstance(statement.value, ast.Call):
        raise _refuse(f"{type(statement).__name__.lower()} statements are not instructions", commands)
    node = statement.value
    if not isinstance(node.func, ast.Name):
        raise _refuse("only plain command names may be called (no attribute access)", commands)
    if node.func.id not in commands:
        raise _refuse(f"unknown command {node.func.id!r}", commands)
    args = tuple(_literal(a, commands) for a in node.args)
    kwargs: dict[str, Any] = {}
    for keyword in node.keywords:
        if keyword.arg is None:
            raise _refuse("**kwargs are not allowed", commands)
        kwargs[keyword.arg] = _literal(keyword.value, commands)
    call = Call(node.func.id, args, kwargs, commands[node.func.id])
    call.bound()  # wrong argument names fail here, before anything runs
    return call


def _literal(node: ast.expr, commands: CommandTable) -> Any:
    if isinstance(node, ast.Starred):
        raise _refuse("*args are not allowed", commands)
    try:
        value = ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        raise _refuse(
            f"arguments must be literals (numbers, strings, lists, dicts), not {_source(node)}", commands
        ) from None
    if isinstance(value, set | bytes | complex) or _has(value, (set, bytes, complex)):
        raise _refuse("arguments must be numbers, strings, lists or dicts", commands)
    return value


def _source(node: ast.expr) -> str:
    """The start of an argument's source, for a message (a deeply nested one cannot be unparsed)."""
    try:
        return repr(ast.unparse(node)[:60])
    except (RecursionError, MemoryError, ValueError):
        return "an expression nested too deeply to show"


def _has(value: Any, kinds: tuple[type, ...]) -> bool:
    if isinstance(value, kinds):
        return True
    if isinstance(value, list | tuple):
        return any(_has(v, kinds) for v in value)
    if isinstance(value, dict):
        return any(_has(k, kinds) or _has(v, kinds) for k, v in value.items())
    return False


def _refuse(why: str, commands: CommandTable) -> ValidationError:
    return ValidationError(f"{why}; allowed: {commands.allowed()} with literal arguments")


def format_calls(calls: Sequence[Call]) -> list[str]:
    """Calls back as text, in the API's own syntax."""
    return [call_signature(c.name, list(c.args), c.kwargs) for c in calls]
