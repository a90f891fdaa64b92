"""The docs' command tables say what the command table says: every command once, with its signature.

A command added to (or changed in) ``api/commands.py`` fails here until the README's table and
docs/instructions.md's show it as ``CommandSpec.shown_signature()`` writes it.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from instructo.api.commands import COMMANDS

ROOT = Path(__file__).resolve().parents[2]
CALL = re.compile(r"`([a-z_]+)\(([^`]*)\)`")


def table_calls(text: str, header: str) -> dict[str, list[str]]:
    """Each command named in the calls column of the Markdown table under ``header``, with the
    signatures written for it (the column of the header's cell that says "command" or "instructions")."""
    lines = text.splitlines()
    start = lines.index(header)
    column = next(i for i, cell in enumerate(header.split("|")) if cell.strip() in ("command", "instructions"))
    found: dict[str, list[str]] = {}
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        for name, arguments in CALL.findall(line.split("|")[column]):
            if name in COMMANDS:
                found.setdefault(name, []).append(f"{name}({arguments})")
    return found


@pytest.mark.parametrize(
    ("page", "header"),
    [("README.md", "| kind | instructions |"), ("docs/instructions.md", "| command | what it does |")],
)
def test_the_page_lists_every_command_once_as_the_table_signs_it(page: str, header: str) -> None:
    calls = table_calls((ROOT / page).read_text(), header)
    missing = [name for name in COMMANDS if name not in calls]
    assert not missing, f"{page}'s command table lacks {missing}"
    wrong = {
        name: written
        for name, written in calls.items()
        if written != [COMMANDS[name].shown_signature()]
    }
    assert not wrong, f"{page} writes these otherwise than the command table: " + "; ".join(
        f"{written} (the table: {COMMANDS[name].shown_signature()})" for name, written in wrong.items()
    )


def test_the_checker_sees_a_stale_signature() -> None:
    header = "| kind | instructions |"
    stale = f"{header}\n|---|---|\n| history | `show_last_n_tasks(n=10, everyone=False)`, `grasp()` |\n\n| `stop()` |"
    assert table_calls(stale, header) == {
        "show_last_n_tasks": ["show_last_n_tasks(n=10, everyone=False)"],
        "grasp": ["grasp()"],
    }
