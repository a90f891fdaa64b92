"""A skill's tree out of instructo: BehaviorTree.CPP v4 XML (which Groot2 opens) and Graphviz (dot, svg).

The tree is the skill's own (Fig. 3), nodes in the order the graph keeps them: a ``sequence`` node
becomes a Sequence, a ``condition`` a Condition, a ``step`` an Action of its base skill whose ports are
the step's data. Steps are numbered 1, 2, 3, ... as Algorithm 1 runs them (what ``break_before``
takes). At run time each step runs as its base skill's tree (Fig. 5: done?, ready?, controller,
verified?); the controller's ``tree_dot`` shows that.

    SkillRecord ──► behaviortree_xml(skill)   xml.etree: <root BTCPP_format="4"> + <TreeNodesModel>
                └─► py_tree(skill) ──► dot_text(skill)  py_trees.display.dot_tree (pydot)
                                   └─► svg_text(skill)  pydot, through Graphviz's ``dot`` program

Port values: a number, a word or true/false as text; a call parameter (``{"param": "offset"}``) as
BehaviorTree.CPP's blackboard reference ``{offset}``; anything else as JSON after BehaviorTree.CPP's
``json:`` prefix.
"""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from typing import Any

import py_trees

from instructo.errors import InstructoError, ValidationError
from instructo.kg.records import SkillNode, SkillRecord
from instructo.skills.steps import CONDITIONS

FORMATS = ("xml", "dot", "svg")
#: The Debian package with Graphviz's ``dot`` program, which svg needs.
GRAPHVIZ_PACKAGE = "graphviz"


def numbered(children: tuple[SkillNode, ...]) -> Iterator[tuple[SkillNode, int, int]]:
    """Every node of a skill tree in order (depth first, parents first) with its depth (1 for the
    skill's children) and, for a step, its number (1, 2, ...; 0 for other nodes)."""
    count = 0

    def visit(nodes: tuple[SkillNode, ...], depth: int) -> Iterator[tuple[SkillNode, int, int]]:
        nonlocal count
        for node in nodes:
            if node.kind == "step":
                count += 1
                yield node, depth, count
            else:
                yield node, depth, 0
            yield from visit(node.children, depth + 1)

    return visit(children, 1)


# --- BehaviorTree.CPP ------------------------------------------------------------------------------


def _condition_id(node: SkillNode) -> str:
    check = str(node.data.get("check", ""))
    return "".join(part.capitalize() for part in check.split("_")) or "Condition"


def port_value(value: Any) -> str:
    """A step's data value as a BehaviorTree.CPP port string (see the module's docstring)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float | str):
        return str(value)
    if isinstance(value, Mapping) and set(value) == {"param"}:
        return "{" + str(value["param"]) + "}"
    return "json:" + json.dumps(value, separators=(",", ":"))


def behaviortree_xml(skill: SkillRecord) -> str:
    """The skill's tree as BehaviorTree.CPP v4 XML: one BehaviorTree with the skill's name, its nodes
    in order, and a TreeNodesModel declaring the actions (one per base skill, with its ports) and the
    conditions, so that Groot2 shows them without asking."""
    if not skill.children:
        raise ValidationError(f"{skill.name} is a {skill.kind.value} skill without a tree of steps")
    root = ET.Element("root", {"BTCPP_format": "4", "main_tree_to_execute": skill.name})
    tree = ET.SubElement(root, "BehaviorTree", {"ID": skill.name})
    top = ET.SubElement(tree, "Sequence", {"name": skill.name})
    actions: dict[str, set[str]] = {}
    conditions: dict[str, set[str]] = {}
    parents: list[ET.Element] = [top]
    for node, depth, number in numbered(skill.children):
        del parents[depth:]
        parent = parents[-1]
        if node.kind == "sequence":
            element = ET.SubElement(parent, "Sequence", {"name": node.name})
        elif node.kind == "condition":
            ports = {k: port_value(v) for k, v in node.data.items() if k != "check"}
            conditions.setdefault(_condition_id(node), set()).update(ports)
            element = ET.SubElement(parent, _condition_id(node), {"name": node.name, **ports})
        elif node.kind == "step":
            base = node.base_skill or "Action"
            ports = {"step": str(number), **{k: port_value(v) for k, v in node.data.items()}}
            actions.setdefault(base, set()).update(ports)
            element = ET.SubElement(parent, base, {"name": node.name, **ports})
        else:
            raise ValidationError(f"skill node {node.name!r} has unknown kind {node.kind!r}")
        parents.append(element)
    model = ET.SubElement(root, "TreeNodesModel")
    for kind, declared in (("Action", actions), ("Condition", conditions)):
        for node_id, names in sorted(declared.items()):
            entry = ET.SubElement(model, kind, {"ID": node_id})
            for port in sorted(names):
                ET.SubElement(entry, "input_port", {"name": port})
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


# --- Graphviz --------------------------------------------------------------------------------------


def py_tree(skill: SkillRecord) -> py_trees.behaviour.Behaviour:
    """The skill's tree as py_trees behaviours (for display only: they never tick): sequences as
    Sequences, a step as ``"2. Approach (Cartesian)"``, a condition by its name."""
    if not skill.children:
        raise ValidationError(f"{skill.name} is a {skill.kind.value} skill without a tree of steps")
    top = py_trees.composites.Sequence(skill.name, memory=True)
    parents: list[py_trees.composites.Composite] = [top]
    for node, depth, number in numbered(skill.children):
        del parents[depth:]
        if node.kind == "sequence":
            composite = py_trees.composites.Sequence(node.name, memory=True)
            parents[-1].add_child(composite)
            parents.append(composite)
            continue
        if node.kind == "step":
            name = f"{number}. {node.name} ({node.base_skill})"
        else:
            name = CONDITIONS.get(str(node.data.get("check")), node.name)
            if node.data.get("object"):
                name += f" ({node.data['object']})"
        parents[-1].add_child(py_trees.behaviours.Dummy(name))
        parents.append(parents[-1])  # a leaf: its (empty) children stay with its parent
    return top


def dot_graph(skill: SkillRecord) -> Any:
    """The skill's tree as a pydot graph named after the skill (py_trees' own drawing: sequences as
    boxes, leaves as ellipses)."""
    graph = py_trees.display.dot_tree(py_tree(skill))
    graph.set_name(skill.name)
    return graph


def dot_text(skill: SkillRecord) -> str:
    """The skill's tree in Graphviz dot."""
    return str(dot_graph(skill).to_string())


def svg_text(skill: SkillRecord) -> str:
    """The skill's tree drawn as SVG by Graphviz's ``dot`` program (Debian package ``graphviz``)."""
    if shutil.which("dot") is None:
        raise InstructoError(
            f"svg needs Graphviz's 'dot' program, which is not installed: on Debian or Ubuntu "
            f"'sudo apt-get install {GRAPHVIZ_PACKAGE}' (or export --format dot, or --format xml for Groot2)"
        )
    svg = dot_graph(skill).create(prog="dot", format="svg")
    return svg.decode("utf-8") if isinstance(svg, bytes) else str(svg)


def export(skill: SkillRecord, fmt: str) -> str:
    """The skill's tree as ``fmt``: "xml" (BehaviorTree.CPP v4), "dot" or "svg"."""
    if fmt == "xml":
        return behaviortree_xml(skill)
    if fmt == "dot":
        return dot_text(skill)
    if fmt == "svg":
        return svg_text(skill)
    raise ValidationError(f"unknown format {fmt!r}; formats: {', '.join(FORMATS)}")
