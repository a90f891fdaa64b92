"""``Ros2Robot``: the ``Robot`` protocol over ROS 2, for any robot node that serves instructo's contract.

Goals go to the actions NS/move_tip, NS/suction and NS/locate; their feedback and results come back
on the returned handles, and ``cancel()`` sends a ROS cancel request. Observations come from the
topics NS/joint_states, NS/tip_pose, NS/vacuum and NS/objects; camera frames from
NS/camera/color/image_raw; ``snapshot``/``restore``/``stop`` call the services of the same names.

When a goal's result arrives, its handle completes only once the observation topics have caught up
with the result's stamp (up to ``fresh_timeout``), so a post-condition read just after a result sees
the state the result speaks of. When the node goes quiet for ``liveness_timeout`` seconds (killed,
crashed, unplugged) every running goal ends ABORTED with a reason; goals sent meanwhile are rejected
after ``connect_timeout``; everything works again once a node is back under the same namespace.

Threads: one executor thread runs every ROS callback (goal handles complete there: keep their done
callbacks short) and one delivery thread feeds ``subscribe`` callbacks.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from instructo.errors import RobotError
from instructo.geometry import Pose
from instructo.robot.actions import ThreadedGoalHandle
from instructo.robot.interface import (
    ActionResult,
    AgentSpec,
    CameraFrame,
    CartesianFeedback,
    CartesianGoal,
    GoalStatus,
    GripperFeedback,
    GripperGoal,
    ObjectSpec,
    Observation,
    PerceivedObject,
    PerceptionGoal,
)
from instructo.robot.ros2.assembly import Assembler
from instructo.robot.ros2.env import normalize_namespace, prepare_environment, require_ros2

__all__ = ["RemoteScene", "Ros2GoalHandle", "Ros2Robot", "Ros2Snapshot"]

log = logging.getLogger(__name__)

GoalT = TypeVar("GoalT")
FeedbackT = TypeVar("FeedbackT")
ValueT = TypeVar("ValueT")

_client_ids = itertools.count(1)
_WATCH_PERIOD = 0.02  # s: the watchdog's period (liveness, freshness, observation fallback)


@dataclass(frozen=True)
class Ros2Snapshot:
    """A snapshot kept by the robot's node; ``restore`` takes it back there."""

    id: int
    time: float  # robot clock at the snapshot, s
    namespace: str


@dataclass(frozen=True)
class RemoteScene:
    """What the node says of its scene: a name and a demo's goal positions (empty for a real robot)."""

    name: str
    targets: dict[str, tuple[float, float]] = field(default_factory=dict)


class Ros2GoalHandle(ThreadedGoalHandle[FeedbackT, ValueT]):
    """A goal sent over ROS 2; ``cancel()`` sends the ROS cancel request."""

    def __init__(self, goal: Any, server: str, channel: _Channel[Any, Any, Any]) -> None:
        super().__init__(goal, server)
        self._channel = channel
        self.ros_handle: Any = None  # rclpy's ClientGoalHandle once the node accepted the goal
        self.sent_at = time.monotonic()

    def cancel(self) -> None:
        super().cancel()
        self._channel.cancel(self)


