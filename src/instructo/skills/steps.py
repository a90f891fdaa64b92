"""Steps: what the Custom Skill node (Algorithm 1) walks through, one base skill at a time.

A skill's tree in the graph (Fig. 3) holds ``step`` nodes (a base skill with its
data), ``condition`` nodes (checks such as Holding?) and ``sequence`` nodes that
group them. ``flatten`` turns a tree into the list of ``Step`` that the
controller runs: each condition becomes a post-condition of the step before it
(or a pre-condition of the first step). Data values of the form
``{"param": name}`` are filled from the task's parameters and the skill's own
parameters (style, velocity, ...), so one tree serves every call.

Step data, all SI (m, rad, s), objects named by the role they play:

    Perception  {"object": ROLE, "report": bool}                                   report: what it saw is
                                                                                     the task's value
    Gripper     {"suction": bool, "wait_for_grasp": bool, "timeout": s}
    Cartesian   {"target": TARGET, "speed": m/s, "stop_on_grasp": bool, "travel": TRAVEL}
      TARGET    {"frame": "tip", "translation": [3], "rotation": [3]}                 relative to the tip,
                                                                                     world axes through it
                {"frame": "object", "object": ROLE, "offset": [3], "style": STYLE}    the object's key point
                                                                                     + offset (world axes)
                {"frame": "world", "translation": [3], "orientation": [4]}           absolute
                {"frame": "clear", "object": ROLE, "offset": [3], "clearance": m}    straight up to
                                                                                     clearance above that
                                                                                     object target (if lower)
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

#: Condition checks a skill tree may use, by the name they carry in the graph. A condition node's data
#: is ``{"check": CHECK}`` or ``{"check": CHECK, "object": ROLE}``: bound to the object playing ROLE
#: (Holding? the task's target, not any object).
CONDITIONS = {"holding": "Holding?", "not_holding": "Not holding?"}
TARGET_FRAMES = ("tip", "object", "world", "clear")
STYLES = ("keep", "normal", "oblique")
TRAVELS = ("clear", "direct")


@dataclass(frozen=True)
class Condition:
    """A check on the robot (``holding``, ``not_holding``), about the object playing ``role``, or any
    object when ``role`` is None."""

    check: str
    role: str | None = None

    def __str__(self) -> str:
        name = CONDITIONS.get(self.check, self.check)
        return name if self.role is None else f"{name} ({self.role})"


@dataclass(frozen=True)
class Step:
    """One base-skill invocation: Task[step] and Data[step] of Algorithm 1."""

    base_skill: str
    name: str
    data: Mapping[str, Any] = field(default_factory=dict)
    preconditions: tuple[Condition, ...] = ()
    postconditions: tuple[Condition, ...] = ()

    def roles(self) -> tuple[str, ...]:
        """The object roles this step refers to (its data's and its conditions')."""
        target = self.data.get("target", {})
        found = [self.data.get("object"), target.get("object") if isinstance(target, Mapping) else None]
        found += [c.role for c in (*self.preconditions, *self.postconditions)]
        return tuple(dict.fromkeys(r for r in found if isinstance(r, str)))


def flatten(children: Sequence[SkillNode], params: Mapping[str, Any] | None = None) -> list[Step]:
    """The steps of a skill tree, in order, with ``{"param": name}`` values filled from ``params``."""
    params = params or {}
    steps: list[Step] = []
    pending: list[Condition] = []

    def visit(nodes: Sequence[SkillNode]) -> None:
        for node in nodes:
            if node.kind == "sequence":
                visit(node.children)
            elif node.kind == "condition":
                check, role = node.data.get("check"), substitute(node.data.get("object"), params)
                if check not in CONDITIONS:
                    raise ValidationError(
                        f"condition {node.name!r} checks {check!r}; known checks: {sorted(CONDITIONS)}"
                    )
                if role is not None and not isinstance(role, str):
                    raise ValidationError(f"condition {node.name!r} is about {role!r}; give a role name or none")
                condition = Condition(check, role)
                if steps:
                    last = steps[-1]
                    steps[-1] = Step(
                        last.base_skill,
                        last.name,
                        last.data,
                        last.preconditions,
                        (*last.postconditions, condition),
                    )
                else:
                    pending.append(condition)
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


def step_names(children: Sequence[SkillNode]) -> list[str]:
    """The names of a skill tree's steps, in the order Algorithm 1 runs them (step 1 first); what
    ``flatten`` would give, without the call's parameters (a breakpoint's step is one of these)."""
    names: list[str] = []
    for node in children:
        if node.kind == "step":
            names.append(node.name)
        elif node.kind == "sequence":
            names.extend(step_names(node.children))
    return names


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
    """A skill tree with its parameters filled in and its roles renamed: how one task ran it.

    The skill-wide ``velocity`` a Cartesian step ran with (its skill's, or the call's) is written
    into the step as its ``speed``, so the bound tree moves as the task did wherever it runs."""
    return tuple(
        SkillNode(
            node.kind,
            node.name,
            node.base_skill,
            rename_roles(_with_speed(node, substitute(node.data, params), params), roles),
            bind_tree(node.children, params, roles),
        )
        for node in children
    )


def _with_speed(node: SkillNode, data: Mapping[str, Any], params: Mapping[str, Any]) -> Mapping[str, Any]:
    if node.kind == "step" and node.base_skill == CARTESIAN and "speed" not in data and "velocity" in params:
        return {**data, "speed": params["velocity"]}
    return data


def validate_step(step: Step) -> None:
    """Refuse a step the base skills cannot run, saying what is allowed."""
    if step.base_skill not in BASE_SKILLS:
        raise ValidationError(f"step {step.name!r} uses {step.base_skill!r}; base skills are {BASE_SKILLS}")
    for condition in (*step.preconditions, *step.postconditions):
        if condition.check not in CONDITIONS:
            raise ValidationError(
                f"step {step.name!r} checks {condition.check!r}; known checks: {sorted(CONDITIONS)}"
            )
    data = step.data
    if step.base_skill == PERCEPTION:
        _require(isinstance(data.get("object"), str), step, "Perception data needs 'object': a role name")
        _require(isinstance(data.get("report", False), bool), step, "Perception 'report' must be true or false")
    elif step.base_skill == GRIPPER:
        _require(isinstance(data.get("suction"), bool), step, "Gripper data needs 'suction': true or false")
        _require(_positive(data.get("timeout", 2.0)), step, "Gripper 'timeout' must be a positive number of s")
    else:
        target = data.get("target")
        if not isinstance(target, Mapping):
            _fail(step, "Cartesian data needs a 'target' mapping")
        frame = target.get("frame")
        _require(frame in TARGET_FRAMES, step, f"target 'frame' must be one of {TARGET_FRAMES}")
        if frame in ("object", "clear"):
            _require(isinstance(target.get("object"), str), step, "an object target needs 'object': a role")
            _require(_vector(target.get("offset", [0, 0, 0]), 3), step, "'offset' must be 3 finite numbers (m)")
            _require(target.get("style", "keep") in STYLES, step, f"'style' must be one of {STYLES}")
        if frame == "clear":
            _require(_vector([target.get("clearance", 0.0)], 1), step, "'clearance' must be a number (m)")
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
