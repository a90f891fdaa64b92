"""The chooser: an exactly-one-of (xor) condition over one flag per base skill, then the skill.

py_trees' ``idioms.either_or`` computes its xor as parity, so three raised flags
pass it; this one counts. With no flag raised it fails quietly (nothing to run,
so the Fallback moves on to the Custom Skill subtree); with two or more it
refuses loudly: it names the raised flags, lowers them and fails the task.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

import py_trees
from py_trees.common import Status

from instructo.skills.execution import SkillSlot

log = logging.getLogger(__name__)


class ExactlyOneFlag(py_trees.behaviour.Behaviour):
    """SUCCESS when exactly one chooser flag is raised."""

    def __init__(self, slots: Sequence[SkillSlot], on_refuse: Callable[[str], None]) -> None:
        super().__init__("Exactly one skill?")
        self.slots = slots
        self.on_refuse = on_refuse

    def update(self) -> Status:
        raised = [slot.base_skill for slot in self.slots if slot.enabled]
        if len(raised) == 1:
            self.feedback_message = raised[0]
            return Status.SUCCESS
        if not raised:
            self.feedback_message = "no skill enabled"
            return Status.FAILURE
        message = f"chooser refused: flags {', '.join(raised)} are all raised; exactly one may be"
        log.error(message)
        self.feedback_message = message
        self.on_refuse(message)
        for slot in self.slots:
            slot.clear()
        return Status.FAILURE


class FlagRaised(py_trees.behaviour.Behaviour):
    def __init__(self, slot: SkillSlot) -> None:
        super().__init__(f"{slot.base_skill} enabled?")
        self.slot = slot

    def update(self) -> Status:
        return Status.SUCCESS if self.slot.enabled else Status.FAILURE


class StepDone(py_trees.decorators.Decorator):
    """Passes its base skill's status through; when it ends, records the step and lowers the flag."""

    def __init__(self, slot: SkillSlot, child: py_trees.behaviour.Behaviour) -> None:
        super().__init__(name=f"{slot.base_skill} step", child=child)
        self.slot = slot

    def update(self) -> Status:
        status = self.decorated.status
        if status in (Status.SUCCESS, Status.FAILURE) and self.slot.enabled:
            self.slot.finish(succeeded=status == Status.SUCCESS)
        return status


def chooser(
    slots: Sequence[SkillSlot],
    skill_trees: Sequence[py_trees.behaviour.Behaviour],
    on_refuse: Callable[[str], None],
) -> py_trees.behaviour.Behaviour:
    """Sequence(xor condition, Selector(flag? -> skill, for each base skill))."""
    guarded = [
        py_trees.composites.Sequence(
            f"{slot.base_skill} chosen", memory=False, children=[FlagRaised(slot), StepDone(slot, tree)]
        )
        for slot, tree in zip(slots, skill_trees, strict=True)
    ]
    return py_trees.composites.Sequence(
        "Chooser",
        memory=False,
        children=[
            ExactlyOneFlag(slots, on_refuse),
            py_trees.composites.Selector("Base skills", memory=False, children=guarded),
        ],
    )
