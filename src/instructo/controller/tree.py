"""The main behaviour tree (Fig. 4): Fallback(Chooser, Custom Skill)."""

from __future__ import annotations

import py_trees

from instructo.controller.chooser import chooser
from instructo.controller.custom_skill import CurrentExecution, CustomSkillNode, StepsRemaining
from instructo.robot.interface import Robot
from instructo.skills.base import base_skill_tree
from instructo.skills.execution import RobotView, SkillSlot
from instructo.skills.steps import CARTESIAN, GRIPPER, PERCEPTION


class MainTree:
    """The task controller's tree, its chooser flags (slots) and the task it is running."""

    def __init__(self, robot: Robot) -> None:
        self.view = RobotView(robot)
        self.current = CurrentExecution()
        self.slots = {name: SkillSlot(name) for name in (CARTESIAN, GRIPPER, PERCEPTION)}
        clients = {CARTESIAN: robot.cartesian, GRIPPER: robot.gripper, PERCEPTION: robot.perception}
        skill_trees = [base_skill_tree(slot, self.view, clients[name]) for name, slot in self.slots.items()]
        custom = py_trees.composites.Sequence(
            "Custom skill subtree",
            memory=False,
            children=[StepsRemaining(self.current), CustomSkillNode(self.current, self.slots)],
        )
        self.root = py_trees.composites.Selector(
            "Task controller",
            memory=False,
            children=[chooser(list(self.slots.values()), skill_trees, self._refuse), custom],
        )

    def _refuse(self, message: str) -> None:
        if self.current.execution is not None:
            self.current.execution.fail(message)

    def tick(self) -> py_trees.common.Status:
        """Read the robot, then tick once; once more on a new reading if a condition asked for one
        (a step whose action just ended is verified on a reading taken after its result)."""
        self.view.refresh()
        self.root.tick_once()
        if self.view.fresh_wanted:
            self.view.refresh()
            self.root.tick_once()
        return self.root.status

    def reset(self) -> None:
        """Interrupt whatever runs (cancelling its goal) and forget the task."""
        self.root.stop(py_trees.common.Status.INVALID)
        for slot in self.slots.values():
            slot.clear()
        self.current.execution = None

    def running_leaf(self) -> py_trees.behaviour.Behaviour | None:
        tip = self.root.tip()
        return tip if tip is not None and tip.status == py_trees.common.Status.RUNNING else None
