"""The instruction vocabulary: each command's arguments validated and turned into SI task data.

This is the only place where instruction units (cm, degrees) meet the rest of
instructo: offsets and translations in cm, angles in degrees, all world-frame
(x forward, y left, z up; "right" is -y). Nothing here touches the graph: a
refused call has written nothing.
"""

from __future__ import annotations

import keyword
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from instructo import units
from instructo.errors import ValidationError
from instructo.kg.records import ObjectRecord, SkillKind, SkillRecord

MAX_OFFSET_CM = 30.0
MAX_TRANSLATION_CM = 100.0
MAX_ANGLE_DEG = 180.0
MAX_HISTORY = 10_000
_SKILL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,63}")


@dataclass(frozen=True)
class Instruction:
    """A validated instruction, ready to become a Tasked event."""

    skill: str
    signature: str
    params: Mapping[str, Any] = field(default_factory=dict)  # SI
    objects: tuple[tuple[str, str], ...] = ()  # (role, object name)


class ObjectCatalog:
    """The objects an instruction may name, by name or by color."""

    def __init__(self, objects: Iterable[ObjectRecord]) -> None:
        self.objects = {o.name: o for o in objects}

    def resolve(self, given: Any, what: str = "object") -> ObjectRecord:
        if not isinstance(given, str) or not given.strip():
            raise ValidationError(
                f"{what} must be an object's name or color as a string, got {given!r}; known: {self.describe()}"
            )
        key = given.strip().lower()
        if key in self.objects:
            return self.objects[key]
        by_name = [o for name, o in self.objects.items() if name.lower() == key]
        if by_name:
            return by_name[0]
        by_color = [o for o in self.objects.values() if o.color.lower() == key]
        if len(by_color) == 1:
            return by_color[0]
        if len(by_color) > 1:
            names = ", ".join(sorted(o.name for o in by_color))
            raise ValidationError(f"{len(by_color)} objects are {given}: {names}; name one of them")
        raise ValidationError(f"unknown {what} {given!r}; known: {self.describe()}")

    def describe(self) -> str:
        return (
            ", ".join(name if o.color == name else f"{name} ({o.color})" for name, o in sorted(self.objects.items()))
            or "none"
        )


# --- the paper's commands ------------------------------------------------------------------------


def pickup_brick(catalog: ObjectCatalog, obj: Any, offset: Any = 3) -> Instruction:
    target = catalog.resolve(obj)
    offset_cm = _number(offset, "offset", 0.0, MAX_OFFSET_CM, "cm")
    return Instruction(
        "pickup_brick",
        call_signature("pickup_brick", [obj], {"offset": offset}),
        {"offset": units.cm_to_m(offset_cm)},
        (("target", target.name),),
    )


def drop_brick(orientation: Any = (0, 0, 0), offset: Any = 3) -> Instruction:
    angles = _vector3(orientation, "orientation", MAX_ANGLE_DEG, "degrees")
    offset_cm = _number(offset, "offset", 0.0, MAX_OFFSET_CM, "cm")
    return Instruction(
        "drop_brick",
        call_signature("drop_brick", [], _unless_zero({"orientation": orientation}) | {"offset": offset}),
        {"orientation": list(units.vector_deg_to_rad(angles)), "offset": units.cm_to_m(offset_cm)},
    )


def move_hand(orientation: Any = (0, 0, 0), translation: Any = (0, 0, 0)) -> Instruction:
    angles = _vector3(orientation, "orientation", MAX_ANGLE_DEG, "degrees")
    shift = _vector3(translation, "translation", MAX_TRANSLATION_CM, "cm")
    return Instruction(
        "move_hand",
        call_signature("move_hand", [], _unless_zero({"orientation": orientation, "translation": translation})),
        {
            "orientation": list(units.vector_deg_to_rad(angles)),
            "translation": list(units.vector_cm_to_m(shift)),
        },
    )


def move_by_object(catalog: ObjectCatalog, obj: Any, translation: Any = (0, 0, 0)) -> Instruction:
    reference = catalog.resolve(obj)
    shift = _vector3(translation, "translation", MAX_TRANSLATION_CM, "cm")
    return Instruction(
        "move_by_object",
        call_signature("move_by_object", [obj], {"translation": translation}),
        {"translation": list(units.vector_cm_to_m(shift))},
        (("reference", reference.name),),
    )


