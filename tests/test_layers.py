"""Which way instructo's imports point, written once in ``MAY_IMPORT``; and no module imports in a circle.

From the top: cli, server, the package's ``__init__``, nl, then api -> controller -> skills -> robot ->
perception; kg (the graph's store and records) for anyone above robot; storage and perception are leaves,
and errors, geometry and units lie under everything.

``MAY_IMPORT`` lists, for every part (each package and top-level module of
``src/instructo``), the parts it may import, and a test fails when a part is missing from it, so a new
package is placed before it lands. ``BACKENDS`` are reached only through their part's interface
(``instructo.kg``'s store and records; ``robot.interface``): only the wiring that chooses one imports it.

What counts as an import: ``import`` and ``from ... import`` statements anywhere in a module (at its top
level or inside a function), relative ones resolved. Not counted: that importing ``instructo.a.b`` first
runs ``instructo/__init__.py`` and ``instructo/a/__init__.py`` (every module would then be in a circle with
the package's ``__init__``), and modules named by a string (``robot/ros2/__init__.py``'s lazy ``_LAZY``).
For circles, imports under ``if TYPE_CHECKING:`` are not counted either, since they never run; for the
layers they are: a type is a dependency too.
"""

from __future__ import annotations

import ast
import graphlib
import subprocess
import sys
from collections import deque
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src" / "instructo"

#: The leaves under everything: they import nothing of instructo.
BASE = frozenset({"errors", "geometry", "units"})

#: part -> the parts it may import directly. A part is a package under src/instructo, a top-level module,
#: or ``instructo`` (the package's own ``__init__.py``).
MAY_IMPORT: dict[str, frozenset[str]] = {
    "errors": frozenset(),
    "geometry": frozenset(),
    "units": frozenset(),
    # pure maths on one camera frame (it runs on a RealSense's frames): of instructo, the leaves only
    "perception": BASE,
    "storage": BASE,  # the frame files on disk
    "kg": BASE,  # the graph: records, the store, its backends
    "plan": BASE,  # goals into plans over facts and skills' models it is handed (Fast Downward)
    "robot": BASE | {"perception"},  # the interface and its backends (the twin locates with perception)
    "skills": BASE | {"robot", "kg", "perception", "plan"},
    "controller": BASE | {"skills", "robot", "kg", "storage"},
    "api": BASE | {"controller", "skills", "robot", "kg", "storage", "plan"},  # never nl: English is above it
    "remote": BASE | {"api"},
    "demo": BASE | {"api"},
    "evaluate": BASE | {"api", "robot", "kg"},  # it drives a Session on a twin, like a user
    "nl": BASE | {"api", "kg"},
    "instructo": BASE | {"api", "nl", "remote"},  # the default session and its translator
    "server": BASE | {"instructo", "api", "nl", "kg"},  # ``instructo.__version__``
    "cli": BASE | {"api", "demo", "evaluate", "kg", "robot", "server", "skills"},  # skills: `instructo tree`
}

#: A backend (a module or package under a part) -> the parts besides its own that may import it: the wiring
#: that chooses it. Everyone else reaches it through its part's interface.
BACKENDS: dict[str, frozenset[str]] = {
    "kg.backend": frozenset(),
    "kg.cypher": frozenset(),
    "kg.embedded": frozenset(),
    "kg.falkordb_backend": frozenset(),
    "kg.watchdog": frozenset(),
    "robot.twin": frozenset({"api", "evaluate", "cli"}),
    "robot.ros2": frozenset({"api", "cli"}),
}

def module_name(path: Path, root: Path) -> str:
    relative = path.relative_to(root.parent).with_suffix("")
    return ".".join(relative.parts[:-1] if relative.name == "__init__" else relative.parts)


def import_graph(root: Path = SRC, *, type_checking: bool = True) -> dict[str, set[str]]:
    """Module -> the modules of ``root``'s package it imports (``type_checking``: counting those under
    ``if TYPE_CHECKING:``). ``from a.b import c`` imports ``a.b.c`` when that is a module, else ``a.b``."""
    files = {module_name(path, root): path for path in sorted(root.rglob("*.py"))}
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets = set()
        for target in _imports(ast.parse(path.read_text()), package, type_checking):
            while target and target not in files:
                target = target.rpartition(".")[0]
            if target and target != name:
                targets.add(target)
        graph[name] = targets
    return graph


def _imports(node: ast.AST, package: str, type_checking: bool) -> Iterator[str]:
    if isinstance(node, ast.Import):
        yield from (alias.name for alias in node.names)
    elif isinstance(node, ast.ImportFrom):
        base = node.module or ""
        if node.level:
            above = package.split(".")[: len(package.split(".")) - node.level + 1]
            base = ".".join(above + ([node.module] if node.module else []))
        yield from (f"{base}.{alias.name}" for alias in node.names)
    else:
        skip = isinstance(node, ast.If) and not type_checking and _is_type_checking(node.test)
        for child in node.orelse if skip and isinstance(node, ast.If) else ast.iter_child_nodes(node):
            yield from _imports(child, package, type_checking)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def part(module: str) -> str:
    """``instructo.robot.twin.goals`` -> ``robot``; the package itself -> ``instructo``."""
    return module.split(".")[1] if "." in module else module


