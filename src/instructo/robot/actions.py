"""A thread-safe goal handle that every action server implementation may share.

It implements the client side of ``instructo.robot.interface.GoalHandle``
(``status``, ``feedback``, ``result()``, ``cancel()``); the server side (the
twin's simulation loop, or a real-robot transport) drives the lifecycle with
``start``, ``publish_feedback`` and one of ``succeed``, ``abort``, ``preempt``,
``reject``.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from typing import Any, Generic, TypeVar

from instructo.robot.interface import ActionResult, GoalStatus

FeedbackT = TypeVar("FeedbackT")
ValueT = TypeVar("ValueT")

_goal_ids = itertools.count(1)


class ThreadedGoalHandle(Generic[FeedbackT, ValueT]):
    """One goal's life: PENDING -> ACTIVE -> SUCCEEDED | ABORTED | PREEMPTED, or REJECTED."""

    def __init__(self, goal: Any, server: str) -> None:
        self.goal = goal
        self.server = server
        self.goal_id = f"{server}-{next(_goal_ids)}"
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._status = GoalStatus.PENDING
        self._feedback: FeedbackT | None = None
        self._result: ActionResult[ValueT] | None = None
        self._cancel_requested = False
        self._callbacks: list[Callable[[ActionResult[ValueT]], None]] = []

    def __repr__(self) -> str:
        return f"<ThreadedGoalHandle {self.goal_id} {self._status.value}>"

    # --- client side ---------------------------------------------------------------------

    @property
    def status(self) -> GoalStatus:
        return self._status

    @property
    def feedback(self) -> FeedbackT | None:
        return self._feedback

    def done(self) -> bool:
        return self._done.is_set()

    def result(self, timeout: float | None = None) -> ActionResult[ValueT] | None:
        """The result, waiting up to ``timeout`` seconds (None: forever); None if not done yet."""
        self._done.wait(timeout)
        return self._result

    def cancel(self) -> None:
        """Ask the server to stop this goal; it ends PREEMPTED (or as it already ended)."""
        with self._lock:
            self._cancel_requested = True

    def add_done_callback(self, callback: Callable[[ActionResult[ValueT]], None]) -> None:
        """Call ``callback(result)`` once the goal ends (at once if it already has)."""
        with self._lock:
            if self._result is None:
                self._callbacks.append(callback)
                return
            result = self._result
        callback(result)

    # --- server side ---------------------------------------------------------------------

    @property
    def cancel_requested(self) -> bool:
        return self._cancel_requested

    def start(self) -> None:
        with self._lock:
            if self._status is GoalStatus.PENDING:
                self._status = GoalStatus.ACTIVE

    def publish_feedback(self, feedback: FeedbackT) -> None:
        self._feedback = feedback

    def succeed(self, value: ValueT | None = None, reason: str = "") -> None:
        self._finish(ActionResult(GoalStatus.SUCCEEDED, reason, value))

    def abort(self, reason: str, value: ValueT | None = None, code: str = "") -> None:
        self._finish(ActionResult(GoalStatus.ABORTED, reason, value, code))

    def preempt(self, reason: str = "cancelled", value: ValueT | None = None) -> None:
        self._finish(ActionResult(GoalStatus.PREEMPTED, reason, value))

    def reject(self, reason: str) -> None:
        self._finish(ActionResult(GoalStatus.REJECTED, reason, None))

    def _finish(self, result: ActionResult[ValueT]) -> None:
        with self._lock:
            if self._result is not None:
                return
            self._result = result
            self._status = result.status
            callbacks, self._callbacks = self._callbacks, []
        self._done.set()
        for callback in callbacks:
            callback(result)
