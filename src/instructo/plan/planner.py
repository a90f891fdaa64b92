"""The shortest plan from a state to a goal over skills' symbolic models, by Fast Downward.

    objects, state, goal, actions
        │ check: known objects, one arity per predicate, actions over their params,
        │        a skill for every goal predicate not yet true, no cycle of ``on`` in the goal
        ▼                                                     (PlanningError, before anything moves)
    unified-planning problem: one user type, a boolean fluent per predicate, an action per skill
        │ Fast Downward (plan/fast_downward.py): A* with LM-cut (fewest actions), or greedy with FF
        ▼
    Plan(steps=(Step(name, {param: object}), ...), planner, time_s)

Every action costs seconds of robot time, so ``optimal=True`` (the default) asks for the fewest
actions; the satisficing search is faster on large problems but takes detours. Problems are built in
unified-planning's global ``Environment``: a private one costs 50 ms to make.
"""

from __future__ import annotations

import graphlib
import itertools
import time
from collections import OrderedDict
from collections.abc import Collection, Iterable, Mapping, Sequence

from unified_planning.environment import Environment, get_environment
from unified_planning.model import Fluent, FNode, InstantaneousAction, Object, Parameter, Problem
from unified_planning.model.types import Type

from instructo.errors import PlanningError
from instructo.plan import fast_downward
from instructo.plan.fast_downward import OPTIMAL_SEARCH, SATISFICING_SEARCH
from instructo.plan.problem import ActionLike, FactLike, Plan, Step, key, show, show_all

#: Binary predicates that cannot hold in a circle (``on(a, b), on(b, a)``): a goal with one is refused.
ACYCLIC: frozenset[str] = frozenset({"on"})

_OPTIMAL, _SATISFICING = "fast-downward-opt", "fast-downward"


def plan(
    objects: Sequence[str],
    state: frozenset[FactLike],
    goal: frozenset[FactLike],
    actions: Sequence[ActionLike],
    *,
    optimal: bool = True,
    timeout: float = 10.0,
    acyclic: Collection[str] = ACYCLIC,
    distinct_params: bool = True,
) -> Plan:
    """The steps that take ``state`` (the facts true now; every other fact is false) to one where every
    ``goal`` fact holds, with ``actions``. ``optimal``: the fewest steps (else any plan, found faster).
    ``timeout`` [s] for the planner. ``acyclic``: binary predicates a goal may not chain into a circle.
    ``distinct_params``: an action's params bind to different objects (a skill's roles are distinct).

    Raises ``PlanningError`` (its ``kind`` and ``facts`` say which) before planning when the input is
    refused, and after it when the goal is unreachable or the planner ran out of time.
    """
    check(objects, state, goal, actions, acyclic=acyclic)
    planner = _OPTIMAL if optimal else _SATISFICING
    goal_keys = {key(fact) for fact in goal}
    if goal_keys <= {key(fact) for fact in state}:
        return Plan(steps=(), planner=planner, time_s=0.0)
    env = get_environment()
    problem = _problem(env, objects, state, goal, actions, distinct_params)
    started = time.perf_counter()
    outcome = fast_downward.solve(problem, OPTIMAL_SEARCH if optimal else SATISFICING_SEARCH, timeout)
    elapsed = time.perf_counter() - started
    open_goal = tuple(sorted(show(fact) for fact in goal if key(fact) not in {key(f) for f in state}))
    if outcome.status == "unsolvable":
        raise PlanningError(
            f"the goal {show_all(goal)} cannot be reached from the state with these skills "
            f"({planner}: unsolvable); not yet true: {', '.join(open_goal)}",
            kind="unreachable",
            facts=open_goal,
        )
    if outcome.plan is None:
        raise PlanningError(
            f"{planner} found no plan for {show_all(goal)} in {timeout:g} s ({outcome.status})",
            kind="timeout",
            facts=open_goal,
        )
    by_name = {action.name: action for action in actions}
    steps = []
    for planned in outcome.plan.actions:
        action = by_name[planned.action.name]
        names = [value.object().name for value in planned.actual_parameters]
        steps.append(Step(name=action.name, bindings=dict(zip(action.params, names, strict=True)), action=action))
    return Plan(steps=tuple(steps), planner=planner, time_s=elapsed)


def check(
    objects: Sequence[str],
    state: frozenset[FactLike],
    goal: frozenset[FactLike],
    actions: Sequence[ActionLike],
    *,
    acyclic: Collection[str] = ACYCLIC,
) -> None:
    """Refuse, with a ``PlanningError`` naming the facts, what ``plan`` cannot or should not plan for."""
    known = set(objects)
    _check_actions(actions, known)
    for where, facts in (("goal", goal), ("state", state)):
        for fact in sorted(facts, key=show):
            unknown = [arg for arg in fact.args if arg not in known]
            if unknown:
                raise PlanningError(
                    f"unknown object {unknown[0]!r} in {show(fact)} ({where}); known: {', '.join(sorted(known))}",
                    kind="unknown_object",
                    facts=(show(fact),),
                )
    _arities(state, goal, actions)
    state_keys = {key(fact) for fact in state}
    made = {fact.predicate for action in actions for fact in action.add}
    for fact in sorted(goal, key=show):
        if fact.predicate not in made and key(fact) not in state_keys:
            raise PlanningError(
                f"no skill makes {show(fact)} true; skills give: {', '.join(sorted(made)) or 'nothing'}",
                kind="no_skill",
                facts=(show(fact),),
            )
    for predicate in sorted(acyclic):
        cycle = _cycle([fact for fact in goal if fact.predicate == predicate and len(fact.args) == 2])
        if cycle:
            shown = tuple(show(fact) for fact in cycle)
            raise PlanningError(
                f"the goal contradicts itself: {', '.join(shown)} form a circle of {predicate}",
                kind="contradictory",
                facts=shown,
            )


