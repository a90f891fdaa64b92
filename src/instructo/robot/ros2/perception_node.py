"""``PerceptionNode``: the contract's ``locate`` action (and ``objects``) served from a camera's topics.

Under the node's namespace NS (topic names relative to it unless they start with ``/``):

    subscribes  camera/color/image_raw (rgb8 or bgr8), camera/aligned_depth_to_color/image_raw (16UC1 mm
                or 32FC1 m, aligned to color), camera/color/camera_info: what ``realsense2_camera`` publishes
                with ``align_depth.enable:=true`` (names: ``CameraTopics``); NS/vacuum and NS/tip_pose from
                the robot's own driver, to follow the object it holds
    actions     NS/locate (Locate): the estimator of ``instructo.perception`` (``CameraPerceiver``) on the
                mean of ``frames`` frames received after the goal came (``average_frames``, as the
                RealSense temporal filter does for a still scene), each reading's expected error from
                ``depth_noise`` (the stereo camera's model: the estimator's tolerances follow from it)
    topics      NS/objects (ObjectStates) at ``objects_rate`` Hz, unless ``publish_objects`` is off (beside
                ``instructo ros2-twin``, which publishes its own): every object's latest pose, stamped with
                the newest stamp heard (the robot's tip_pose or vacuum, or the camera's frames)

When NS/camera/capture (std_srvs/Trigger) is served (the twin's node renders its camera only on a
change or when asked), a goal asks for a frame first; a real camera streams and needs no asking.

Threads: a multi-threaded executor; the messages land in ``FrameSync`` and the ``CameraPerceiver``
(each with a lock of its own), while a goal's callback waits for its frames and runs the estimator on
an executor thread of its own (its callback group is reentrant).
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from instructo_interfaces.action import Locate
from instructo_interfaces.msg import ObjectState as ObjectStateMsg
from instructo_interfaces.msg import ObjectStates, Vacuum
from rclpy.action.server import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Trigger

from instructo.perception import RgbdFrame, StereoDepthNoise, average_frames
from instructo.robot.interface import ActionResult, GoalStatus, PerceivedObject
from instructo.robot.ros2 import convert
from instructo.robot.ros2.perceiver import CameraPerceiver
from instructo.robot.ros2.rgbd import FrameSync, SyncedFrame
from instructo.robot.ros2.spinning import spin_until_stopped

__all__ = ["CameraTopics", "PerceptionNode"]

log = logging.getLogger(__name__)

_STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
QOS = {
    "reliable": QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE),
    "best_effort": qos_profile_sensor_data,
}


@dataclass(frozen=True)
class CameraTopics:
    """The camera's topic names (relative to the node's namespace unless absolute): realsense2_camera's
    with ``align_depth.enable:=true``, under the namespace its launch file was given."""

    color: str = "camera/color/image_raw"
    depth: str = "camera/aligned_depth_to_color/image_raw"
    info: str = "camera/color/camera_info"
    capture: str = "camera/capture"  # asked for a frame when served (the twin's node)
    # "reliable" (realsense2_camera's default, SYSTEM_DEFAULT) or "best_effort" (a driver started with
    # *_qos:=SENSOR_DATA: a reliable subscriber hears nothing from a best-effort publisher). Best effort
    # lost most of the twin's 1-2 MB images, sent in bursts of four.
    qos: str = "reliable"

    def __post_init__(self) -> None:
        if self.qos not in QOS:
            raise ValueError(f"unknown camera QoS {self.qos!r}; known: {', '.join(QOS)}")


class PerceptionNode:
    """Serves NS/locate (and publishes NS/objects) from a camera's topics; X_WC is the camera's pose in W
    (4 x 4, from the scene's camera entry or its calibration). ``spin()`` serves until ``close()``."""

    def __init__(
        self,
        perceiver: CameraPerceiver,
        X_WC: np.ndarray,
        namespace: str,
        context: Context,
        *,
        topics: CameraTopics | None = None,
        frames: int = 1,
        frame_timeout: float = 3.0,
        first_frame_timeout: float = 15.0,
        depth_noise: StereoDepthNoise | None = None,
        publish_objects: bool = True,
        objects_rate: float = 10.0,
        name: str = "instructo_perception",
    ) -> None:
        if frames < 1:
            raise ValueError(f"frames must be at least 1, got {frames}")
        self.perceiver = perceiver
        self.X_WC = np.asarray(X_WC, dtype=float)
        self.topics = topics or CameraTopics()
        self.frames = frames
        self.frame_timeout = frame_timeout
        self.first_frame_timeout = first_frame_timeout
        self.depth_noise = depth_noise
        self.context = context
        self.node = rclpy.create_node(name, namespace=namespace or "/", context=context)
        self.namespace = self.node.get_namespace()
        self.sync = FrameSync(keep=max(8, 2 * frames))  # a goal's frames must all fit
        self._closing = threading.Event()
        self._state_lock = threading.Lock()
        self._held: str | None = None
        self._stamp = 0  # ns: the newest stamp heard (robot state or camera)

        inputs = MutuallyExclusiveCallbackGroup()
        goals = ReentrantCallbackGroup()
        sub = self.node.create_subscription
        t = self.topics
        qos = QOS[t.qos]
        self._subscriptions = [
            sub(Image, t.color, self._on_camera("color"), qos, callback_group=inputs),
            sub(Image, t.depth, self._on_camera("depth"), qos, callback_group=inputs),
            sub(CameraInfo, t.info, self._on_camera("info"), qos, callback_group=inputs),
            sub(Vacuum, "vacuum", self._on_vacuum, _STATE_QOS, callback_group=inputs),
            sub(PoseStamped, "tip_pose", self._on_tip, _STATE_QOS, callback_group=inputs),
        ]
        self._capture: Any = self.node.create_client(Trigger, t.capture, callback_group=goals)
        self._server = ActionServer(
            self.node,
            Locate,
            "locate",
            execute_callback=self._execute,
            goal_callback=lambda _request: GoalResponse.ACCEPT,
            cancel_callback=lambda _goal: CancelResponse.ACCEPT,
            callback_group=goals,
        )
        self._objects = self.node.create_publisher(ObjectStates, "objects", _STATE_QOS) if publish_objects else None
        self._timer = (
            self.node.create_timer(1.0 / objects_rate, self._publish_objects, callback_group=inputs)
            if publish_objects and objects_rate > 0
            else None
        )

    # --- life ------------------------------------------------------------------------------

    def spin(self, stop: threading.Event | None = None) -> None:
        """Serve until ``stop`` is set, ``close()`` is called or the context shuts down."""
        executor = MultiThreadedExecutor(num_threads=3, context=self.context)
        executor.add_node(self.node)
        try:
            spin_until_stopped(executor, self._closing, stop, "instructo-perception")
        finally:
            if self._timer is not None:
                self.node.destroy_timer(self._timer)
            self._server.destroy()
            self.node.destroy_node()

    def close(self) -> None:
        self._closing.set()

    # --- inputs ----------------------------------------------------------------------------

    def _on_camera(self, kind: str) -> Any:
        def on_message(msg: Any) -> None:
            stamp = convert.nanoseconds(msg.header.stamp)
            if self.sync.put(kind, msg, stamp) is not None:
                self._heard(stamp)
                if self.sync.count == 1:
                    log.info("the first camera frame: %d x %d (%s)", msg.width, msg.height, msg.encoding)

        return on_message

    def _on_vacuum(self, msg: Vacuum) -> None:
        held = msg.held_object or None
        with self._state_lock:
            self._held = held
        self.perceiver.grasp(held, None)
        self._heard(convert.nanoseconds(msg.header.stamp))

    def _on_tip(self, msg: PoseStamped) -> None:
        try:
            tip = convert.pose_from_msg(msg.pose)
        except ValueError:
            log.warning("a bad tip_pose", exc_info=True)
            return
        with self._state_lock:
            held = self._held
        self.perceiver.grasp(held, tip)
        self._heard(convert.nanoseconds(msg.header.stamp))

    def _heard(self, stamp: int) -> None:
        with self._state_lock:
            self._stamp = max(self._stamp, stamp)

    def _publish_objects(self) -> None:
        if self._objects is None or self._closing.is_set():
            return
        with self._state_lock:
            stamp = self._stamp
        if stamp == 0:
            return  # nothing heard yet: no clock to stamp with
        msg = ObjectStates(header=convert.header(stamp * 1e-9))
        msg.objects = [
            ObjectStateMsg(name=o.name, pose=convert.pose_to_msg(o.pose), held=o.held) for o in self.perceiver.objects()
        ]
        try:
            self._objects.publish(msg)
        except Exception:  # the node is being destroyed
            log.debug("could not publish objects", exc_info=True)

    # --- goals -----------------------------------------------------------------------------

    def _execute(self, ros_goal: Any) -> Locate.Result:
        came = time.monotonic()
        try:
            goal = convert.perception_goal_from_msg(ros_goal.request)
        except (ValueError, TypeError) as exc:
            return self._end(ros_goal, ActionResult(GoalStatus.REJECTED, f"bad goal: {exc}"), 0)
        early = self.perceiver.check(goal.object_name)
        if early is not None:
            return self._end(ros_goal, early, 0)
        synced = self._wait_for_frames(came)
        if len(synced) < self.frames or ros_goal.is_cancel_requested:
            if ros_goal.is_cancel_requested:
                return self._end(ros_goal, ActionResult(GoalStatus.PREEMPTED, "cancelled"), 0)
            return self._end(ros_goal, self._no_frames(len(synced), time.monotonic() - came), 0)
        try:
            frames = [self._frame(s) for s in synced]
        except ValueError as exc:
            reason = f"the camera's images cannot be used: {exc}"
            return self._end(ros_goal, ActionResult(GoalStatus.ABORTED, reason, None, "not_visible"), 0)
        try:
            frame = average_frames(frames)
        except ValueError as exc:  # the camera_info changed between them
            reason = f"the camera's frames cannot be averaged: {exc}"
            return self._end(ros_goal, ActionResult(GoalStatus.ABORTED, reason, None, "not_visible"), 0)
        result = self.perceiver.locate(goal.object_name, frame)
        return self._end(ros_goal, result, synced[-1].stamp)

    def _wait_for_frames(self, came: float) -> list[SyncedFrame]:
        """The frames received after ``came``; asks NS/camera/capture for one as soon as it is served (a
        service found late, under load, still is). Until the first frame ever, the wait is
        ``first_frame_timeout``: discovery between processes on a loaded machine took seconds."""
        timeout = self.frame_timeout if self.sync.count > 0 else max(self.frame_timeout, self.first_frame_timeout)
        deadline, asked = came + timeout, False
        while True:
            if not asked and self._capture.service_is_ready():
                self._capture.call_async(Trigger.Request())  # the twin's node: render one now
                asked = True
            step = min(deadline, time.monotonic() + 0.1)
            synced = self.sync.wait(self.frames, came, step)
            if len(synced) >= self.frames or time.monotonic() >= deadline or self._closing.is_set():
                return synced

    def _no_frames(self, got: int, waited: float) -> ActionResult[PerceivedObject]:
        what = self.sync.missing()
        t = self.topics
        names = ", ".join(self.node.resolve_topic_name(n) for n in (t.color, t.depth, t.info))
        detail = f" ({what})" if what else ""
        return ActionResult(
            GoalStatus.ABORTED,
            f"no camera frame within {waited:.1f} s: {got} of the {self.frames} needed{detail}; "
            f"is the camera driver publishing {names}?",
            None,
            "not_visible",
        )

    def _frame(self, synced: SyncedFrame) -> RgbdFrame:
        intrinsics = convert.intrinsics_from_camera_info(synced.info)
        color = convert.frame_from_image_msg(synced.color).image
        depth = convert.depth_from_image_msg(synced.depth)
        if color.shape[:2] != depth.shape or depth.shape != (intrinsics.height, intrinsics.width):
            raise ValueError(
                f"color {color.shape[1]} x {color.shape[0]}, depth {depth.shape[1]} x {depth.shape[0]} and "
                f"camera_info {intrinsics.width} x {intrinsics.height} must agree (is the depth aligned to color?)"
            )
        std = None if self.depth_noise is None else self.depth_noise.std_map(depth, intrinsics.fx)
        return RgbdFrame(color, depth, intrinsics, self.X_WC, synced.stamp * 1e-9, std)

    def _end(self, ros_goal: Any, result: ActionResult[PerceivedObject], stamp_ns: int) -> Locate.Result:
        message = convert.perception_result_to_msg(result, stamp_ns * 1e-9)
        convert.end_goal(ros_goal, result)
        return message

