"""``achieve(goal)``: make the world look like the goal, with a plan over the built-in and saved skills.

    goal text ──parse_goal──► facts ──► plan (Fast Downward, the fewest steps) ──► each step's calls,
      ▲                                                                    run task by task
      └── the facts the graph has now ◄── after each step: is the world what the plan expected? ──┘
                                             no (a task failed, an object moved): plan again, say why

The actions are the four blocks-world ones the built-in commands make (``skills.models``; putting
a brick down on the table is left out: no instruction says where on the table) and every saved
skill whose model was learned when it was taught. A refusal (an unreadable or contradictory goal,
an unknown object, a fact no skill makes true) is a ValidationError before anything moves, and
writes nothing. The achieve is recorded in the graph as a meta task linked to the tasks it made
(``PLANNED``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING

from instructo.api.results import TaskResult
from instructo.api.spec import Asked
from instructo.api.text import parse
from instructo.errors import PlanningError, ValidationError
from instructo.kg.records import ObjectRecord, SkillKind, TaskStatus
from instructo.plan import FactLike, Plan, parse_goal, plan
from instructo.skills.facts import Fact, facts_of
from instructo.skills.models import PlanningAction, SkillModel, built_in_actions

if TYPE_CHECKING:
    from instructo.api.local import LocalBackend

log = logging.getLogger("instructo")

MAX_REPLANS = 3  # plans after the first, when the world is not what a plan expected
TASK_WAIT_S = 300.0  # s: one task's longest wait
PAUSED_POLL_S = 0.1  # s: how often a paused task is looked at again
SETTLE_S = 0.6  # s between readings of the facts: longer than the controller's flush of observations (0.5 s)
SETTLE_WITHIN_S = 4.0  # s: the longest wait for the world (and the graph's record of it) to settle
BUILT_IN = ("pick_from_table", "unstack", "stack")


def achieve(backend: LocalBackend, asked: Asked) -> TaskResult:
    """Plan from the graph's facts to the goal and run it, planning again when the world differs."""
    objects = [o for o in backend.catalog.objects.values() if not o.fixed]
    names = [o.name for o in objects]
    try:
        goal = _own(parse_goal(asked.instruction.params["goal"], names))
    except PlanningError as exc:
        raise ValidationError(f"achieve({asked.instruction.params['goal']!r}) was refused: {exc}") from exc
    actions = _actions(backend, objects)
    notes: list[str] = []
    made: list[int] = []
    status, reason = TaskStatus.FAILED, ""
    try:
        for attempt in range(MAX_REPLANS + 1):
            state = _facts(backend, objects)
            if goal <= state:
                status, reason = TaskStatus.SUCCEEDED, _done(goal, notes, made)
                break
            found = plan(names, state, goal, actions)
            shown = f"plan {attempt + 1}: {found} ({len(found)} steps, {found.time_s * 1000:.0f} ms)"
            print(f"... {shown}" if attempt else shown)
            notes.append(shown)
            why = _run(backend, asked, found, state, objects, made)
            if why is None:
                continue  # the plan ran as expected: the goal holds now (checked above)
            notes.append(f"planning again: {why}")
            print(f"... {why}: planning again from the world as it is")
        else:
            reason = f"the goal {_show(goal)} still does not hold after {MAX_REPLANS + 1} plans; " + "; ".join(notes)
    except PlanningError as exc:
        if not made:  # refused before anything moved: like any refused instruction, nothing is written
            raise ValidationError(f"achieve({asked.instruction.params['goal']!r}) was refused: {exc}") from exc
        reason = f"{exc} (after {'; '.join(notes)})"
    record = backend.insert(asked.instruction, asked, status, reason)
    if made:
        backend.store.link_planned(record.element_id, made)
    return backend.result(record)


