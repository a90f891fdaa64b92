"""The tree, shown: ASCII, Graphviz dot, and nested plain data, with each node's current status."""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

STATUS_COLOURS = {
    Status.RUNNING: "royalblue",
    Status.SUCCESS: "forestgreen",
    Status.FAILURE: "firebrick",
    Status.INVALID: "gray60",
}


def ascii_tree(root: py_trees.behaviour.Behaviour) -> str:
    """The tree as text, each node with its status and feedback message."""
    return py_trees.display.ascii_tree(root, show_status=True)


def dot_tree(root: py_trees.behaviour.Behaviour) -> str:
    """The tree in Graphviz dot; node outlines coloured by status, labels carry it."""
    graph = py_trees.display.dot_tree(root)
    by_name = {node.get_name().strip('"'): node for node in graph.get_nodes()}
    for behaviour in [root, *root.iterate()]:
        node = by_name.get(behaviour.name)
        if node is None:
            continue
        label = str(node.get("label") or behaviour.name).strip('"')
        node.set("label", f'"{label}\\n[{behaviour.status.value}]"')
        node.set("color", STATUS_COLOURS[behaviour.status])
        node.set("penwidth", "3" if behaviour.status == Status.RUNNING else "1")
    return str(graph.to_string())


def tree_nodes(root: py_trees.behaviour.Behaviour) -> dict[str, Any]:
    """The tree as nested dicts: name, kind (selector, sequence, decorator, ...), status, message, children."""
    return {
        "name": root.name,
        "kind": _kind(root),
        "status": root.status.value,
        "message": root.feedback_message or "",
        "children": [tree_nodes(child) for child in root.children],
    }


def _kind(behaviour: py_trees.behaviour.Behaviour) -> str:
    if isinstance(behaviour, py_trees.composites.Selector):
        return "selector"
    if isinstance(behaviour, py_trees.composites.Sequence):
        return "sequence"
    if isinstance(behaviour, py_trees.composites.Parallel):
        return "parallel"
    if isinstance(behaviour, py_trees.decorators.Decorator):
        return "decorator"
    return "behaviour"
