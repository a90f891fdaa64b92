"""``RobotNode``: any ``Robot`` (the Drake twin is one) served as a ROS 2 node.

Under the node's namespace NS:

    actions   NS/move_tip (MoveTip), NS/suction (Suction), NS/locate (Locate)
    topics    NS/joint_states (sensor_msgs/JointState), NS/tip_pose (geometry_msgs/PoseStamped),
              NS/vacuum (Vacuum), NS/objects (ObjectStates): one observation, one stamp (the robot clock),
              published in that order, at every observation of the robot and again at ``heartbeat_rate``
              (wall clock) so that clients can tell the node is alive while the robot stands still;
              NS/camera/color/{image_raw,camera_info}, NS/camera/depth/{image_raw,camera_info}
              (rgb8, 32FC1 in m; optical frame ``workspace_camera``: z out of the lens, x right, y down)
              and NS/camera/pose (X_W,camera), at most ``camera_rate`` Hz and only when the scene changed
              (the twin renders on the CPU: each image slows its simulation), and at once on request
    services  NS/describe (Describe), NS/snapshot (Snapshot), NS/restore (Restore), NS/stop and
              NS/camera/capture (std_srvs/Trigger: publish the camera's images now)

Goals: ROS accepts every goal (its goal response has no room for a reason); a goal the robot refuses
ends ABORTED with ``status = REJECTED`` and the reason in the result. A goal cancelled by its client
ends CANCELED (status PREEMPTED); one ended by ``NS/stop``, a restore or the node shutting down ends
ABORTED with status PREEMPTED and the reason.
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import rclpy
from geometry_msgs.msg import PoseStamped
from instructo_interfaces.action import Locate, MoveTip, Suction
from instructo_interfaces.msg import ObjectStates, Vacuum
from instructo_interfaces.srv import Describe, Restore, Snapshot
from rclpy.action.server import ActionServer, CancelResponse, GoalResponse
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_srvs.srv import Trigger

from instructo.errors import InstructoError
from instructo.geometry import Pose
from instructo.perception.frame import CameraIntrinsics
from instructo.robot.interface import ActionResult, GoalStatus, Observation, Robot
from instructo.robot.ros2 import convert

__all__ = ["RobotNode"]

log = logging.getLogger(__name__)

CAMERA_FRAME = "workspace_camera"
_FEEDBACK_PERIOD = 0.02  # s: an executing goal's feedback is forwarded at most this often
# s a finished goal's result stays with its server (rclpy's default: 10). Every status message lists
# every goal kept, and every client decodes each one in Python: at 10 s a client of back-to-back
# goals spent about 5 ms a message on ~100 entries. Clients ask for the result as the goal is
# accepted, before it ends, so a result is fetched long before this.
_RESULT_KEPT_S = 2
_STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
_LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass(frozen=True)
class _Action:
    """How one of the robot's action servers maps onto a ROS action."""

    name: str  # ROS action name, relative to the namespace
    server: str  # the Robot's attribute: cartesian, gripper, perception
    type: Any
    goal_from_msg: Callable[[Any], Any]
    feedback_to_msg: Callable[[Any], Any] | None


@dataclass
class _Run:
    """One goal running on the robot."""

    action: _Action
    ros_goal: Any
    handle: Any  # the robot's goal handle
    done: Future[bool]
    sent: Any = None  # the last feedback forwarded
    ended_at: float | None = None  # robot clock when the robot ended it


_ACTIONS = (
    _Action("move_tip", "cartesian", MoveTip, convert.cartesian_goal_from_msg, convert.cartesian_feedback_to_msg),
    _Action("suction", "gripper", Suction, convert.gripper_goal_from_msg, convert.gripper_feedback_to_msg),
    _Action("locate", "perception", Locate, convert.perception_goal_from_msg, None),
)