class _Channel(Generic[GoalT, FeedbackT, ValueT]):
    """One action: the client side of NS/<name>."""

    def __init__(
        self,
        robot: Ros2Robot,
        server: str,
        name: str,
        action_type: Any,
        goal_to_msg: Callable[[GoalT], Any],
        feedback_from_msg: Callable[[Any], FeedbackT] | None,
        result_from_msg: Callable[[Any, GoalT], ActionResult[ValueT]],
    ) -> None:
        from rclpy.action.client import ActionClient

        self._robot = robot
        self.server = server
        self.ros_name = f"{robot.namespace}/{name}"
        self._goal_to_msg = goal_to_msg
        self._feedback_from_msg = feedback_from_msg
        self._result_from_msg = result_from_msg
        self.client: Any = ActionClient(robot._node, action_type, self.ros_name)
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
        if self._robot.closed:
            handle.reject("the ROS 2 connection is closed")
            return handle
        with self._lock:
            self.active.add(handle)
        if self._robot.alive() and self.client.server_is_ready():
            self._send(handle, message)
        else:
            threading.Thread(
                target=self._send_when_ready, args=(handle, message), name="instructo-ros2-send", daemon=True
            ).start()
        return handle

    def _send_when_ready(self, handle: Ros2GoalHandle[FeedbackT, ValueT], message: Any) -> None:
        deadline = time.monotonic() + self._robot.connect_timeout
        while time.monotonic() < deadline and not self._robot.closed:
            if self._robot.alive() and self.client.server_is_ready():
                self._send(handle, message)
                return
            time.sleep(0.05)
        self.finish(
            handle,
            ActionResult(
                GoalStatus.REJECTED,
                f"the robot at {self._robot.namespace or '/'} is not answering (no {self.ros_name} action server "
                f"within {self._robot.connect_timeout:.0f} s); is `instructo ros2-twin --namespace "
                f"{self._robot.namespace or '/'}` or the robot's ROS 2 stack running?",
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
            self._robot._finish_when_fresh(self, handle, result, stamp)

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


@dataclass
class _Fresh:
    channel: _Channel[Any, Any, Any]
    handle: Ros2GoalHandle[Any, Any]
    result: ActionResult[Any]
    stamp: int
    deadline: float


class Ros2Robot:
    """A robot behind ROS 2 under ``namespace`` (e.g. ``/panda``); implements ``Robot``.

    Connects at once: waits up to ``timeout`` seconds for the node's describe service and a first
    observation, else raises RobotError. ``domain_id``: the ROS domain (default: ``ROS_DOMAIN_ID``).
    """

    def __init__(
        self,
        namespace: str = "/panda",
        *,
        timeout: float = 15.0,
        liveness_timeout: float = 2.0,
        connect_timeout: float = 3.0,
        fresh_timeout: float = 1.0,
        domain_id: int | None = None,
    ) -> None:
        require_ros2()
        prepare_environment()
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.namespace = normalize_namespace(namespace)
        self.liveness_timeout = liveness_timeout
        self.connect_timeout = connect_timeout
        self.fresh_timeout = fresh_timeout
        self.closed = False
        self._lock = threading.Condition()
        self._assembler = Assembler()
        self._observation: Observation | None = None  # built from the latest messages
        self._observation_version = -1  # the assembler's version it was built from
        self._fresh: list[_Fresh] = []
        self._image: tuple[Any, float, int] | None = None  # (message, its stamp s, generation when received)
        self._images = 0  # color images received
        self._subscribers: dict[int, Callable[[Observation], None]] = {}
        self._subscriber_ids = itertools.count(1)
        self._outbox: queue.SimpleQueue[Observation | None] = queue.SimpleQueue()
        self._context = Context()
        rclpy.init(context=self._context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node(f"instructo_client_{os.getpid()}_{next(_client_ids)}", context=self._context)
        try:
            self._set_up_ros()
            self._executor = SingleThreadedExecutor(context=self._context)
            self._executor.add_node(self._node)
            self._spinner = threading.Thread(target=self._spin, name=f"instructo-ros2{self.namespace}", daemon=True)
            self._spinner.start()
            self._delivery = threading.Thread(target=self._deliver, name="instructo-ros2-observations", daemon=True)
            self._delivery.start()
            self._connect(timeout)
        except BaseException:
            self.close()
            raise

    def __repr__(self) -> str:
        return f"<Ros2Robot {self.namespace or '/'}{' closed' if self.closed else ''}>"

    def __enter__(self) -> Ros2Robot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- set-up ----------------------------------------------------------------------------

    def _set_up_ros(self) -> None:
        from geometry_msgs.msg import PoseStamped
        from instructo_interfaces.action import Locate, MoveTip, Suction
        from instructo_interfaces.msg import ObjectStates, Vacuum
        from instructo_interfaces.srv import Describe, Restore, Snapshot
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image, JointState
        from std_srvs.srv import Trigger

        from instructo.robot.ros2 import convert

        ns, node = self.namespace, self._node
        self._cartesian: _Channel[CartesianGoal, CartesianFeedback, Pose] = _Channel(
            self,
            "cartesian",
            "move_tip",
            MoveTip,
            convert.cartesian_goal_to_msg,
            convert.cartesian_feedback_from_msg,
            lambda msg, _goal: convert.cartesian_result_from_msg(msg),
        )
        self._gripper: _Channel[GripperGoal, GripperFeedback, str] = _Channel(
            self,
            "gripper",
            "suction",
            Suction,
            convert.gripper_goal_to_msg,
            convert.gripper_feedback_from_msg,
            lambda msg, _goal: convert.gripper_result_from_msg(msg),
        )
        self._perception: _Channel[PerceptionGoal, None, PerceivedObject] = _Channel(
            self,
            "perception",
            "locate",
            Locate,
            convert.perception_goal_to_msg,
            None,
            lambda msg, goal: convert.perception_result_from_msg(msg, goal.object_name),
        )
        self._channels: tuple[_Channel[Any, Any, Any], ...] = (self._cartesian, self._gripper, self._perception)
        state = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        for topic, kind, message_type in (
            ("joint_states", "joints", JointState),
            ("tip_pose", "tip", PoseStamped),
            ("vacuum", "vacuum", Vacuum),
            ("objects", "objects", ObjectStates),
        ):
            node.create_subscription(message_type, f"{ns}/{topic}", self._on_state(kind), state)
        node.create_subscription(Image, f"{ns}/camera/color/image_raw", self._on_image, QoSProfile(depth=1))
        self._describe: Any = node.create_client(Describe, f"{ns}/describe")
        self._snapshot: Any = node.create_client(Snapshot, f"{ns}/snapshot")
        self._restore: Any = node.create_client(Restore, f"{ns}/restore")
        self._stop: Any = node.create_client(Trigger, f"{ns}/stop")
        self._capture: Any = node.create_client(Trigger, f"{ns}/camera/capture")
        self._watchdog = node.create_timer(_WATCH_PERIOD, self._watch)
        self._convert = convert

    def _connect(self, timeout: float) -> None:
        from instructo_interfaces.srv import Describe

        deadline = time.monotonic() + timeout
        hint = (
            f"is `instructo ros2-twin --namespace {self.namespace or '/'}` (or the robot's ROS 2 stack) running, "
            "with the same ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE?"
        )
        if not self._describe.wait_for_service(timeout_sec=max(0.1, deadline - time.monotonic())):
            raise RobotError(
                f"no robot node at {self.namespace or '/'} (no describe service in {timeout:.0f} s); {hint}"
            )
        response = self._call(self._describe, Describe.Request(), max(1.0, deadline - time.monotonic()))
        self._agent: AgentSpec = self._convert.agent_from_describe(response)
        self._objects: tuple[ObjectSpec, ...] = self._convert.objects_from_describe(response)
        self.scene = RemoteScene(response.scene_name, {t.name: (float(t.x), float(t.y)) for t in response.targets})
        with self._lock:
            self._observation_version = -1  # rebuild with the agent's joint order
        with self._lock:
            while self._observation_now() is None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise RobotError(f"no observation from {self.namespace or '/'} in {timeout:.0f} s; {hint}")
                self._lock.wait(remaining)
        for channel in self._channels:
            if not channel.client.wait_for_server(timeout_sec=max(0.1, deadline - time.monotonic())):
                raise RobotError(f"no {channel.ros_name} action server in {timeout:.0f} s; {hint}")

    # --- Robot -----------------------------------------------------------------------------

    @property
    def agent(self) -> AgentSpec:
        return self._agent

    @property
    def cartesian(self) -> _Channel[CartesianGoal, CartesianFeedback, Pose]:
        return self._cartesian

    @property
    def gripper(self) -> _Channel[GripperGoal, GripperFeedback, str]:
        return self._gripper

    @property
    def perception(self) -> _Channel[PerceptionGoal, None, PerceivedObject]:
        return self._perception

    def objects(self) -> tuple[ObjectSpec, ...]:
        return self._objects

    def observe(self) -> Observation:
        """The latest state the topics told (stale, not raised, while the node is gone: see ``alive``)."""
        with self._lock:
            observation = self._observation_now()
        if observation is None:
            raise RobotError(f"no observation from {self.namespace or '/'} yet")
        return observation

    def subscribe(self, callback: Callable[[Observation], None]) -> Callable[[], None]:
        with self._lock:
            key = next(self._subscriber_ids)
            self._subscribers[key] = callback

        def unsubscribe() -> None:
            with self._lock:
                self._subscribers.pop(key, None)

        return unsubscribe

    def stop(self) -> None:
        """Cancel every goal of this client (ROS cancel), ask the node to stop whatever else runs
        (NS/stop) and wait, briefly, for the goals' results. Never raises: a robot that is gone has
        stopped, and the reason shows on the goals."""
        from std_srvs.srv import Trigger

        handles = [handle for channel in self._channels for handle in channel.handles()]
        for handle in handles:
            handle.cancel()
        if not self.closed and self.alive() and self._stop.service_is_ready():
            try:
                self._call(self._stop, Trigger.Request(), 2.0)
            except RobotError as exc:
                log.warning("stop: %s", exc)
        deadline = time.monotonic() + 2.0
        for handle in handles:
            handle.result(max(0.0, deadline - time.monotonic()))

    def snapshot(self) -> Ros2Snapshot:
        from instructo_interfaces.srv import Snapshot

        response = self._call(self._snapshot, Snapshot.Request(), 10.0)
        if not response.success:
            raise RobotError(response.reason or "the node took no snapshot")
        return Ros2Snapshot(int(response.id), self._convert.seconds(response.stamp), self.namespace)

    def encode_snapshot(self, snapshot: Ros2Snapshot) -> bytes:
        """The snapshot's reference as bytes: the node keeps the state, so the bytes restore it only while
        that node still holds the snapshot (a restarted node refuses them, with its reason)."""
        if not isinstance(snapshot, Ros2Snapshot):
            raise RobotError(f"encode_snapshot takes a snapshot from this Ros2Robot's snapshot(), not {snapshot!r}")
        reference = {"ros2_snapshot": snapshot.id, "time": snapshot.time, "namespace": snapshot.namespace}
        return json.dumps(reference).encode()

    def decode_snapshot(self, data: bytes) -> Ros2Snapshot:
        try:
            fields = json.loads(data)
            snapshot = Ros2Snapshot(int(fields["ros2_snapshot"]), float(fields["time"]), str(fields["namespace"]))
        except (ValueError, KeyError, TypeError) as exc:
            raise RobotError(f"these bytes are not a ROS 2 snapshot reference ({exc})") from None
        if snapshot.namespace != self.namespace:
            raise RobotError(f"that snapshot is of the robot at {snapshot.namespace}, not {self.namespace}")
        return snapshot

    def restore(self, snapshot: Ros2Snapshot) -> None:
        """Return to ``snapshot`` (kept by the node); waits until the topics show the restored state."""
        from instructo_interfaces.srv import Restore

        if not isinstance(snapshot, Ros2Snapshot) or snapshot.namespace != self.namespace:
            raise RobotError(f"restore takes a snapshot from this Ros2Robot's snapshot(), not {snapshot!r}")
        response = self._call(self._restore, Restore.Request(id=snapshot.id), 10.0)
        if not response.success:
            raise RobotError(response.reason or f"the node did not restore snapshot {snapshot.id}")
        stamp = self._convert.nanoseconds(response.stamp)
        deadline = time.monotonic() + self.fresh_timeout
        with self._lock:
            while not self._assembler.caught_up(stamp, exact=True) and time.monotonic() < deadline:
                self._lock.wait(max(0.0, deadline - time.monotonic()))

    def camera_frame(self, timeout: float = 2.0) -> CameraFrame:
        """A frame that shows the state at the time of the call: the latest image if it was taken at or
        after the latest observation, else the next one (up to ``timeout``; then the latest there is).
        A node with NS/camera/capture is asked for that image at once."""
        from std_srvs.srv import Trigger

        deadline = time.monotonic() + timeout
        with self._lock:
            generation = self._assembler.generation
            since = self._assembler.stamps.get("objects", 0) * 1e-9
            count = self._images
            fresh = self._image is not None and self._image[2] == generation and self._image[1] >= since - 1e-9
        if not fresh and self._capture.service_is_ready():
            try:
                self._call(self._capture, Trigger.Request(), timeout)
            except RobotError as exc:
                log.warning("camera capture: %s", exc)
        with self._lock:
            while True:
                image = self._image
                # taken at or after the state of the call; an image of a later stamp but from an
                # earlier generation shows the state before a restore
                if (
                    image is not None
                    and image[1] >= since - 1e-9
                    and (image[2] == generation or self._images > count or image[1] <= since + 1e-9)
                ):
                    break
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    if image is None:
                        raise RobotError(f"no camera image from {self.namespace or '/'}/camera/color/image_raw")
                    break
                self._lock.wait(remaining)
        return self._convert.frame_from_image_msg(image[0])

    def close(self) -> None:
        """End the connection: goals still running here end ABORTED; the robot's node is left alone."""
        if self.closed:
            return
        self.closed = True
        for channel in getattr(self, "_channels", ()):
            for handle in channel.handles():
                channel.finish(handle, ActionResult(GoalStatus.ABORTED, "the ROS 2 connection was closed"))
        executor = getattr(self, "_executor", None)
        if executor is not None:
            executor.shutdown(timeout_sec=2.0)
            self._spinner.join(2.0)
        for channel in getattr(self, "_channels", ()):
            channel.client.destroy()
        self._node.destroy_node()
        self._context.try_shutdown()
        self._outbox.put(None)
        delivery = getattr(self, "_delivery", None)
        if delivery is not None and delivery.is_alive():
            delivery.join(2.0)

    # --- beyond Robot ----------------------------------------------------------------------

    def alive(self) -> bool:
        """True while the robot's node is heard from (any observation topic within ``liveness_timeout``)."""
        with self._lock:
            return self._assembler.silent_for(time.monotonic()) < self.liveness_timeout

    def time(self) -> float:
        """The robot clock of the latest observation, s."""
        with self._lock:
            return self._assembler.stamps.get("objects", 0) * 1e-9

    # --- ROS callbacks (the executor thread) -----------------------------------------------

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # the context shut down
            log.debug("the executor stopped", exc_info=True)

    def _on_state(self, kind: str) -> Callable[[Any], None]:
        def callback(message: Any) -> None:
            stamp = self._convert.nanoseconds(message.header.stamp)
            with self._lock:
                if self._assembler.update(kind, message, stamp, time.monotonic()):
                    self._deliver_ready()
                self._lock.notify_all()

        return callback

    def _deliver_ready(self) -> None:
        """Hand the complete observation to the delivery thread (lock held)."""
        self._assembler.delivered()
        observation = self._observation_now()
        if observation is not None and self._subscribers:
            self._outbox.put(observation)

    def _observation_now(self) -> Observation | None:
        """The Observation of the latest messages, built once per set of stamps (lock held)."""
        assembler = self._assembler
        if not assembler.complete:
            return None
        if assembler.version != self._observation_version:
            self._observation_version = assembler.version
            try:
                self._observation = self._convert.observation_from_msgs(
                    *assembler.latest(), self._agent_or_none(), time.time()
                )
            except ValueError:
                log.warning("a bad observation from %s", self.namespace, exc_info=True)
        return self._observation

    def _agent_or_none(self) -> AgentSpec:
        agent = getattr(self, "_agent", None)
        return agent if agent is not None else AgentSpec("unknown", ())

    def _on_image(self, message: Any) -> None:
        with self._lock:
            self._image = (message, self._convert.seconds(message.header.stamp), self._assembler.generation)
            self._images += 1
            self._lock.notify_all()

    def _finish_when_fresh(
        self, channel: _Channel[Any, Any, Any], handle: Ros2GoalHandle[Any, Any], result: ActionResult[Any], stamp: int
    ) -> None:
        with self._lock:
            if not self._assembler.caught_up(stamp):
                self._fresh.append(_Fresh(channel, handle, result, stamp, time.monotonic() + self.fresh_timeout))
                return
        channel.finish(handle, result)

    def _watch(self) -> None:
        """Every _WATCH_PERIOD: late observations, results waiting for fresh topics, a node gone quiet."""
        now = time.monotonic()
        done: list[_Fresh] = []
        with self._lock:
            if self._assembler.ready(now):
                self._deliver_ready()
            keep: list[_Fresh] = []
            for fresh in self._fresh:
                (done if self._assembler.caught_up(fresh.stamp) or now >= fresh.deadline else keep).append(fresh)
            self._fresh = keep
            silent = self._assembler.silent_for(now)
        for fresh in done:
            fresh.channel.finish(fresh.handle, fresh.result)
        if silent < self.liveness_timeout:
            for channel in self._channels:
                for handle in channel.handles():
                    if handle.ros_handle is None and now - handle.sent_at > 2 * self.connect_timeout:
                        channel.finish(
                            handle, ActionResult(GoalStatus.ABORTED, f"{channel.ros_name} did not answer the goal")
                        )
            return
        for channel in self._channels:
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

    # --- helpers ---------------------------------------------------------------------------

    def _call(self, client: Any, request: Any, timeout: float) -> Any:
        """A service call from any thread but the executor's; RobotError on timeout."""
        if self.closed:
            raise RobotError("the ROS 2 connection is closed")
        if not client.service_is_ready() and not client.wait_for_service(
            timeout_sec=min(timeout, self.connect_timeout)
        ):
            raise RobotError(f"no {client.srv_name} service: the robot at {self.namespace or '/'} is not answering")
        event = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: event.set())
        if not event.wait(timeout):
            client.remove_pending_request(future)
            raise RobotError(f"{client.srv_name} did not answer within {timeout:.0f} s")
        try:
            return future.result()
        except Exception as exc:
            raise RobotError(f"{client.srv_name} failed: {exc}") from exc

    def _deliver(self) -> None:
        while True:
            observation = self._outbox.get()
            if observation is None:
                return
            with self._lock:
                callbacks = list(self._subscribers.values())
            for callback in callbacks:
                try:
                    callback(observation)
                except Exception:
                    log.exception("an observation subscriber failed")
