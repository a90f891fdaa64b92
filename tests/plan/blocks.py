"""Blocks world as skills' models, for the planner's tests: four actions over hand_empty, holding(x),
clear(x), on(x, y) and on_table(x), shaped like the skills' ``PlanningAction``."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from instructo.plan import Fact


@dataclass(frozen=True)
class Action:
    name: str
    params: tuple[str, ...]
    pre: frozenset[Fact]
    add: frozenset[Fact]
    delete: frozenset[Fact]
    calls: Callable[[Mapping[str, str]], list[str]] = field(compare=False)


def f(text: str) -> Fact:
    """``f("on(x, y)")``, ``f("hand_empty")``."""
    predicate, _, rest = text.partition("(")
    return Fact(predicate, tuple(arg.strip() for arg in rest.rstrip(")").split(",")) if rest else ())


def facts(*texts: str) -> frozenset[Fact]:
    return frozenset(f(text) for text in texts)


def action(name: str, params: str, pre: str, add: str, delete: str) -> Action:
    def calls(bindings: Mapping[str, str]) -> list[str]:
        return [f"{name}({', '.join(bindings[p] for p in params.split())})"]

    split = lambda text: facts(*(part for part in text.split("; ") if part))  # noqa: E731
    return Action(name, tuple(params.split()), split(pre), split(add), split(delete), calls)


PICK, UNSTACK = "clear(x); on_table(x); hand_empty", "clear(x); on(x, y); hand_empty"
ACTIONS = (
    action("pick_from_table", "x", PICK, "holding(x)", PICK),
    action("unstack", "x y", UNSTACK, "holding(x); clear(y)", UNSTACK),
    action("stack", "x y", "holding(x); clear(y)", "on(x, y); clear(x); hand_empty", "holding(x); clear(y)"),
    action("put_on_table", "x", "holding(x)", "on_table(x); clear(x); hand_empty", "holding(x)"),
)


def on_table(*objects: str) -> frozenset[Fact]:
    """Every object on the table, clear, the hand empty."""
    return facts("hand_empty", *(f"on_table({o})" for o in objects), *(f"clear({o})" for o in objects))


def tower(*objects: str) -> frozenset[Fact]:
    """``tower("a", "b", "c")``: a on b on c (top first)."""
    return facts(*(f"on({upper}, {lower})" for upper, lower in itertools.pairwise(objects)))