class RobotNode:
    """A ROS 2 node serving ``robot``'s actions, observations, camera and snapshots under ``namespace``.

    ``locate=False``: no NS/locate server (``instructo perception-node`` serves it from the camera's
    topics, as on a real cell). The node lives in ``context`` (initialised by the caller); ``spin()``
    runs it on a thread pool until ``close()``. Closing ends running goals (PREEMPTED, "the robot's
    node shut down") and destroys the node; the robot stays the caller's to close.
    """

    def __init__(
        self,
        robot: Robot,
        namespace: str,
        context: Context,
        *,
        name: str = "instructo_robot",
        camera_rate: float = 1.0,
        heartbeat_rate: float = 5.0,
        keep_snapshots: int = 64,
        locate: bool = True,
    ) -> None:
        self.robot = robot
        self.context = context
        self.node = rclpy.create_node(name, namespace=namespace or "/", context=context)
        self.namespace = self.node.get_namespace()
        self._closing = threading.Event()
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()  # one observation's four messages go out together
        self._running: dict[bytes, _Run] = {}  # ROS goal id -> the goal on the robot
        self._snapshots: OrderedDict[int, Any] = OrderedDict()
        self._keep_snapshots = keep_snapshots
        self._next_snapshot = secrets.randbelow(1 << 30) + 1  # ids of a restarted node do not repeat
        self._latest: Observation | None = None
        self._generation = 0  # observations published (not counting heartbeats)
        self._rendered = [-1, -1]  # the generation the last color and depth images showed
        self._render_lock = threading.Lock()
        self._agent = robot.agent

        self._woken: list[bytes] = []  # goals the robot ended, for the executor to finish
        self._wake = self.node.create_guard_condition(self._on_wake)
        self._servers = [
            ActionServer(
                self.node,
                action.type,
                action.name,
                execute_callback=self._executor_for(action),
                goal_callback=lambda _request: GoalResponse.ACCEPT,
                cancel_callback=self._cancel,
                result_timeout=_RESULT_KEPT_S,
            )
            for action in _ACTIONS
            if locate or action.name != "locate"
        ]
        pub = self.node.create_publisher
        self._joints = pub(JointState, "joint_states", _STATE_QOS)
        self._tip = pub(PoseStamped, "tip_pose", _STATE_QOS)
        self._vacuum = pub(Vacuum, "vacuum", _STATE_QOS)
        self._objects = pub(ObjectStates, "objects", _STATE_QOS)
        self._color = pub(Image, "camera/color/image_raw", _LATCHED_QOS)
        self._color_info = pub(CameraInfo, "camera/color/camera_info", _LATCHED_QOS)
        self._depth = pub(Image, "camera/depth/image_raw", _LATCHED_QOS)
        self._depth_info = pub(CameraInfo, "camera/depth/camera_info", _LATCHED_QOS)
        self._camera_pose = pub(PoseStamped, "camera/pose", _LATCHED_QOS)
        self._services = [
            self.node.create_service(Describe, "describe", self._describe),
            self.node.create_service(Snapshot, "snapshot", self._snapshot),
            self.node.create_service(Restore, "restore", self._restore),
            self.node.create_service(Trigger, "stop", self._stop),
            self.node.create_service(Trigger, "camera/capture", self._capture),
        ]
        self._camera = _camera_model(robot)
        self._intrinsics: CameraIntrinsics | None = None  # the camera thread's, under _render_lock
        self._publish_camera_pose()
        self._publish(robot.observe())
        self._unsubscribe = robot.subscribe(self._publish)
        self._heartbeat_timer = self.node.create_timer(1.0 / heartbeat_rate, self._heartbeat)
        self._feedback_timer = self.node.create_timer(_FEEDBACK_PERIOD, self._feedback_tick)
        self._feedback_timer.cancel()  # runs only while goals do
        self._camera_period = 1.0 / camera_rate if camera_rate > 0 else None
        self._camera_thread = threading.Thread(target=self._camera_loop, name="instructo-ros2-camera", daemon=True)

    # --- life ------------------------------------------------------------------------------

    def spin(self, stop: threading.Event | None = None) -> None:
        """Serve until ``stop`` is set, ``close()`` is called or the context shuts down. One executor
        thread runs every ROS callback (goals are coroutines: none blocks it for long); the camera
        renders on a thread of its own."""
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self.node)
        thread = threading.Thread(target=self._spin, args=(executor,), name="instructo-ros2-node", daemon=True)
        thread.start()
        if self._camera_period is not None:
            self._camera_thread.start()
        try:
            while thread.is_alive() and not self._closing.is_set() and not (stop is not None and stop.is_set()):
                thread.join(0.2)
        finally:
            self._shutdown(executor, thread)

    def close(self) -> None:
        """Ask ``spin()`` to return (from any thread, a signal handler included)."""
        self._closing.set()

    def _spin(self, executor: SingleThreadedExecutor) -> None:
        try:
            executor.spin()
        except Exception:  # the context shut down under us (ExternalShutdownException and kin)
            log.debug("the executor stopped", exc_info=True)

    def _shutdown(self, executor: SingleThreadedExecutor, thread: threading.Thread) -> None:
        """Goals end first (their results still reach the clients), then the executor, the servers
        and the node, in that order (else rclpy may abort the process on exit)."""
        self._closing.set()
        self._unsubscribe()
        with self._lock:
            running = bool(self._running)
        if running:
            try:
                self.robot.stop()
            except InstructoError:
                log.warning("could not stop the robot's goals", exc_info=True)
            deadline = time.monotonic() + 1.0
            while time.monotonic() < deadline:
                with self._lock:
                    if not self._running:
                        break
                time.sleep(0.01)
            time.sleep(0.1)  # let the last results leave
        if self._camera_thread.is_alive():
            self._camera_thread.join(2.0)
        executor.shutdown(timeout_sec=2.0)
        thread.join(2.0)
        for timer in (self._heartbeat_timer, self._feedback_timer):
            self.node.destroy_timer(timer)
        for server in self._servers:
            server.destroy()
        self.node.destroy_node()

    # --- goals -----------------------------------------------------------------------------

    def _executor_for(self, action: _Action) -> Callable[[Any], Any]:
        async def execute(ros_goal: Any) -> Any:
            return await self._execute(action, ros_goal)

        return execute

    async def _execute(self, action: _Action, ros_goal: Any) -> Any:
        """Run one goal on the robot to its end (a coroutine on the executor: it waits without a thread)."""
        try:
            goal = action.goal_from_msg(ros_goal.request)
        except (ValueError, TypeError) as exc:
            return self._end(action, ros_goal, ActionResult(GoalStatus.REJECTED, f"bad goal: {exc}"))
        if self._closing.is_set():
            return self._end(action, ros_goal, ActionResult(GoalStatus.REJECTED, "the robot's node is shutting down"))
        run = _Run(action, ros_goal, getattr(self.robot, action.server).send_goal(goal), Future())
        key = bytes(ros_goal.goal_id.uuid)
        with self._lock:
            self._running[key] = run
        if ros_goal.is_cancel_requested:
            run.handle.cancel()
        self._feedback_timer.reset()
        run.handle.add_done_callback(lambda _result: self._goal_done(key))
        await run.done
        with self._lock:
            self._running.pop(key, None)
        self._forward_feedback(run)
        result = run.handle.result(0)
        assert result is not None
        if result.status is GoalStatus.PREEMPTED and self._closing.is_set():
            result = ActionResult(GoalStatus.PREEMPTED, "the robot's node shut down", result.value)
        return self._end(action, ros_goal, result, run.ended_at)

    def _goal_done(self, key: bytes) -> None:
        """The robot ended a goal (on the robot's thread): note the time, wake the executor."""
        ended_at = self._robot_time()
        with self._lock:
            run = self._running.get(key)
            if run is not None:
                run.ended_at = ended_at
            self._woken.append(key)
        self._wake.trigger()

    def _on_wake(self) -> None:
        with self._lock:
            keys, self._woken = self._woken, []
            runs = [self._running[key] for key in keys if key in self._running]
        for run in runs:
            if not run.done.done():
                run.done.set_result(True)

    def _feedback_tick(self) -> None:
        with self._lock:
            runs = list(self._running.values())
        if not runs:
            self._feedback_timer.cancel()
        for run in runs:
            self._forward_feedback(run)

    def _forward_feedback(self, run: _Run) -> None:
        feedback = run.handle.feedback
        if feedback is not None and feedback is not run.sent and run.action.feedback_to_msg is not None:
            run.sent = feedback
            run.ros_goal.publish_feedback(run.action.feedback_to_msg(feedback))

    def _end(self, action: _Action, ros_goal: Any, result: ActionResult[Any], time_: float | None = None) -> Any:
        """Finish the ROS goal to match ``result``; returns the result message."""
        when = self._robot_time() if time_ is None else time_
        latest = self._latest
        if action.server == "cartesian":
            tip = latest.tip if latest is not None else Pose()
            message = convert.cartesian_result_to_msg(result, tip, when)
        elif action.server == "gripper":
            held = latest.held_object if latest is not None else None
            message = convert.gripper_result_to_msg(result, held, when)
        else:
            message = convert.perception_result_to_msg(result, when)
        convert.end_goal(ros_goal, result)
        return message

    def _cancel(self, ros_goal: Any) -> CancelResponse:
        with self._lock:
            run = self._running.get(bytes(ros_goal.goal_id.uuid))
        if run is not None:
            run.handle.cancel()  # at once: the robot stops within its next control period
        return CancelResponse.ACCEPT

    def _robot_time(self) -> float:
        clock = getattr(self.robot, "time", None)
        if callable(clock):
            return float(clock())
        return time.time()

    # --- observations ----------------------------------------------------------------------

    def _publish(self, observation: Observation) -> None:
        """One observation on the four state topics (the objects last), from the robot's thread."""
        with self._lock:
            self._latest = observation
        self._send(observation)
        self._generation += 1  # after sending: an image of this state never precedes its observation

    def _heartbeat(self) -> None:
        if not self._closing.is_set():
            self._send(None)

    def _send(self, observation: Observation | None) -> None:
        """Publish ``observation`` (None: the latest again); never interleaves two observations."""
        with self._send_lock:
            observation = observation if observation is not None else self._latest
            if observation is None:
                return
            joints, tip, vacuum, objects = convert.observation_to_msgs(observation, self._agent)
            try:
                self._joints.publish(joints)
                self._tip.publish(tip)
                self._vacuum.publish(vacuum)
                self._objects.publish(objects)
            except Exception:  # the node is being destroyed
                log.debug("could not publish an observation", exc_info=True)

    # --- camera ----------------------------------------------------------------------------

    def _camera_loop(self) -> None:
        assert self._camera_period is not None
        while not self._closing.wait(self._camera_period):
            self._render()

    def _render(self, force: bool = False) -> None:
        """Publish the camera's images of a state not shown yet (``force``: now, whatever was shown),
        to the topics someone listens to."""
        with self._render_lock:
            self._render_once(force)

    def _render_once(self, force: bool) -> None:
        generation = self._generation
        if self._closing.is_set():
            return
        try:
            if (force or generation != self._rendered[0]) and self._color.get_subscription_count() > 0:
                self._rendered[0] = generation
                frame = self.robot.camera_frame()
                self._color.publish(convert.image_msg(frame, CAMERA_FRAME))
                self._publish_info(self._color_info, frame.time, frame.image.shape)
            depth_frame = getattr(self.robot, "depth_frame", None)
            if (
                (force or generation != self._rendered[1])
                and callable(depth_frame)
                and self._depth.get_subscription_count() > 0
            ):
                self._rendered[1] = generation
                depth = depth_frame()
                self._depth.publish(convert.depth_image_msg(depth.time, depth.image, CAMERA_FRAME))
                self._publish_info(self._depth_info, depth.time, depth.image.shape)
        except InstructoError:
            log.warning("no camera image", exc_info=True)

    def _publish_info(self, publisher: Any, time_: float, shape: tuple[int, ...]) -> None:
        height, width = shape[0], shape[1]
        intrinsics = self._frame_intrinsics()
        if intrinsics is not None and (intrinsics.height, intrinsics.width) == (height, width):
            publisher.publish(convert.intrinsics_to_camera_info(time_, intrinsics, CAMERA_FRAME))
            return
        fov_y = self._camera[0] if self._camera is not None else 0.7854
        publisher.publish(convert.camera_info_msg(time_, width, height, fov_y, CAMERA_FRAME))

    def _frame_intrinsics(self) -> CameraIntrinsics | None:
        """The intrinsics the robot's own RGB-D frames carry (the twin's: pixel centres at integer
        coordinates, as ROS and OpenCV have them, half a pixel from Drake's), once; None without them."""
        if self._intrinsics is None:
            rgbd = getattr(self.robot, "rgbd_frame", None)
            if callable(rgbd):
                self._intrinsics = rgbd().intrinsics
        return self._intrinsics

    def _publish_camera_pose(self) -> None:
        if self._camera is not None:
            self._camera_pose.publish(
                PoseStamped(header=convert.header(0.0), pose=convert.pose_to_msg(self._camera[1]))
            )

    # --- services --------------------------------------------------------------------------

    def _describe(self, _request: Describe.Request, _response: Describe.Response) -> Describe.Response:
        scene = getattr(self.robot, "scene", None)
        return convert.describe_response(
            self._agent,
            self.robot.objects(),
            scene_name=str(getattr(scene, "name", "") or ""),
            targets=dict(getattr(scene, "targets", {}) or {}),
        )

    def _snapshot(self, _request: Snapshot.Request, response: Snapshot.Response) -> Snapshot.Response:
        try:
            snapshot = self.robot.snapshot()
        except InstructoError as exc:
            response.success, response.reason = False, f"could not take a snapshot: {exc}"
            return response
        with self._lock:
            key = self._next_snapshot
            self._next_snapshot += 1
            self._snapshots[key] = snapshot
            while len(self._snapshots) > self._keep_snapshots:
                self._snapshots.popitem(last=False)
        response.success, response.id = True, key
        response.stamp = convert.stamp(float(getattr(snapshot, "time", self._robot_time())))
        return response

    def _restore(self, request: Restore.Request, response: Restore.Response) -> Restore.Response:
        with self._lock:
            snapshot = self._snapshots.get(int(request.id))
        if snapshot is None:
            response.success = False
            response.reason = (
                f"no snapshot {request.id} on {self.namespace}: it keeps the last {self._keep_snapshots} "
                "of this run of the node (did the node restart?)"
            )
            return response
        try:
            self.robot.restore(snapshot)
        except InstructoError as exc:
            response.success, response.reason = False, f"could not restore snapshot {request.id}: {exc}"
            return response
        response.success = True
        response.stamp = convert.stamp(self._robot_time())
        return response

    def _capture(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Render and publish the camera's images now (a client that wants a fresh frame asks)."""
        self._render(force=True)
        response.success, response.message = True, "published"
        return response

    def _stop(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            self.robot.stop()
        except InstructoError as exc:
            response.success, response.message = False, str(exc)
            return response
        response.success, response.message = True, "stopped"
        return response


def _camera_model(robot: Robot) -> tuple[float, Pose] | None:
    """(vertical field of view in rad, X_WC) of a twin's workspace camera; None for other robots."""
    spec = getattr(getattr(robot, "scene", None), "camera", None)
    if spec is None:
        return None
    import numpy as np

    from instructo.robot.twin.camera import X_WC_looking_at

    X_WC = X_WC_looking_at(np.array(spec.position), np.array(spec.target))
    return float(spec.fov_y), Pose.from_rigid_transform(X_WC)
