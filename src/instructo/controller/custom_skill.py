"""The Custom Skill node (Algorithm 1) and its guard n > 0.

Each tick it lowers every chooser flag, then sets up the next step's base skill
(raising its flag), so that on the next control cycle the chooser runs it.
"""

from __future__ import annotations

from collections.abc import Mapping

import py_trees
from py_trees.common import Status

from instructo.skills.execution import Execution, SkillSlot
from instructo.skills.steps import BASE_SKILLS


class CurrentExecution:
    """The task the main tree is running (or None), shared by the tree and these nodes."""

    def __init__(self) -> None:
        self.execution: Execution | None = None


class StepsRemaining(py_trees.behaviour.Behaviour):
    """The guard n > 0: base skills remain to be run for the current task."""

    def __init__(self, current: CurrentExecution) -> None:
        super().__init__("n > 0?")
        self.current = current

    def update(self) -> Status:
        execution = self.current.execution
        n = execution.remaining if execution is not None else 0
        self.feedback_message = f"n = {n}"
        return Status.SUCCESS if n > 0 else Status.FAILURE


class CustomSkillNode(py_trees.behaviour.Behaviour):
    """Algorithm 1, line by line."""

    def __init__(self, current: CurrentExecution, slots: Mapping[str, SkillSlot]) -> None:
        super().__init__("Custom skill")
        self.current = current
        self.slots = slots

    def update(self) -> Status:
        for slot in self.slots.values():  # ClearChooserFlags()
            slot.clear()
        execution = self.current.execution
        if execution is None or execution.step >= len(execution.steps):  # step >= len(Task)
            self.feedback_message = "no step left"
            return Status.SUCCESS
        step = execution.steps[execution.step]  # task <- Task[step]; data <- Data[step]
        execution.step += 1  # step <- step + 1
        if step.base_skill in BASE_SKILLS:  # task is MOVE, GRIPPER or PERCEPTION
            self.slots[step.base_skill].set_up(step, execution)  # SetUpTask(task, data)
            self.feedback_message = f"step {execution.step}/{len(execution.steps)}: {step.name}"
            return Status.SUCCESS
        execution.fail(
            f"step {execution.step} '{step.name}' uses {step.base_skill!r}, which is not a base skill "
            f"({', '.join(BASE_SKILLS)})"
        )
        self.feedback_message = execution.failure or ""
        return Status.FAILURE