def _run(
    backend: LocalBackend,
    asked: Asked,
    found: Plan,
    state: frozenset[Fact],
    objects: list[ObjectRecord],
    made: list[int],
) -> str | None:
    """Run ``found`` step by step; why the world is not what it expected, or None when it is."""
    expected = state
    for step in found.steps:
        action = step.action
        model = SkillModel(step.name, tuple(action.params), _own(action.pre), _own(action.add), _own(action.delete))
        expected = model.bind(step.bindings).apply(expected)
        for text in step.calls():
            (call,) = parse(text, backend.commands)
            spec = call.command
            queued = backend.submit(spec, spec.complete(call.bound()), None, asked.caller)
            assert isinstance(queued, TaskResult)
            made.append(queued.element_id)
            ended = _ended(backend, queued.seq)
            if not ended.ok:
                _settled(backend, objects)  # what fell comes to rest, and the graph has it, before replanning
                return f"step {step} failed at {text}: {ended.reason or ended.status.value}"
        wanted = model.bind(step.bindings).add
        now = _settled(backend, objects, wanted)
        missing = sorted(str(f) for f in wanted if f not in now)
        if missing:
            return f"after {step} the world is not what the plan expected: {', '.join(missing)} does not hold"
    return None


def _ended(backend: LocalBackend, seq: int) -> TaskResult:
    """Task ``seq`` once it has ended: through pauses (a breakpoint, pause(), step()), which the user
    ends with resume() or stop(); as it is after ``TASK_WAIT_S``."""
    deadline = time.monotonic() + TASK_WAIT_S
    ended = backend.task(seq, TASK_WAIT_S)
    while ended.status is TaskStatus.PAUSED and time.monotonic() < deadline:
        time.sleep(PAUSED_POLL_S)
        ended = backend.task(seq, max(0.0, deadline - time.monotonic()))
    return ended


def _actions(backend: LocalBackend, objects: list[ObjectRecord]) -> list[PlanningAction]:
    """The built-in blocks-world actions, and each saved skill whose teaching gave it a model."""
    actions = [a for a in built_in_actions(objects) if a.name in BUILT_IN]
    for skill in backend.library.values():
        if skill.kind is not SkillKind.CUSTOM or not skill.model:
            continue
        model = SkillModel.from_dict(skill.model)
        if not model.add:
            continue
        actions.append(
            PlanningAction(
                skill.name, model.params, model.pre, model.add, model.delete, _saved_skill_calls(skill.name)
            )
        )
    return actions


def _saved_skill_calls(name: str) -> Callable[[Mapping[str, str]], list[str]]:
    def calls(mapping: Mapping[str, str]) -> list[str]:
        substituted = {role: obj for role, obj in mapping.items() if role != obj}
        return [f"do_skill_from_library({name!r}, {substituted!r})"]

    return calls


def _settled(
    backend: LocalBackend, objects: list[ObjectRecord], wanted: frozenset[Fact] = frozenset()
) -> frozenset[Fact]:
    """The facts once ``wanted`` holds, or once three readings ``SETTLE_S`` apart agree (within
    ``SETTLE_WITHIN_S``): the graph records the world a moment after it moves, and a dropped brick rolls."""
    deadline = time.monotonic() + SETTLE_WITHIN_S
    previous, agreed = _facts(backend, objects), 0
    while not (wanted and wanted <= previous) and agreed < 2 and time.monotonic() < deadline:
        time.sleep(SETTLE_S)
        now = _facts(backend, objects)
        agreed = agreed + 1 if now == previous and not wanted else 0
        previous = now
    return previous


def _facts(backend: LocalBackend, objects: list[ObjectRecord]) -> frozenset[Fact]:
    fixtures = [o for o in backend.catalog.objects.values() if o.fixed]
    return facts_of([*objects, *fixtures], backend.store.observations.latest(), backend.agent)


def _own(facts: Iterable[FactLike]) -> frozenset[Fact]:
    """The planner's facts (any with a predicate and args) as the world model's."""
    return frozenset(Fact(f.predicate, tuple(f.args)) for f in facts)


def _show(facts: frozenset[Fact]) -> str:
    return ", ".join(sorted(str(f) for f in facts))


def _done(goal: frozenset[Fact], notes: list[str], made: list[int]) -> str:
    if not made:
        return f"the goal {_show(goal)} holds already: nothing to do"
    return f"achieved {_show(goal)} in {len(made)} tasks; " + "; ".join(notes)