def _check_actions(actions: Sequence[ActionLike], known: set[str]) -> None:
    names: set[str] = set()
    for action in actions:
        if action.name in names:
            raise PlanningError(f"two skills are named {action.name!r}", kind="bad_action")
        names.add(action.name)
        if len(set(action.params)) != len(action.params):
            raise PlanningError(f"skill {action.name} names a param twice: {action.params}", kind="bad_action")
        for fact in sorted(action.pre | action.add | action.delete, key=show):
            stray = [arg for arg in fact.args if arg not in action.params and arg not in known]
            if stray:
                raise PlanningError(
                    f"skill {action.name}'s {show(fact)} names {stray[0]!r}, neither one of its params "
                    f"({', '.join(action.params) or 'none'}) nor an object",
                    kind="bad_action",
                    facts=(show(fact),),
                )


def _arities(state: Iterable[FactLike], goal: Iterable[FactLike], actions: Sequence[ActionLike]) -> dict[str, int]:
    """Predicate -> its number of arguments; refused when one is used with two."""
    arity: dict[str, tuple[int, str]] = {}
    facts = [*state, *goal, *(f for a in actions for f in (*a.pre, *a.add, *a.delete))]
    for fact in facts:
        seen = arity.setdefault(fact.predicate, (len(fact.args), show(fact)))
        if seen[0] != len(fact.args):
            raise PlanningError(
                f"{fact.predicate} takes {seen[0]} argument(s) in {seen[1]} but {len(fact.args)} in {show(fact)}",
                kind="bad_arity",
                facts=(seen[1], show(fact)),
            )
    return {predicate: count for predicate, (count, _) in arity.items()}


def _cycle(edges: Sequence[FactLike]) -> list[FactLike]:
    """The facts along one circle of the binary ``edges`` (``p(a, b)``: a before b), or none."""
    before: dict[str, set[str]] = {}
    by_pair = {}
    for fact in edges:
        upper, lower = fact.args
        before.setdefault(lower, set()).add(upper)
        by_pair[upper, lower] = fact
    try:
        graphlib.TopologicalSorter(before).prepare()
    except graphlib.CycleError as exc:
        nodes: list[str] = exc.args[1]
        return [by_pair[pair] for pair in itertools.pairwise(nodes)]
    return []


def _problem(
    env: Environment,
    objects: Sequence[str],
    state: frozenset[FactLike],
    goal: frozenset[FactLike],
    actions: Sequence[ActionLike],
    distinct_params: bool,
) -> Problem:
    thing = env.type_manager.UserType("thing")
    arity = _arities(state, goal, actions)
    fluents = {
        predicate: Fluent(
            predicate,
            env.type_manager.BoolType(),
            [Parameter(f"a{i}", thing, env) for i in range(count)],
            env,
        )
        for predicate, count in sorted(arity.items())
    }
    problem = Problem("goal", env)
    for fluent in fluents.values():
        problem.add_fluent(fluent, default_initial_value=False)
    by_name = {name: Object(name, thing, env) for name in objects}
    problem.add_objects(list(by_name.values()))
    for action in actions:
        problem.add_action(_action(env, thing, action, fluents, by_name, distinct_params))
    for fact in state:
        problem.set_initial_value(_ground(fluents, by_name, fact), True)
    for fact in goal:
        problem.add_goal(_ground(fluents, by_name, fact))
    return problem


def _ground(fluents: Mapping[str, Fluent], objects: Mapping[str, Object], fact: FactLike) -> FNode:
    return fluents[fact.predicate](*(objects[arg] for arg in fact.args))


def _action(
    env: Environment,
    thing: Type,
    action: ActionLike,
    fluents: Mapping[str, Fluent],
    objects: Mapping[str, Object],
    distinct_params: bool,
) -> InstantaneousAction:
    made = InstantaneousAction(action.name, OrderedDict((param, thing) for param in action.params), env)
    params = {param: made.parameter(param) for param in action.params}

    def expression(fact: FactLike) -> FNode:
        return fluents[fact.predicate](*(params[arg] if arg in params else objects[arg] for arg in fact.args))

    if distinct_params:
        manager = env.expression_manager
        for i, first in enumerate(action.params):
            for second in action.params[i + 1 :]:
                made.add_precondition(manager.Not(manager.Equals(params[first], params[second])))
    for fact in sorted(action.pre, key=show):
        made.add_precondition(expression(fact))
    added = {key(fact) for fact in action.add}
    for fact in sorted(action.delete, key=show):
        if key(fact) not in added:  # PDDL: what an action adds holds after it, even when it also deletes it
            made.add_effect(expression(fact), False)
    for fact in sorted(action.add, key=show):
        made.add_effect(expression(fact), True)
    return made
