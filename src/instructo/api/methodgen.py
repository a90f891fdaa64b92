"""Writes ``api/methods.py``: the Session's command methods, typed, from the command table.

    python -m instructo.api.methodgen        # after changing a spec in api/commands.py

The methods are generated code rather than attributes set at run time so that mypy and an IDE see
``pickup_brick(obj: str, offset: float = 3, *, wait: bool = True, strict: bool = False) -> TaskResult``;
``tests/api/test_methods.py`` fails while the file is not what this writes.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

from instructo.api.commands import COMMANDS
from instructo.api.spec import REQUIRED, CommandSpec, CommandTable

TARGET = Path(__file__).with_name("methods.py")

HEADER = '''"""The Session's command methods, typed: GENERATED from the command table, do not edit.

Change the spec in ``api/commands.py``, then run ``python -m instructo.api.methodgen``
(``tests/api/test_methods.py`` fails while this file is stale).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, cast

from instructo.api.results import Table, TaskResult

__all__ = ["COMMAND_NAMES", "CommandMethods"]

#: The commands these methods stand for, in the table's order.
COMMAND_NAMES = {names}


class CommandMethods:
    """The commands of the default table as methods; ``_command`` runs one by name (``Session``'s)."""

    def _command(self, name: str, arguments: dict[str, Any], wait: bool, strict: bool) -> Any:
        raise NotImplementedError
'''


def render(table: CommandTable = COMMANDS) -> str:
    """The source of ``api/methods.py`` for ``table``."""
    names = "(\n" + "".join(f"    {name!r},\n" for name in table) + ")"
    return HEADER.format(names=names) + "".join(_method(spec) for spec in table.values())


def _method(spec: CommandSpec) -> str:
    parameters = []
    for p in spec.params:
        default = "" if p.default is REQUIRED else f" = {p.default!r}"
        parameters.append(f"{p.name}: {p.kind.hint}{default}")
    if spec.waits:
        parameters += ["*", "wait: bool = True"] + (["strict: bool = False"] if spec.takes_strict else [])
    arguments = "{" + ", ".join(f"{p.name!r}: {p.name}" for p in spec.params) + "}"
    wait = "wait" if spec.waits else "True"
    strict = "strict" if spec.takes_strict else "False"
    doc = textwrap.indent(spec.doc.replace("\\", "\\\\").replace('"""', '\\"\\"\\"'), " " * 8).strip()
    return f'''
    def {spec.name}(self, {", ".join(["self", *parameters][1:])}) -> {spec.result_hint}:
        """{doc}"""
        return cast({spec.result_hint}, self._command({spec.name!r}, {arguments}, {wait}, {strict}))
'''.replace("(self, )", "(self)")


def formatted(source: str) -> str:
    """``source`` as ``ruff format`` writes it (the project's style: ruff is in the test extra)."""
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if ruff is None:
        raise SystemExit("the generator formats with ruff: install the test extra (make install-test)")
    command = [ruff, "format", "--stdin-filename", str(TARGET), "-"]
    done = subprocess.run(command, input=source, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"ruff could not format the generated methods: {done.stderr}")
    return done.stdout


def main() -> int:
    source = formatted(render())
    if TARGET.exists() and TARGET.read_text() == source:
        print(f"{TARGET} is up to date")
        return 0
    TARGET.write_text(source)
    print(f"wrote {TARGET} ({len(COMMANDS)} commands)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
