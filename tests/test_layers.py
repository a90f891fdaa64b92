"""The dependencies point one way: (evaluate ->) api -> controller -> skills -> robot; nothing in api imports nl."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src" / "instructo"
#: part -> the parts it must not import (directly or by a relative import).
FORBIDDEN = {
    "api": {"nl", "server", "evaluate"},
    "controller": {"api", "server", "nl", "evaluate"},
    "skills": {"api", "controller", "server", "nl", "evaluate"},
    "robot": {"api", "controller", "skills", "server", "nl", "kg", "evaluate"},
    "kg": {"api", "controller", "skills", "robot", "server", "nl", "evaluate"},
    "evaluate": {"controller", "skills", "server", "nl"},  # it drives a Session on a twin, like a user
}


def imported_parts(path: Path) -> set[str]:
    parts = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        parts |= {n.split(".")[1] for n in names if n.startswith("instructo.") and n.count(".") >= 1}
    return parts


@pytest.mark.parametrize("part", sorted(FORBIDDEN))
def test_no_part_imports_one_above_it(part: str):
    offenders = {
        str(path.relative_to(SRC)): sorted(imported_parts(path) & FORBIDDEN[part])
        for path in (SRC / part).rglob("*.py")
        if imported_parts(path) & FORBIDDEN[part]
    }
    assert offenders == {}


def test_the_checker_sees_a_forbidden_import(tmp_path: Path):
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from instructo.nl import translate\n")
    assert imported_parts(module) == {"nl"}


def test_the_http_client_loads_no_language_model():
    code = (
        "import sys, instructo, instructo.api.http\n"
        "print(sorted(m for m in sys.modules if m.startswith('instructo.nl')))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert run.stdout.strip() == "[]"
