"""``ActionChannel``: the client side of one action of a robot node (NS/move_tip, NS/suction, NS/locate).

    caller thread ── send_goal(goal) ─► at once if the node is up, else a helper thread retries
                                        for ``connect_timeout`` ("instructo-ros2-send")
    spin thread ──── feedback, accepted, result callbacks ─► the handle
                     result ─► ChannelLink.when_fresh(stamp, finish): the handle completes once the
                               state topics show the result's state
    any thread ───── finish(handle, result), handles() (the active set, under the channel's lock)

A channel is given what it needs (``ChannelLink``); it holds no reference to the robot.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from instructo.robot.actions import ThreadedGoalHandle
from instructo.robot.interface import ActionResult, GoalStatus

__all__ = ["ActionChannel", "ChannelLink", "Ros2GoalHandle"]

log = logging.getLogger(__name__)

GoalT = TypeVar("GoalT")
FeedbackT = TypeVar("FeedbackT")
ValueT = TypeVar("ValueT")


@dataclass(frozen=True)
class ChannelLink:
    """What the channels of one ``Ros2Robot`` share, handed to each when it is built."""

    node: Any  # the rclpy Node the action clients live on
    namespace: str
    connect_timeout: float  # s a goal may wait for its action server
    closed: threading.Event  # set once the connection is closed
    alive: Callable[[], bool]  # the robot's node is heard from
    when_fresh: Callable[[int, Callable[[], None]], None]  # (stamp ns, finish): finish once the topics reach stamp


class Ros2GoalHandle(ThreadedGoalHandle[FeedbackT, ValueT]):
    """A goal sent over ROS 2; ``cancel()`` sends the ROS cancel request."""

    def __init__(self, goal: Any, server: str, channel: ActionChannel[Any, Any, Any]) -> None:
        super().__init__(goal, server)
        self._channel = channel
        self.ros_handle: Any = None  # rclpy's ClientGoalHandle once the node accepted the goal
        self.sent_at = time.monotonic()
        self.accepted_at: float | None = None  # monotonic s the node's acceptance arrived

    def cancel(self) -> None:
        super().cancel()
        self._channel.cancel(self)


class ActionChannel(Generic[GoalT, FeedbackT, ValueT]):
    """One action: the client side of NS/<name>; ``server`` is the Robot's name for it ("cartesian", ...)."""

    def __init__(
        self,
        link: ChannelLink,
        server: str,
        name: str,
        action_type: Any,
        goal_to_msg: Callable[[GoalT], Any],
        feedback_from_msg: Callable[[Any], FeedbackT] | None,
        result_from_msg: Callable[[Any, GoalT], ActionResult[ValueT]],
    ) -> None:
        from rclpy.action.client import ActionClient

        self._link = link
        self.server = server
        self.ros_name = f"{link.namespace}/{name}"
        self._goal_to_msg = goal_to_msg
        self._feedback_from_msg = feedback_from_msg
        self._result_from_msg = result_from_msg
        self.client: Any = ActionClient(link.node, action_type, self.ros_name)
        self._lock = threading.Lock()
        self.active: set[Ros2GoalHandle[FeedbackT, ValueT]] = set()

    def __repr__(self) -> str:
        return f"<{self.server} server at {self.ros_name}>"

    def send_goal(self, goal: GoalT) -> Ros2GoalHandle[FeedbackT, ValueT]:
        """Returns at once; the goal travels from the executor (or a helper thread while reconnecting)."""
        handle: Ros2GoalHandle[FeedbackT, ValueT] = Ros2GoalHandle(goal, self.server, self)
        try:
            message = self._goal_to_msg(goal)
        except (ValueError, TypeError, AttributeError) as exc:
            handle.reject(f"bad goal: {exc}")
            return handle
        if self._link.closed.is_set():
            handle.reject("the ROS 2 connection is closed")
            return handle
        with self._lock:
            self.active.add(handle)
        if self._link.alive() and self.client.server_is_ready():
            self._send(handle, message)
        else:
            threading.Thread(
                target=self._send_when_ready, args=(handle, message), name="instructo-ros2-send", daemon=True
            ).start()
        return handle

    def _send_when_ready(self, handle: Ros2GoalHandle[FeedbackT, ValueT], message: Any) -> None:
        link = self._link
        deadline = time.monotonic() + link.connect_timeout
        while time.monotonic() < deadline and not link.closed.is_set():
            if link.alive() and self.client.server_is_ready():
                self._send(handle, message)
                return
            time.sleep(0.05)
        self.finish(
            handle,
            ActionResult(
                GoalStatus.REJECTED,
                f"the robot at {link.namespace or '/'} is not answering (no {self.ros_name} action server "
                f"within {link.connect_timeout:.0f} s); is `instructo ros2-twin --namespace "
                f"{link.namespace or '/'}` or the robot's ROS 2 stack running?",
            ),
        )

    def _send(self, handle: Ros2GoalHandle[FeedbackT, ValueT], message: Any) -> None:
        handle.sent_at = time.monotonic()
        try:
            future = self.client.send_goal_async(message, feedback_callback=lambda fb: self._feedback(handle, fb))
        except Exception as exc:  # the context shut down meanwhile
            self.finish(handle, ActionResult(GoalStatus.REJECTED, f"could not send the goal: {exc}"))
            return
        future.add_done_callback(lambda f: self._accepted(handle, f))

    # --- the spin thread -------------------------------------------------------------------

    def _feedback(self, handle: Ros2GoalHandle[FeedbackT, ValueT], message: Any) -> None:
        if self._feedback_from_msg is not None:
            try:
                handle.publish_feedback(self._feedback_from_msg(message.feedback))
            except ValueError:
                log.warning("bad feedback from %s", self.ros_name, exc_info=True)

    def _accepted(self, handle: Ros2GoalHandle[FeedbackT, ValueT], future: Any) -> None:
        try:
            ros_handle = future.result()
        except Exception as exc:
            self.finish(handle, ActionResult(GoalStatus.ABORTED, f"sending the goal to {self.ros_name} failed: {exc}"))
            return
        if ros_handle is None or not ros_handle.accepted:
            self.finish(handle, ActionResult(GoalStatus.REJECTED, f"{self.ros_name} refused the goal"))
            return
        handle.ros_handle = ros_handle
        handle.accepted_at = time.monotonic()
        handle.start()
        if handle.cancel_requested:
            ros_handle.cancel_goal_async()
        ros_handle.get_result_async().add_done_callback(lambda f: self._result(handle, f))

    def _result(self, handle: Ros2GoalHandle[FeedbackT, ValueT], future: Any) -> None:
        from instructo.robot.ros2.convert import nanoseconds

        response: Any = None
        try:
            response = future.result()
            result = self._result_from_msg(response.result, handle.goal)
        except Exception as exc:  # a foreign server's bare result, or the node failed the goal
            status = getattr(response, "status", "?")
            reason = f"{self.ros_name} ended the goal without a result (ROS status {status}): {exc}"
            self.finish(handle, ActionResult(GoalStatus.ABORTED, reason))
            return
        stamp = nanoseconds(response.result.stamp)
        if result.status is GoalStatus.REJECTED or stamp == 0:
            self.finish(handle, result)
        else:
            self._link.when_fresh(stamp, lambda: self.finish(handle, result))

    # --- any thread ------------------------------------------------------------------------

    def cancel(self, handle: Ros2GoalHandle[Any, Any]) -> None:
        ros_handle = handle.ros_handle
        if ros_handle is not None and not handle.done():
            try:
                ros_handle.cancel_goal_async()
            except Exception:  # the connection is closing
                log.debug("could not cancel %s", handle.goal_id, exc_info=True)

    def finish(self, handle: Ros2GoalHandle[FeedbackT, ValueT], result: ActionResult[ValueT]) -> None:
        with self._lock:
            self.active.discard(handle)
        if result.status is GoalStatus.SUCCEEDED:
            handle.succeed(result.value, result.reason)
        elif result.status is GoalStatus.PREEMPTED:
            handle.preempt(result.reason or "cancelled", result.value)
        elif result.status is GoalStatus.REJECTED:
            handle.reject(result.reason)
        else:
            handle.abort(result.reason, result.value)

    def handles(self) -> list[Ros2GoalHandle[FeedbackT, ValueT]]:
        with self._lock:
            return list(self.active)
