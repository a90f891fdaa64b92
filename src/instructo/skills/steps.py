"""Steps: what the Custom Skill node (Algorithm 1) walks through, one base skill at a time.

A skill's tree in the graph (Fig. 3) holds ``step`` nodes (a base skill with its
data), ``condition`` nodes (checks such as Holding?) and ``sequence`` nodes that
group them. ``flatten`` turns a tree into the list of ``Step`` that the
controller runs: each condition becomes a post-condition of the step before it
(or a pre-condition of the first step). Data values of the form
``{"param": name}`` are filled from the task's parameters and the skill's own
parameters (style, velocity, ...), so one tree serves every call.

Step data, all SI (m, rad, s), objects named by the role they play:

    Perception  {"object": ROLE}
    Gripper     {"suction": bool, "wait_for_grasp": bool, "timeout": s}
    Cartesian   {"target": TARGET, "speed": m/s, "stop_on_grasp": bool, "travel": TRAVEL}
      TARGET    {"frame": "tip", "translation": [3], "rotation": [3]}                 relative to the tip,
                                                                                     world axes through it
                {"frame": "object", "object": ROLE, "offset": [3], "style": STYLE}    the object's key point
                                                                                     + offset (world axes)
                {"frame": "world", "translation": [3], "orientation": [4]}           absolute
      TRAVEL    "clear" (default: rise over obstacles when the straight path would hit one) or
                "direct" (straight, refused if it would hit); see ``skills.clearance``
      STYLE     "keep" (the tip's orientation), "normal" (suction normal to the object's top face),
                "oblique" (normal tilted by 30 degrees)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NoReturn

from instructo.errors import ValidationError
from instructo.kg.records import SkillNode

CARTESIAN, GRIPPER, PERCEPTION = "Cartesian", "Gripper", "Perception"
BASE_SKILLS = (CARTESIAN, GRIPPER, PERCEPTION)

#: Condition checks a skill tree may use, by the name they carry in the graph.
CONDITIONS = {"holding": "Holding?", "not_holding": "Not holding?"}
TARGET_FRAMES = ("tip", "object", "world")
STYLES = ("keep", "normal", "oblique")
TRAVELS = ("clear", "direct")


@dataclass(frozen=True)
class Step:
    """One base-skill invocation: Task[step] and Data[step] of Algorithm 1."""

    base_skill: str
    name: str
    data: Mapping[str, Any] = field(default_factory=dict)
    preconditions: tuple[str, ...] = ()
    postconditions: tuple[str, ...] = ()

    def roles(self) -> tuple[str, ...]:
        """The object roles this step refers to."""
        target = self.data.get("target", {})
        found = [self.data.get("object"), target.get("object") if isinstance(target, Mapping) else None]
        return tuple(r for r in found if isinstance(r, str))


def flatten(children: Sequence[SkillNode], params: Mapping[str, Any] | None = None) -> list[Step]:
    """The steps of a skill tree, in order, with ``{"param": name}`` values filled from ``params``."""
    params = params or {}
    steps: list[Step] = []
    pending: list[str] = []

    def visit(nodes: Sequence[SkillNode]) -> None:
        for node in nodes:
            if node.kind == "sequence":
                visit(node.children)
            elif node.kind == "condition":
                check = node.data.get("check")
                if check not in CONDITIONS:
                    raise ValidationError(
                        f"condition {node.name!r} checks {check!r}; known checks: {sorted(CONDITIONS)}"
                    )
                if steps:
                    last = steps[-1]
                    steps[-1] = Step(
                        last.base_skill,
                        last.name,
                        last.data,
                        last.preconditions,
                        (*last.postconditions, check),
                    )
                else:
                    pending.append(check)
            elif node.kind == "step":
                data = substitute(node.data, params)
                steps.append(Step(node.base_skill or "", node.name, data, tuple(pending)))
                pending.clear()
            else:
                raise ValidationError(f"skill node {node.name!r} has unknown kind {node.kind!r}")

    visit(children)
    if pending:
        raise ValidationError("a skill made only of conditions has nothing to do; add a step")
    return steps


def substitute(value: Any, params: Mapping[str, Any]) -> Any:
    """``value`` with every ``{"param": name}`` replaced by ``params[name]``
    (``{"param": name, "scale": k}`` gives k times a number)."""
    if isinstance(value, Mapping):
        if "param" in value and set(value) <= {"param", "scale"}:
            name = value["param"]
            if name not in params:
                raise ValidationError(f"the skill needs parameter {name!r}; it was given {sorted(params)}")
            if "scale" in value:
                return value["scale"] * params[name]
            return params[name]
        return {k: substitute(v, params) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [substitute(v, params) for v in value]
    return value


def rename_roles(data: Any, mapping: Mapping[str, str], key: str | None = None) -> Any:
    """Step data with its object roles renamed (roles absent from ``mapping`` stay)."""
    if isinstance(data, Mapping):
        return {k: rename_roles(v, mapping, k) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [rename_roles(v, mapping) for v in data]
    if key == "object" and isinstance(data, str):
        return mapping.get(data, data)
    return data


def bind_tree(
    children: Sequence[SkillNode], params: Mapping[str, Any], roles: Mapping[str, str]
) -> tuple[SkillNode, ...]:
    """A skill tree with its parameters filled in and its roles renamed: how one task ran it."""
    return tuple(
        SkillNode(
            node.kind,
            node.name,
            node.base_skill,
            rename_roles(substitute(node.data, params), roles),
            bind_tree(node.children, params, roles),
        )
        for node in children
    )


def validate_step(step: Step) -> None:
    """Refuse a step the base skills cannot run, saying what is allowed."""
    if step.base_skill not in BASE_SKILLS:
        raise ValidationError(f"step {step.name!r} uses {step.base_skill!r}; base skills are {BASE_SKILLS}")
    for check in (*step.preconditions, *step.postconditions):
        if check not in CONDITIONS:
            raise ValidationError(f"step {step.name!r} checks {check!r}; known checks: {sorted(CONDITIONS)}")
    data = step.data
    if step.base_skill == PERCEPTION:
        _require(isinstance(data.get("object"), str), step, "Perception data needs 'object': a role name")
    elif step.base_skill == GRIPPER:
        _require(isinstance(data.get("suction"), bool), step, "Gripper data needs 'suction': true or false")
        _require(_positive(data.get("timeout", 2.0)), step, "Gripper 'timeout' must be a positive number of s")
    else:
        target = data.get("target")
        if not isinstance(target, Mapping):
            _fail(step, "Cartesian data needs a 'target' mapping")
        frame = target.get("frame")
        _require(frame in TARGET_FRAMES, step, f"target 'frame' must be one of {TARGET_FRAMES}")
        if frame == "object":
            _require(isinstance(target.get("object"), str), step, "an object target needs 'object': a role")
            _require(_vector(target.get("offset", [0, 0, 0]), 3), step, "'offset' must be 3 finite numbers (m)")
            _require(target.get("style", "keep") in STYLES, step, f"'style' must be one of {STYLES}")
        if frame in ("tip", "world"):
            _require(_vector(target.get("translation", [0, 0, 0]), 3), step, "'translation' must be 3 numbers (m)")
        if frame in ("tip", "object"):
            _require(_vector(target.get("rotation", [0, 0, 0]), 3), step, "'rotation' must be 3 numbers (rad)")
        if frame == "world":
            _require(_vector(target.get("orientation", [0, 0, 0, 1]), 4), step, "'orientation' must be 4 numbers")
        _require(_positive(data.get("speed", 0.1)), step, "'speed' must be a positive number of m/s")
        _require(data.get("travel", "clear") in TRAVELS, step, f"'travel' must be one of {TRAVELS}")


def _require(ok: bool, step: Step, message: str) -> None:
    if not ok:
        _fail(step, message)


def _fail(step: Step, message: str) -> NoReturn:
    raise ValidationError(f"step {step.name!r}: {message}; got {dict(step.data)}")


def _vector(value: Any, n: int) -> bool:
    return (
        isinstance(value, list | tuple)
        and len(value) == n
        and all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    )


def _positive(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value > 0
