"""The shapes the planner reads: facts and actions (skills' symbolic models), and its result.

    state, goal: FactLike ─┐
    actions: ActionLike ───┼─> plan() ─> Plan: Step, Step, ... ─> Step.calls() ─> instruction calls
    objects: names ────────┘

The planner reads only these attributes, so any frozen dataclass of the same shape fits (the skills'
``Fact`` and ``PlanningAction``). ``Fact`` here is the one ``parse_goal`` builds; the planner compares facts
by ``(predicate, args)``, never by type, so a goal of these and a state of the skills' facts mix.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Protocol


class FactLike(Protocol):
    """A ground fact (``on(red, blue)``, ``hand_empty``) or, in an action, one over its parameters."""

    @property
    def predicate(self) -> str: ...

    @property
    def args(self) -> tuple[str, ...]: ...


class ActionLike(Protocol):
    """A skill's symbolic model: what must hold before (``pre``), what becomes true (``add``) and false
    (``delete``), over its ``params`` (or names of objects, as constants); ``calls`` turns a binding of the
    params to objects into the skill's instruction calls."""

    @property
    def name(self) -> str: ...

    @property
    def params(self) -> tuple[str, ...]: ...

    @property
    def pre(self) -> frozenset[FactLike]: ...

    @property
    def add(self) -> frozenset[FactLike]: ...

    @property
    def delete(self) -> frozenset[FactLike]: ...

    @property
    def calls(self) -> Callable[[Mapping[str, str]], list[str]]: ...


@dataclass(frozen=True)
class Fact:
    """A fact as ``parse_goal`` reads it; the same shape as the skills' ``Fact``."""

    predicate: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return show(self)


def show(fact: FactLike) -> str:
    """``on(red, blue)``; ``hand_empty`` for a fact without arguments."""
    return f"{fact.predicate}({', '.join(fact.args)})" if fact.args else fact.predicate


def show_all(facts: Iterable[FactLike]) -> str:
    """The facts as text, sorted, comma-separated."""
    return ", ".join(sorted(show(fact) for fact in facts))


def key(fact: FactLike) -> tuple[str, tuple[str, ...]]:
    """What makes two facts the same, whatever their types."""
    return fact.predicate, tuple(fact.args)


@dataclass(frozen=True)
class Step:
    """One action of a plan: the action's ``name`` and its params bound to objects (in the action's order)."""

    name: str
    bindings: Mapping[str, str]
    action: ActionLike = field(repr=False, compare=False)

    def calls(self) -> list[str]:
        """The skill's instruction calls for this binding."""
        return self.action.calls(dict(self.bindings))

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.bindings[param] for param in self.action.params)})"

    def __hash__(self) -> int:
        return hash((self.name, tuple(sorted(self.bindings.items()))))


@dataclass(frozen=True)
class Plan:
    """Steps in the order to run them, the planner that found them and how long it took [s]."""

    steps: tuple[Step, ...]
    planner: str
    time_s: float

    def __len__(self) -> int:
        return len(self.steps)

    def calls(self) -> list[str]:
        """Every step's instruction calls, in order."""
        return [call for step in self.steps for call in step.calls()]

    def __str__(self) -> str:
        return "; ".join(str(step) for step in self.steps) or "(nothing to do)"
