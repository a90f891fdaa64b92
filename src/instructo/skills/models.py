"""Skills that know their conditions: symbolic models over role names, built in and learned.

    SkillModel(skill, params, pre, add, delete)   facts over params (role names); bind() grounds them
    PlanningAction(name, params, pre, add, delete, calls)   a planner's action and the instructions it becomes

The built-in composites act one instruction at a time (``pickup_brick``, ``move_by_object`` then
``drop_brick``), so the planner gets the four blocks-world actions made of them (``built_in_actions``).
Picking up is two actions, as in blocks-world, not one with a "below" parameter: ``pick_from_table(x)``
needs ``on_table(x)`` and ``unstack(x, y)`` needs ``on(x, y)`` (and gives ``clear(y)``); both become
the same ``pickup_brick(x, offset=3)``. ``stack(x, y)`` puts the held x on y, ``put_on_table(x)`` on
the table beside another object.

A skill saved with ``save_last_n_tasks`` gets its model learned from its teaching (``learn_model``):
the facts about its roles and the hand before the first task and after the last one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from instructo.errors import ValidationError
from instructo.kg.records import ObjectRecord, ObservationRecord, SkillRecord
from instructo.kg.store import GraphStore
from instructo.kg.teaching import observed_at, teaching_window
from instructo.skills.facts import DEFAULT_TOLERANCES, HAND_EMPTY, Fact, FactTolerances, facts_of

__all__ = [
    "APPROACH_CM",
    "BESIDE_CM",
    "PlanningAction",
    "SkillModel",
    "built_in_actions",
    "learn_model",
    "taught_facts",
]

APPROACH_CM = 3  # cm: the offset pickup_brick and drop_brick approach and lower by
BESIDE_CM = 10  # cm: put_on_table sets the brick down this far to the right (-y) of its "beside" object


def _facts(*texts: str) -> frozenset[Fact]:
    return frozenset(Fact.parse(t) for t in texts)


def _shown(facts: Iterable[Fact]) -> str:
    return ", ".join(str(f) for f in sorted(facts))


@dataclass(frozen=True)
class SkillModel:
    """What a skill needs (``pre``) and what it makes true (``add``) and false (``delete``), as facts
    over its ``params`` (role names)."""

    skill: str
    params: tuple[str, ...]
    pre: frozenset[Fact]
    add: frozenset[Fact]
    delete: frozenset[Fact]

    def bind(self, mapping: Mapping[str, str]) -> SkillModel:
        """The model with its roles replaced by the objects (or places) ``mapping`` gives them."""
        return SkillModel(
            self.skill,
            tuple(mapping.get(p, p) for p in self.params),
            frozenset(f.bind(mapping) for f in self.pre),
            frozenset(f.bind(mapping) for f in self.add),
            frozenset(f.bind(mapping) for f in self.delete),
        )

    def applicable(self, facts: frozenset[Fact]) -> bool:
        return self.pre <= facts

    def apply(self, facts: frozenset[Fact]) -> frozenset[Fact]:
        """The facts after the skill: ``(facts - delete) | add``."""
        return (facts - self.delete) | self.add

    def describe(self) -> str:
        """For people: "needs clear(a), hand_empty; gives on(a, b); takes away on_table(a)"."""
        parts = [f"needs {_shown(self.pre)}" if self.pre else "needs nothing"]
        if self.add:
            parts.append(f"gives {_shown(self.add)}")
        if self.delete:
            parts.append(f"takes away {_shown(self.delete)}")
        return "; ".join(parts)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-able data (what the Skill node's ``model_json`` holds)."""
        return {
            "skill": self.skill,
            "params": list(self.params),
            "pre": [str(f) for f in sorted(self.pre)],
            "add": [str(f) for f in sorted(self.add)],
            "delete": [str(f) for f in sorted(self.delete)],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SkillModel:
        try:
            return cls(
                str(data["skill"]),
                tuple(str(p) for p in data["params"]),
                frozenset(Fact.parse(t) for t in data["pre"]),
                frozenset(Fact.parse(t) for t in data["add"]),
                frozenset(Fact.parse(t) for t in data["delete"]),
            )
        except (KeyError, TypeError) as exc:
            raise ValidationError(f"a skill model needs skill, params, pre, add and delete; got {data!r}") from exc


@dataclass(frozen=True)
class PlanningAction:
    """A planner's action: its model over ``params``, and ``calls``, which turns a mapping of the params
    to objects into the instructions (text, as ``Session.execute`` reads it) the action becomes."""

    name: str
    params: tuple[str, ...]
    pre: frozenset[Fact]
    add: frozenset[Fact]
    delete: frozenset[Fact]
    calls: Callable[[Mapping[str, str]], list[str]]

    @property
    def model(self) -> SkillModel:
        return SkillModel(self.name, self.params, self.pre, self.add, self.delete)


def built_in_actions(objects: Sequence[ObjectRecord]) -> list[PlanningAction]:
    """pick_from_table(x), unstack(x, y), stack(x, y), put_on_table(x) for the scene's ``objects``
    (their heights set how high stack lowers a brick). ``put_on_table``'s calls need a "beside" key in
    their mapping too: an object on the table it is set down next to (``BESIDE_CM`` to its right)."""
    heights = {o.name: o.size[2] for o in objects}

    def height_cm(name: str) -> float:
        if name not in heights:
            raise ValidationError(f"no object {name!r} in the scene; it has {', '.join(sorted(heights)) or 'none'}")
        return round(heights[name] * 100.0, 3)

    def pick(m: Mapping[str, str]) -> list[str]:
        return [f"pickup_brick({m['x']!r}, offset={APPROACH_CM})"]

    def stack(m: Mapping[str, str]) -> list[str]:
        z = _number(height_cm(m["x"]) + APPROACH_CM)
        return [f"move_by_object({m['y']!r}, translation=[0, 0, {z}])", f"drop_brick(offset={APPROACH_CM})"]

    def put_down(m: Mapping[str, str]) -> list[str]:
        if "beside" not in m:
            raise ValidationError("put_on_table needs 'beside' in its mapping: an object on the table to set x down by")
        z = _number(height_cm(m["x"]) - height_cm(m["beside"]) + APPROACH_CM)
        return [
            f"move_by_object({m['beside']!r}, translation=[0, -{BESIDE_CM}, {z}])",
            f"drop_brick(offset={APPROACH_CM})",
        ]

    return [
        PlanningAction(
            "pick_from_table",
            ("x",),
            _facts("clear(x)", "hand_empty", "on_table(x)"),
            _facts("holding(x)"),
            _facts("clear(x)", "hand_empty", "on_table(x)"),
            pick,
        ),
        PlanningAction(
            "unstack",
            ("x", "y"),
            _facts("clear(x)", "hand_empty", "on(x, y)"),
            _facts("holding(x)", "clear(y)"),
            _facts("clear(x)", "hand_empty", "on(x, y)"),
            pick,
        ),
        PlanningAction(
            "stack",
            ("x", "y"),
            _facts("holding(x)", "clear(y)"),
            _facts("on(x, y)", "clear(x)", "hand_empty"),
            _facts("holding(x)", "clear(y)"),
            stack,
        ),
        PlanningAction(
            "put_on_table",
            ("x",),
            _facts("holding(x)"),
            _facts("on_table(x)", "clear(x)", "hand_empty"),
            _facts("holding(x)"),
            put_down,
        ),
    ]


def learn_model(skill: SkillRecord, before: frozenset[Fact], after: frozenset[Fact]) -> SkillModel:
    """The model of a skill saved from tasks: of the facts about its roles and the hand (every argument a
    role), ``pre`` is what held before its first task, ``add`` = after - before, ``delete`` = before - after.

    Its roles are the names of the objects (and places) it was taught on, so the facts are already over
    role names; ``bind`` applies them to others."""
    roles = set(skill.roles)

    def about_roles(facts: frozenset[Fact]) -> frozenset[Fact]:
        return frozenset(f for f in facts if f == HAND_EMPTY or (f.args and set(f.args) <= roles))

    was, now = about_roles(before), about_roles(after)
    return SkillModel(skill.name, skill.roles, was, now - was, was - now)


def taught_facts(
    store: GraphStore, skill: SkillRecord, agent: str, tolerances: FactTolerances = DEFAULT_TOLERANCES
) -> tuple[frozenset[Fact], frozenset[Fact]]:
    """The world's facts just before ``skill``'s teaching and just after it (``kg.teaching``'s window),
    from the graph's observations of the agent and of every object then."""
    before_at, after_at = teaching_window(store, skill)
    objects = store.objects()
    facts = []
    for at, when in ((before_at, "before"), (after_at, "after")):
        seen: dict[str, ObservationRecord] = {}
        for entity in [agent, *(o.name for o in objects)]:
            try:
                seen[entity] = observed_at(store, entity, at, when)
            except ValidationError:  # never observed then: no facts about it
                continue
        facts.append(facts_of(objects, seen, agent, tolerances))
    return facts[0], facts[1]


def _number(value: float) -> str:
    """3.0 -> "3", 13.5 -> "13.5"."""
    return f"{value:g}"
