"""The controller's pause state and breakpoints: what ``pause()``, ``resume()``, ``step()``,
``break_before()`` and ``clear_breaks()`` change, and what the loop asks of it.

    pause()  ──► hold(why, cancelled goals, the pause task) ──► paused; the pause is answered once
                 every cancelled goal has ended (``held``: the robot holds still)
    resume() ──► go_on(): resuming (the loop sends the held goals again, then ticks)
    step()   ──► step_once, then go_on() if paused: the next step set up pauses (``pause_before``)
    a step set up ──► pause_before(skill, step): "step()" or "breakpoint", or None
    the task ends or pauses ──► settle(): the resume() and step() calls waiting for it, to answer

One owner: the controller loop's thread (under its cycle lock); ``status()`` reads copies.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from instructo.kg.records import TaskRecord
from instructo.robot.interface import GoalHandle


@dataclass
class _Pending:
    """A pause() waiting for the goals it cancelled to end."""

    task: TaskRecord
    handles: list[GoalHandle[object, object]]
    started: float  # time.monotonic() when it cancelled them
    robot_time: float | None  # the robot's clock (s) just before it cancelled them
    ended: list[float] = field(default_factory=list)  # when each one ended (its done callback)


class Stepping:
    """Whether the held task is paused (and why), how it goes on, and the breakpoints."""

    def __init__(self) -> None:
        self.paused: str | None = None  # why the held task is paused; None while it runs
        self.resuming = False  # resumed: send the held goals again before the next tick
        self.step_once = False  # pause again before the next step set up (step())
        self.waiting: list[TaskRecord] = []  # resume() and step() tasks, answered when the task settles
        self._breaks: dict[tuple[str, int], str] = {}  # (skill, step) -> the step's name
        self._pause: _Pending | None = None

    # --- breakpoints

    def add_break(self, skill: str, step: int, name: str) -> str:
        """Pause every task of ``skill`` before its step ``step`` from now on; the breakpoints, listed."""
        self._breaks[(skill, step)] = name
        return ", ".join(self.listed())

    def clear_breaks(self) -> int:
        cleared = len(self._breaks)
        self._breaks.clear()
        return cleared

    def listed(self) -> tuple[str, ...]:
        """The breakpoints in words: ``"PileBrickOnBrick step 2 'Move by object'"``."""
        ordered = sorted(self._breaks.items())
        return tuple(f"{skill} step {step}" + (f" {name!r}" if name else "") for (skill, step), name in ordered)

    def pause_before(self, skill: str, step: int) -> str | None:
        """Why a task of ``skill`` pauses before its step ``step``, just set up (None: it runs on)."""
        if self.step_once:
            return "step()"
        if (skill, step) in self._breaks:
            return f"breakpoint: break_before({skill!r}, {step})"
        return None

    # --- pausing and going on

    def hold(
        self,
        why: str,
        handles: list[GoalHandle[object, object]],
        pause: TaskRecord | None,
        robot_time: float | None = None,
    ) -> None:
        """Paused, for ``why``; ``pause`` (a pause() task) is answered once ``handles`` have ended.
        ``robot_time``: the robot's clock when they were cancelled."""
        self.paused, self.resuming, self.step_once = why, False, False
        if pause is not None:
            pending = _Pending(pause, handles, time.monotonic(), robot_time)
            for handle in handles:
                handle.add_done_callback(lambda _: pending.ended.append(time.monotonic()))
            self._pause = pending

    def held(self) -> tuple[TaskRecord, dict[str, float]] | None:
        """The pause() task whose cancelled goals have all ended, once, with how long that took:
        ``held_in_s`` on this machine's clock and, when the goals' last feedback says the robot's time
        (a move's does), ``held_in_robot_s`` on the robot's (a twin may run slower or faster than
        real time). None while they run (or if no pause waits)."""
        pending = self._pause
        if pending is None or len(pending.ended) < len(pending.handles):
            return None
        self._pause = None
        took = {"held_in_s": (max(pending.ended) if pending.ended else pending.started) - pending.started}
        stamps = [getattr(h.feedback, "time", None) for h in pending.handles]
        robot = [float(t) for t in stamps if isinstance(t, int | float)]
        if robot and pending.robot_time is not None:
            took["held_in_robot_s"] = max(0.0, max(robot) - pending.robot_time)
        return pending.task, took

    def go_on(self) -> None:
        self.paused, self.resuming = None, True

    def settle(self, *, keep_pause: bool = False) -> list[TaskRecord]:
        """The task paused (``keep_pause``) or ended: the control tasks waiting for that, to answer now.
        When it ended, the pause state goes too (a pause() not answered yet among those returned)."""
        waiting, self.waiting = self.waiting, []
        if not keep_pause:
            if self._pause is not None:
                waiting.append(self._pause.task)
            self.paused, self.resuming, self.step_once, self._pause = None, False, False, None
        return waiting
