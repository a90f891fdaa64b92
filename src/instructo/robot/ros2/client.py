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

    state topics ─► StateTopics (topics.py) ──► ObservationFanOut (robot/fanout.py) ─► subscribers
                         │      ▲ results wait there for fresh topics
                         ▼      │
    action results ─► ActionChannel (channel.py) ─► goal handles ◄── Liveness (liveness.py) aborts
    camera image ───► LatestImage (image.py) ─► camera_frame()         when the node goes quiet
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from instructo.errors import RobotError
from instructo.geometry import Pose
from instructo.robot.fanout import ObservationFanOut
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
from instructo.robot.ros2.channel import ActionChannel, ChannelLink, Ros2GoalHandle
from instructo.robot.ros2.env import normalize_namespace, prepare_environment, require_ros2
from instructo.robot.ros2.image import CameraImage, LatestImage
from instructo.robot.ros2.liveness import Liveness
from instructo.robot.ros2.topics import StateTopics

__all__ = ["RemoteScene", "Ros2GoalHandle", "Ros2Robot", "Ros2Snapshot"]

log = logging.getLogger(__name__)

_client_ids = itertools.count(1)
_WATCH_PERIOD = 0.02  # s: the watch timer's period (liveness, freshness, late observations)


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


class Ros2Robot:
    """A robot behind ROS 2 under ``namespace`` (e.g. ``/panda``); implements ``Robot``.

    Connects at once: waits up to ``timeout`` seconds for the node's describe service and a first
    observation, else raises RobotError. ``domain_id``: the ROS domain (default: ``ROS_DOMAIN_ID``).

    Its parts, each with its own lock, are all built before any thread starts; which thread touches what:

    - the spin thread (``instructo-ros2NS``, the executor) runs every ROS callback: state messages
      go to ``StateTopics.update`` and ``Liveness.heard``, and a complete observation to the fan-out;
      images to ``LatestImage.put``; goal feedback, acceptance and results to their ``ActionChannel``.
      The watch timer (every 20 ms) runs here too, so observations are published from this one
      thread, in order: ``StateTopics.late`` and ``sweep`` (settled observations; results whose
      topics caught up, or whose ``fresh_timeout`` ran out), then ``Liveness.check``. Goal handles
      complete on this thread, so the controller's done callbacks run here: keep them short.
    - the delivery thread (``instructo-ros2-observations``, the ``ObservationFanOut``) calls the
      ``subscribe`` callbacks (the controller's world model among them).
    - caller threads (the controller's tick thread, the session's, a test's) call ``send_goal``,
      ``cancel``, ``observe``, ``camera_frame``, ``stop``, ``snapshot``/``restore``, ``alive`` and
      ``time``: they read the parts under the parts' locks and wait on service futures that the
      spin thread completes. A goal sent while the node is away travels from a helper thread
      (``instructo-ros2-send``) that gives up after ``connect_timeout``.
    - ``agent``, ``scene`` and the object specs are set once while connecting, before the
      constructor returns; ``close()`` may come from any thread but the spin thread.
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

        from instructo.robot.ros2 import convert

        self.namespace = normalize_namespace(namespace)
        self.liveness_timeout = liveness_timeout
        self.connect_timeout = connect_timeout
        self.fresh_timeout = fresh_timeout
        self._convert = convert
        self._closed = threading.Event()
        self._fanout = ObservationFanOut("instructo-ros2-observations")
        self._topics = StateTopics(self.namespace, convert.observation_from_msgs, fresh_timeout)
        self._liveness = Liveness(self.namespace, liveness_timeout, connect_timeout)
        self._image = LatestImage()
        self._context = Context()
        rclpy.init(context=self._context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node(f"instructo_client_{os.getpid()}_{next(_client_ids)}", context=self._context)
        try:
            self._set_up_ros()
            self._executor = SingleThreadedExecutor(context=self._context)
            self._executor.add_node(self._node)
            # every part is built: now the threads
            self._fanout.start()
            self._spinner = threading.Thread(target=self._spin, name=f"instructo-ros2{self.namespace}", daemon=True)
            self._spinner.start()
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

    @property
    def closed(self) -> bool:
        return self._closed.is_set()

    # --- set-up (before any thread) --------------------------------------------------------

    def _set_up_ros(self) -> None:
        from geometry_msgs.msg import PoseStamped
        from instructo_interfaces.action import Locate, MoveTip, Suction
        from instructo_interfaces.msg import ObjectStates, Vacuum
        from instructo_interfaces.srv import Describe, Restore, Snapshot
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image, JointState
        from std_srvs.srv import Trigger

        convert = self._convert
        ns, node = self.namespace, self._node
        link = ChannelLink(
            node, ns, self.connect_timeout, self._closed, self._liveness.alive, self._topics.when_caught_up
        )
        self._cartesian: ActionChannel[CartesianGoal, CartesianFeedback, Pose] = ActionChannel(
            link,
            "cartesian",
            "move_tip",
            MoveTip,
            convert.cartesian_goal_to_msg,
            convert.cartesian_feedback_from_msg,
            lambda msg, _goal: convert.cartesian_result_from_msg(msg),
        )
        self._gripper: ActionChannel[GripperGoal, GripperFeedback, str] = ActionChannel(
            link,
            "gripper",
            "suction",
            Suction,
            convert.gripper_goal_to_msg,
            convert.gripper_feedback_from_msg,
            lambda msg, _goal: convert.gripper_result_from_msg(msg),
        )
        self._perception: ActionChannel[PerceptionGoal, None, PerceivedObject] = ActionChannel(
            link,
            "perception",
            "locate",
            Locate,
            convert.perception_goal_to_msg,
            None,
            lambda msg, goal: convert.perception_result_from_msg(msg, goal.object_name),
        )
        self._channels: tuple[ActionChannel[Any, Any, Any], ...] = (self._cartesian, self._gripper, self._perception)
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
        self._topics.set_agent(self._agent)  # rebuild with the agent's joint order
        if self._topics.wait_observation(deadline) is None:
            raise RobotError(f"no observation from {self.namespace or '/'} in {timeout:.0f} s; {hint}")
        for channel in self._channels:
            if not channel.client.wait_for_server(timeout_sec=max(0.1, deadline - time.monotonic())):
                raise RobotError(f"no {channel.ros_name} action server in {timeout:.0f} s; {hint}")

    # --- Robot -----------------------------------------------------------------------------

    @property
    def agent(self) -> AgentSpec:
        return self._agent

    @property
    def cartesian(self) -> ActionChannel[CartesianGoal, CartesianFeedback, Pose]:
        return self._cartesian

    @property
    def gripper(self) -> ActionChannel[GripperGoal, GripperFeedback, str]:
        return self._gripper

    @property
    def perception(self) -> ActionChannel[PerceptionGoal, None, PerceivedObject]:
        return self._perception

    def objects(self) -> tuple[ObjectSpec, ...]:
        return self._objects

    def observe(self) -> Observation:
        """The latest state the topics told (stale, not raised, while the node is gone: see ``alive``)."""
        observation = self._topics.observation()
        if observation is None:
            raise RobotError(f"no observation from {self.namespace or '/'} yet")
        return observation

    def subscribe(self, callback: Callable[[Observation], None]) -> Callable[[], None]:
        return self._fanout.subscribe(callback)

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
        self._topics.wait_caught_up(self._convert.nanoseconds(response.stamp), time.monotonic() + self.fresh_timeout)

    def camera_frame(self, timeout: float = 2.0) -> CameraFrame:
        """A frame that shows the state at the time of the call: the latest image if it was taken at or
        after the latest observation, else the next one (up to ``timeout``; then the latest there is).
        A node with NS/camera/capture is asked for that image at once."""
        from std_srvs.srv import Trigger

        deadline = time.monotonic() + timeout
        generation, since = self._topics.clock()
        image, count = self._image.latest()
        fresh = image is not None and image.generation == generation and image.stamp >= since - 1e-9
        if not fresh and self._capture.service_is_ready():
            try:
                self._call(self._capture, Trigger.Request(), timeout)
            except RobotError as exc:
                log.warning("camera capture: %s", exc)
        image = self._image.wait_for_state(since, generation, count, deadline)
        if image is None:
            raise RobotError(f"no camera image from {self.namespace or '/'}/camera/color/image_raw")
        return self._convert.frame_from_image_msg(image.message)

    def close(self) -> None:
        """End the connection: goals still running here end ABORTED; the robot's node is left alone."""
        if self.closed:
            return
        self._closed.set()
        for channel in getattr(self, "_channels", ()):
            for handle in channel.handles():
                channel.finish(handle, ActionResult(GoalStatus.ABORTED, "the ROS 2 connection was closed"))
        executor = getattr(self, "_executor", None)
        if executor is not None:
            executor.shutdown(timeout_sec=2.0)
            spinner = getattr(self, "_spinner", None)
            if spinner is not None:
                spinner.join(2.0)
        for channel in getattr(self, "_channels", ()):
            channel.client.destroy()
        self._node.destroy_node()
        self._context.try_shutdown()
        self._fanout.close(2.0)

    # --- beyond Robot ----------------------------------------------------------------------

    def alive(self) -> bool:
        """True while the robot's node is heard from (any observation topic within ``liveness_timeout``)."""
        return self._liveness.alive()

    def time(self) -> float:
        """The robot clock of the latest observation, s."""
        return self._topics.clock()[1]

    # --- the spin thread -------------------------------------------------------------------

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # the context shut down
            log.debug("the executor stopped", exc_info=True)

    def _on_state(self, kind: str) -> Callable[[Any], None]:
        def callback(message: Any) -> None:
            now = time.monotonic()
            self._liveness.heard(now)
            observation = self._topics.update(kind, message, self._convert.nanoseconds(message.header.stamp), now)
            if observation is not None:
                self._fanout.publish(observation)
            self._topics.sweep(now)  # results waiting for this state complete now, not at the next _watch

        return callback

    def _on_image(self, message: Any) -> None:
        generation, _ = self._topics.clock()
        self._image.put(CameraImage(message, self._convert.seconds(message.header.stamp), generation))

    def _watch(self) -> None:
        """Every _WATCH_PERIOD: late observations, results whose wait for fresh topics timed out (or that
        an observation completed by time alone let through), a node gone quiet."""
        now = time.monotonic()
        observation = self._topics.late(now)
        if observation is not None:
            self._fanout.publish(observation)
        self._topics.sweep(now)
        self._liveness.check(self._channels, now)

    # --- helpers ---------------------------------------------------------------------------

    def _call(self, client: Any, request: Any, timeout: float) -> Any:
        """A service call from any thread but the spin thread; RobotError on timeout."""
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
