"""The main behaviour tree (Fig. 4): Fallback(Chooser, Custom Skill), behind a small interface.

The loop drives a task through it with ``begin``, ``tick`` and ``outcome``, and ends it with
``end``; ``hold`` and ``go_on`` pause and resume it (the running goal cancelled, then sent again);
``recorder`` keeps each node's status changes. Nothing outside this module touches the execution
the nodes share. A lock keeps a
tick and a display of the tree (from another thread) from interleaving; robot readings are
taken outside it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.common import Status

from instructo.controller import display
from instructo.controller.chooser import chooser
from instructo.controller.custom_skill import CurrentExecution, CustomSkillNode, StepsRemaining
from instructo.controller.recording import TreeRecorder
from instructo.robot.interface import GoalHandle, Observation, Robot
from instructo.skills.base import ActionController, BaseSkillClient, base_skill_tree
from instructo.skills.clearance import Surroundings
from instructo.skills.execution import Execution, RobotView, SkillSlot, StepResult
from instructo.skills.steps import CARTESIAN, GRIPPER, PERCEPTION
from instructo.skills.world import WorldModel

NOTHING_TO_RUN = "the task controller found nothing to run (steps left unrun)"


@dataclass(frozen=True)
class Outcome:
    """How a task's run through the tree ended: succeeded, or failed with a reason in words."""

    succeeded: bool
    reason: str = ""


@dataclass(frozen=True)
class Progress:
    """The running task and Algorithm 1's step counter."""

    task_id: int  # the Tasked event's element id
    signature: str
    step: int
    steps: int
    names: tuple[str, ...] = field(default=(), compare=False)  # the steps' names, in order


class MainTree:
    """The task controller's tree, its chooser flags (slots) and the task it is running."""

    def __init__(
        self,
        robot: Robot,
        surroundings: Callable[[], Surroundings] | None = None,
        on_step: Callable[[StepResult], None] | None = None,
        world: WorldModel | None = None,
    ) -> None:
        """``surroundings``: the scene as last known, against which every Cartesian goal's path is
        checked before it is sent (None: paths go unchecked). ``on_step`` is told each step's result
        as it ends, during the tick (it must not block). ``world``: the world model the skills read
        (None: one of this process only)."""
        self.view = RobotView(robot, surroundings, world)
        self.current = CurrentExecution()
        self.slots = {name: SkillSlot(name, on_step) for name in (CARTESIAN, GRIPPER, PERCEPTION)}
        clients: dict[str, BaseSkillClient] = {
            CARTESIAN: robot.cartesian,
            GRIPPER: robot.gripper,
            PERCEPTION: robot.perception,
        }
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
        self.controllers = [node for node in self.root.iterate() if isinstance(node, ActionController)]
        self.recorder = TreeRecorder(self.root)
        self.recording_ms = 0.0  # the last tick's time spent finding status changes
        self._lock = threading.Lock()

    # --- a task's run -----------------------------------------------------------------------

    def begin(self, execution: Execution) -> None:
        """Run ``execution``'s steps from the next tick on."""
        with self._lock:
            if self.current.execution is not None:
                raise RuntimeError(f"task {self.current.execution.task_id} is still running in the tree")
            self.current.execution = execution
            self.recorder.begin(execution.task_id)

    def read(self) -> Observation:
        """Read the robot now; the next ``tick(read=False)`` ticks on this reading."""
        return self.view.refresh()

    def tick(self, tick: int = 0, *, read: bool = True) -> Status:
        """Read the robot (unless ``read`` is False: ``read()`` just did), then tick once; once more
        on a new reading if a condition asked for one (a step whose action just ended is verified
        on a reading taken after its result). The recorder sees the statuses after each (``tick``:
        the controller's count, for its events)."""
        if read:
            self.view.refresh()
        with self._lock:
            self.root.tick_once()
            self.recording_ms = self._record(tick)
        if self.view.fresh_wanted:
            self.view.refresh()
            with self._lock:
                self.root.tick_once()
                self.recording_ms += self._record(tick)
        return self.root.status

    def _record(self, tick: int) -> float:
        start = time.perf_counter()
        self.recorder.observe(tick, self.current.execution)
        return (time.perf_counter() - start) * 1000

    def hold(self) -> list[GoalHandle[object, object]]:
        """Pause: cancel the running goals (the robot stops where it is), keeping the steps set up;
        the handles cancelled (none between steps). Tick no more until ``go_on`` says so."""
        with self._lock:
            return [handle for node in self.controllers if (handle := node.hold()) is not None]

    def go_on(self) -> bool:
        """Resume: send the held goals again from where the robot is now; False while a cancelled goal
        has not ended yet (call again on the next cycle before ticking)."""
        self.view.refresh()
        with self._lock:
            return all([node.go_on() for node in self.controllers])

    def note(self, status: str, message: str, execution: Execution | None = None) -> None:
        """Record a controller event on the task (paused, resumed; ``execution``: of a task just ended)."""
        with self._lock:
            self.recorder.note(execution or self.current.execution, status, message)

    def outcome(self) -> Outcome | None:
        """How the task ended, after the last tick; None while it runs (or if none runs)."""
        execution = self.current.execution
        if execution is None:
            return None
        if execution.failure is not None:
            return Outcome(False, execution.failure)
        if execution.succeeded:
            return Outcome(True)
        if self.root.status == Status.FAILURE:
            return Outcome(False, NOTHING_TO_RUN)
        return None

    def progress(self) -> Progress | None:
        with self._lock:
            execution = self.current.execution
            if execution is None:
                return None
            names = tuple(step.name for step in execution.steps)
            return Progress(execution.task_id, execution.signature, execution.step, len(execution.steps), names)

    def selected(self) -> str:
        """The running leaf, or else the last node ticked (what the Custom Skill node set up)."""
        tip = self.root.tip()
        return tip.name if tip is not None else ""

    def end(self) -> list[StepResult] | None:
        """Interrupt whatever runs (cancelling its goal), lower every flag and forget the task;
        the results of its finished steps, or None if no task was running."""
        with self._lock:
            execution, self.current.execution = self.current.execution, None
            self.root.stop(Status.INVALID)
            for slot in self.slots.values():
                slot.clear()
            self.recorder.end()
        return list(execution.results) if execution is not None else None

    # --- seeing it --------------------------------------------------------------------------

    def ascii(self) -> str:
        with self._lock:
            return display.ascii_tree(self.root)

    def dot(self) -> str:
        with self._lock:
            return display.dot_tree(self.root)

    def nodes(self) -> dict[str, Any]:
        with self._lock:
            return display.tree_nodes(self.root)

    def _refuse(self, message: str) -> None:
        if self.current.execution is not None:
            self.current.execution.fail(message)