def circles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """One circle through each group of two or more modules that import each other (a strongly connected
    component of ``graph``), as the modules along it, the first repeated at the end."""
    reach = {module: _reachable(graph, module) for module in graph}
    found, seen = [], set()
    for module in sorted(graph):
        group = {other for other in reach[module] if module in reach[other]} | {module}
        if module in seen or len(group) < 2:
            continue
        seen |= group
        found.append(_circle_through(graph, module, group))
    return found


def _reachable(graph: Mapping[str, set[str]], start: str) -> set[str]:
    reached, todo = set(), [start]
    while todo:
        for target in graph.get(todo.pop(), ()):
            if target not in reached:
                reached.add(target)
                todo.append(target)
    return reached


def _circle_through(graph: Mapping[str, set[str]], start: str, group: set[str]) -> list[str]:
    """The shortest way from ``start`` back to itself inside ``group`` (breadth first)."""
    came_from: dict[str, str] = {}
    todo = deque([start])
    while todo:
        module = todo.popleft()
        for target in sorted(graph[module] & group):
            if target == start:
                path = [module]
                while path[-1] != start:
                    path.append(came_from[path[-1]])
                return [*reversed(path), start]
            if target not in came_from:
                came_from[target] = module
                todo.append(target)
    raise AssertionError(f"{start} is in no circle")


GRAPH = import_graph()
CIRCLE_GRAPH = import_graph(type_checking=False)


def test_every_part_is_placed_in_the_table():
    parts = {"instructo"} | {path.parent.name for path in SRC.glob("*/__init__.py")}
    parts |= {path.stem for path in SRC.glob("*.py") if path.stem != "__init__"}
    assert sorted(parts - MAY_IMPORT.keys()) == [], "place the new part in MAY_IMPORT"
    assert sorted(MAY_IMPORT.keys() - parts) == [], "a part in MAY_IMPORT no longer exists"
    assert sorted(set().union(*MAY_IMPORT.values()) - MAY_IMPORT.keys()) == []


def test_the_table_points_one_way():
    order = list(graphlib.TopologicalSorter(MAY_IMPORT).static_order())  # raises CycleError with the circle
    assert set(order) == MAY_IMPORT.keys()


@pytest.mark.parametrize("name", sorted(MAY_IMPORT))
def test_a_part_imports_only_what_the_table_allows(name: str):
    offenders = {
        module: sorted(imported)
        for module, targets in GRAPH.items()
        if part(module) == name
        and (imported := {t for t in targets if part(t) != name and part(t) not in MAY_IMPORT[name]})
    }
    assert offenders == {}, f"{name} may import only {sorted(MAY_IMPORT[name])}; it imports {offenders}"


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_a_backend_is_imported_only_by_its_part_and_the_wiring(backend: str):
    prefix = f"instructo.{backend}"
    assert prefix in GRAPH, f"{backend} is not a module any more"
    allowed = BACKENDS[backend] | {backend.partition(".")[0]}
    offenders = {
        module: sorted(t for t in targets if t == prefix or t.startswith(f"{prefix}."))
        for module, targets in GRAPH.items()
        if part(module) not in allowed and any(t == prefix or t.startswith(f"{prefix}.") for t in targets)
    }
    assert offenders == {}, f"reach {backend} through its part's interface, not as {offenders}"


def test_no_module_imports_in_a_circle():
    found = [" -> ".join(circle) for circle in circles(CIRCLE_GRAPH)]
    assert found == [], "modules that import each other in a circle:\n" + "\n".join(found)


def test_the_checker_sees_imports_in_functions_and_relative_ones(tmp_path: Path):
    root = tmp_path / "pkg"
    (root / "a").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "a" / "__init__.py").write_text("from .x import f\n")
    (root / "a" / "x.py").write_text("def f():\n    from pkg.b import g\n")
    (root / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.a import x\nelse:\n    import pkg\n"
    )
    assert import_graph(root) == {
        "pkg": set(),
        "pkg.a": {"pkg.a.x"},
        "pkg.a.x": {"pkg.b"},
        "pkg.b": {"pkg", "pkg.a.x"},
    }
    assert import_graph(root, type_checking=False)["pkg.b"] == {"pkg"}


def test_the_checker_prints_a_circle():
    graph = {"p.a": {"p.b"}, "p.b": {"p.c", "p.d"}, "p.c": {"p.a"}, "p.d": set(), "p.e": {"p.e"}}
    assert circles(graph) == [["p.a", "p.b", "p.c", "p.a"]]


def test_the_http_client_loads_no_language_model():
    code = (
        "import sys, instructo, instructo.api.http\n"
        "print(sorted(m for m in sys.modules if m.startswith('instructo.nl')))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert run.stdout.strip() == "[]"
