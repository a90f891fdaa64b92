"""The tree's recording: each node's status changes while a task runs, for watching and replay.

After every tick the recorder compares each node's status with the one it last saw and keeps a
``NodeEvent`` for each change (not one per tick: a move that runs for 200 ticks is one "running",
then one "success"). The loop takes the kept events in batches and writes them on the task in the
graph (``GraphStore.recordings``)::

    MainTree.tick ──► TreeRecorder.observe: statuses now vs. last seen ──► pending NodeEvents
                                                                              │ take() (the loop)
                                                                              ▼
                                                      store.recordings.append(task, batch)

Every method runs on the thread that ticks the tree (the loop's), and so do its ``listeners``: each
is called with the task and the events of each tick (or control event) that changed something, for a
live view (the service's page); a listener must only hand them over, never block.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from instructo.kg.records import NodeEvent
from instructo.skills.base import ActionController, PostCondition, PreCondition
from instructo.skills.execution import Execution, SkillSlot

log = logging.getLogger(__name__)

Listener = Callable[[int, list[NodeEvent]], None]


@dataclass(frozen=True)
class _Watched:
    node: py_trees.behaviour.Behaviour
    path: str
    kind: str
    slot: SkillSlot | None  # the base skill's slot, for a node of a base skill's tree


def watched_nodes(root: py_trees.behaviour.Behaviour) -> list[_Watched]:
    """Every node of the main tree with its path, its kind (``NODE_KINDS``) and its base skill's slot."""
    found: list[_Watched] = []

    def visit(node: py_trees.behaviour.Behaviour, path: str, slot: SkillSlot | None) -> None:
        here = f"{path}/{node.name}" if path else node.name
        node_slot = getattr(node, "slot", None)
        if isinstance(node, PreCondition):
            kind = "pre"
        elif isinstance(node, ActionController):
            kind = "action"
        elif isinstance(node, PostCondition):
            kind = "post"
        elif slot is not None:
            kind = "skill"  # a composite of a base skill's own tree (Fig. 5)
        else:
            kind = "main"
        found.append(_Watched(node, here, kind, node_slot if isinstance(node_slot, SkillSlot) else slot))
        # below a StepDone decorator (it carries the slot) lies the base skill's tree
        below = isinstance(node, py_trees.decorators.Decorator) and isinstance(node_slot, SkillSlot)
        inner = node_slot if below else slot
        for child in node.children:
            visit(child, here, inner)

    visit(root, "", None)
    return found


class TreeRecorder:
    """Status changes of one tree's nodes for the task it runs, kept until the loop takes them."""

    def __init__(self, root: py_trees.behaviour.Behaviour) -> None:
        self._nodes = watched_nodes(root)
        self._last: dict[int, Status] = {}
        self._pending: list[NodeEvent] = []
        self._next = 0
        self._tick = 0
        self.task_id: int | None = None  # the task being recorded
        self._pending_task: int | None = None  # the task the pending events are of
        self.listeners: list[Listener] = []  # told of each tick's changes (see the module docstring)

    def begin(self, task_id: int) -> None:
        """Record for task ``task_id`` from now on (every node as not run yet); events of the task
        before that are not taken yet are dropped, so take them first."""
        self.task_id = self._pending_task = task_id
        self._next, self._pending = 0, []
        self._last = {id(w.node): Status.INVALID for w in self._nodes}

    def end(self) -> None:
        """Record no more; the pending events are still there to take."""
        self.task_id = None

    def observe(self, tick: int, execution: Execution | None) -> int:
        """After a tick: keep an event for each node whose status changed; how many changed."""
        if self.task_id is None:
            return 0
        now, changed, self._tick = time.time(), 0, tick
        step, step_name = _step_of(execution)
        for watched in self._nodes:
            status = watched.node.status
            if self._last.get(id(watched.node)) == status:
                continue
            self._last[id(watched.node)] = status
            goal = None
            if watched.kind in ("pre", "action") and watched.slot is not None and watched.slot.origin is not None:
                goal = dict(watched.slot.origin)
            self._keep(
                now,
                tick,
                watched.path,
                watched.node.name,
                watched.kind,
                status.value.lower(),
                step,
                step_name,
                watched.node.feedback_message or "",
                goal,
            )
            changed += 1
        if changed:
            self._tell(self._pending[-changed:])
        return changed

    def note(self, execution: Execution | None, status: str, message: str) -> None:
        """A controller event of the task (``paused``, ``resumed``, ``ended``): kind ``control``."""
        if self._pending_task is None:
            return
        step, step_name = _step_of(execution)
        self._keep(
            time.time(), self._tick, "controller", "controller", "control", status, step, step_name, message, None
        )
        self._tell(self._pending[-1:])

    def _tell(self, events: list[NodeEvent]) -> None:
        task = self._pending_task
        if task is None:
            return
        for listener in self.listeners:
            try:
                listener(task, list(events))
            except Exception as exc:  # a viewer's failure must not stop the recording or the loop
                log.warning("a listener of the tree's recording failed: %r", exc)

    def take(self) -> tuple[int | None, list[NodeEvent]]:
        """The task and the events kept since the last take (the caller writes them, in order)."""
        pending, self._pending = self._pending, []
        return self._pending_task, pending

    @property
    def pending(self) -> int:
        return len(self._pending)

    def _keep(
        self,
        now: float,
        tick: int,
        path: str,
        name: str,
        kind: str,
        status: str,
        step: int,
        step_name: str,
        message: str,
        goal: dict[str, object] | None,
    ) -> None:
        self._pending.append(NodeEvent(self._next, now, tick, path, name, kind, status, step, step_name, message, goal))
        self._next += 1


def _step_of(execution: Execution | None) -> tuple[int, str]:
    """Algorithm 1's step the task is on (1-based: the one set up last) and its name; (0, "") before."""
    if execution is None or execution.step == 0:
        return 0, ""
    return execution.step, execution.steps[execution.step - 1].name