def do_skill_from_library(
    catalog: ObjectCatalog, library: Mapping[str, SkillRecord], name: Any, mapping: Any = None
) -> Instruction:
    """Run a saved skill with its roles filled by other objects: ``{old: new}``, by name or color."""
    skill = _custom_skill(library, name)
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, Mapping):
        raise ValidationError(f"the mapping must be a dict {{old: new}}, got {type(mapping).__name__}")
    colors = skill.params.get("role_colors", {})
    fill = {role: role for role in skill.roles}
    for old, new in mapping.items():
        role = _role_for(skill, colors, old)
        fill[role] = catalog.resolve(new, f"object for {old!r}").name
    for role, obj in fill.items():
        if obj == role:
            catalog.resolve(obj, f"object for role {role!r}")
    taken: dict[str, str] = {}
    for role, obj in fill.items():
        if obj in taken:
            raise ValidationError(
                f"{obj} cannot play both {taken[obj]!r} and {role!r} in {skill.name}; map them to different objects"
            )
        taken[obj] = role
    plain = {str(k): str(v) for k, v in mapping.items()}
    return Instruction(
        skill.name,
        call_signature("do_skill_from_library", [name, plain], {}),
        {"mapping": plain},
        tuple(fill.items()),
    )


def show_last_n_tasks(n: Any = 10) -> Instruction:
    count = _count(n, "n")
    return Instruction("show_last_n_tasks", call_signature("show_last_n_tasks", [n], {}), {"n": count})


def save_last_n_tasks(library: Mapping[str, SkillRecord], name: Any, n: Any) -> Instruction:
    if not isinstance(name, str) or not _SKILL_NAME.fullmatch(name) or keyword.iskeyword(name):
        raise ValidationError(
            f"a skill name is a letter then letters, digits or _ (at most 64), like 'AlignBrick'; got {name!r}"
        )
    if name in library:
        raise ValidationError(
            f"the library already has a skill named {name!r} ({library[name].kind.value}); choose another name"
        )
    count = _count(n, "n")
    return Instruction(
        "save_last_n_tasks", call_signature("save_last_n_tasks", [name, n], {}), {"name": name, "n": count}
    )


def control(name: str) -> Instruction:
    """stop() and undo(): instructions to the task controller itself."""
    return Instruction(name, f"{name}()")


# --- helpers -----------------------------------------------------------------------------------


def call_signature(name: str, args: Sequence[Any], kwargs: Mapping[str, Any]) -> str:
    """The call as the user would type it: ``pickup_brick('red', offset=3)``."""
    parts = [_literal(a) for a in args] + [f"{k}={_literal(v)}" for k, v in kwargs.items()]
    return f"{name}({', '.join(parts)})"


def _literal(value: Any) -> str:
    if isinstance(value, tuple):
        value = list(value)
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_literal(k)}: {_literal(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _unless_zero(vectors: Mapping[str, Any]) -> dict[str, Any]:
    """The vector arguments that are not all zero (their default), so signatures read as typed."""
    return {k: v for k, v in vectors.items() if any(x != 0 for x in v)}


def _number(value: Any, name: str, low: float, high: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValidationError(f"{name} must be a number of {unit} from {low:g} to {high:g}, got {value!r}")
    if not low <= value <= high:
        raise ValidationError(f"{name} must be from {low:g} to {high:g} {unit}, got {value!r}")
    return float(value)


def _vector3(value: Any, name: str, limit: float, unit: str) -> tuple[float, float, float]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValidationError(f"{name} must be 3 numbers [x, y, z] in {unit}, got {value!r}")
    x, y, z = (_number(v, f"each {name} value", -limit, limit, unit) for v in value)
    return (x, y, z)


def _count(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_HISTORY:
        raise ValidationError(f"{name} must be a whole number from 1 to {MAX_HISTORY}, got {value!r}")
    return value


def _custom_skill(library: Mapping[str, SkillRecord], name: Any) -> SkillRecord:
    skill = library.get(name) if isinstance(name, str) else None
    saved = sorted(s.name for s in library.values() if s.kind is SkillKind.CUSTOM)
    if skill is None:
        raise ValidationError(f"no saved skill named {name!r}; saved skills: {', '.join(saved) or 'none yet'}")
    if skill.kind is not SkillKind.CUSTOM:
        raise ValidationError(
            f"{name} is a built-in {skill.kind.value} skill: call it directly, e.g. {skill.signature}; "
            f"do_skill_from_library runs saved skills ({', '.join(saved) or 'none yet'})"
        )
    return skill


def _role_for(skill: SkillRecord, colors: Mapping[str, str], old: Any) -> str:
    if isinstance(old, str):
        key = old.strip().lower()
        for role in skill.roles:
            if role.lower() == key:
                return role
        by_color = [role for role in skill.roles if str(colors.get(role, "")).lower() == key]
        if len(by_color) == 1:
            return by_color[0]
    described = ", ".join(
        role if colors.get(role, role) == role else f"{role} ({colors[role]})" for role in skill.roles
    )
    raise ValidationError(f"{skill.name} has no role {old!r}; its roles are {described}")
