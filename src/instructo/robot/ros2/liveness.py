"""``Liveness``: whether the robot's node is heard from, and what becomes of goals while it is not.

    spin thread ── heard(now) on every state message
    spin thread ── check(channels, now) (the watch timer) ─► ABORTED goals, each with its reason
    any thread ─── alive(), silent_for(now)

A node silent for ``liveness_timeout`` seconds (killed, crashed, unplugged) is lost: every goal it
had accepted ends ABORTED "lost the robot ...", and so does every goal sent to it more than
``connect_timeout`` ago that it never answered. While the node is heard, a goal it has not answered
within twice ``connect_timeout`` ends ABORTED "... did not answer the goal". No ROS here.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from instructo.robot.interface import ActionResult, GoalStatus

if TYPE_CHECKING:
    from instructo.robot.ros2.channel import ActionChannel

__all__ = ["Liveness"]


class Liveness:
    """When the node was last heard (monotonic s), under a lock of its own."""

    def __init__(self, namespace: str, liveness_timeout: float, connect_timeout: float) -> None:
        self.namespace = namespace
        self.liveness_timeout = liveness_timeout
        self.connect_timeout = connect_timeout
        self._lock = threading.Lock()
        self._heard_at: float | None = None

    def heard(self, now: float) -> None:
        with self._lock:
            self._heard_at = now

    def silent_for(self, now: float) -> float:
        """Seconds since the node was last heard (inf if it never was)."""
        with self._lock:
            heard_at = self._heard_at
        return float("inf") if heard_at is None else now - heard_at

    def alive(self) -> bool:
        return self.silent_for(time.monotonic()) < self.liveness_timeout

    def check(self, channels: Iterable[ActionChannel[Any, Any, Any]], now: float) -> None:
        """End the goals of ``channels`` that the node can no longer answer (see the module's docstring)."""
        silent = self.silent_for(now)
        if silent < self.liveness_timeout:
            for channel in channels:
                for handle in channel.handles():
                    if handle.ros_handle is None and now - handle.sent_at > 2 * self.connect_timeout:
                        channel.finish(
                            handle, ActionResult(GoalStatus.ABORTED, f"{channel.ros_name} did not answer the goal")
                        )
            return
        for channel in channels:
            for handle in channel.handles():
                if handle.ros_handle is None and now - handle.sent_at < self.connect_timeout:
                    continue  # still being sent (waiting for the node to come back)
                channel.finish(
                    handle,
                    ActionResult(
                        GoalStatus.ABORTED,
                        f"lost the robot at {self.namespace or '/'}: no message from its node for {silent:.1f} s "
                        "(it stopped or crashed)",
                    ),
                )
