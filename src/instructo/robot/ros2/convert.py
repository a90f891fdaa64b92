"""Conversions between instructo's frozen dataclasses and the ROS 2 messages, both ways.

Frames and units are kept as they are: poses in the world frame W (X_WT, X_WO), metres, radians,
quaternions (qx, qy, qz, qw) in both. Stamps carry the robot clock (the twin's simulated time).
Every ``*_from_msg`` raises ValueError for a message that makes no sense (a zero quaternion, an
unknown status), so that a server can refuse the goal with that reason.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped, Quaternion, Vector3
from geometry_msgs.msg import Pose as PoseMsg
from instructo_interfaces.action import Locate, MoveTip, Suction
from instructo_interfaces.msg import ObjectSpec as ObjectSpecMsg
from instructo_interfaces.msg import ObjectState as ObjectStateMsg
from instructo_interfaces.msg import ObjectStates, ObjectTarget, Vacuum
from instructo_interfaces.srv import Describe
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header

from instructo.geometry import Pose
from instructo.geometry import Vector3 as Vec3
from instructo.perception.frame import CameraIntrinsics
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
    ObjectState,
    Observation,
    PerceivedObject,
    PerceptionGoal,
)

__all__ = [
    "STATUS_CODES",
    "agent_from_describe",
    "camera_info_msg",
    "cartesian_feedback_from_msg",
    "cartesian_feedback_to_msg",
    "cartesian_goal_from_msg",
    "cartesian_goal_to_msg",
    "cartesian_result_from_msg",
    "cartesian_result_to_msg",
    "depth_from_image_msg",
    "depth_image_msg",
    "depth_mm_image_msg",
    "describe_response",
    "end_goal",
    "frame_from_image_msg",
    "gripper_feedback_from_msg",
    "gripper_feedback_to_msg",
    "gripper_goal_from_msg",
    "gripper_goal_to_msg",
    "gripper_result_from_msg",
    "gripper_result_to_msg",
    "image_msg",
    "intrinsics_from_camera_info",
    "intrinsics_to_camera_info",
    "object_spec_from_msg",
    "object_spec_to_msg",
    "objects_from_describe",
    "observation_from_msgs",
    "observation_to_msgs",
    "perception_goal_from_msg",
    "perception_goal_to_msg",
    "perception_result_from_msg",
    "perception_result_to_msg",
    "pose_from_msg",
    "pose_to_msg",
    "seconds",
    "stamp",
    "status_from_code",
]

WORLD_FRAME = "world"
STATUS_CODES: dict[GoalStatus, int] = {
    GoalStatus.SUCCEEDED: 1,
    GoalStatus.ABORTED: 2,
    GoalStatus.PREEMPTED: 3,
    GoalStatus.REJECTED: 4,
}
_STATUS_OF_CODE = {code: status for status, code in STATUS_CODES.items()}


# --- basics ----------------------------------------------------------------------------------


def stamp(seconds_: float) -> Time:
    """The robot clock (s) as a ROS time."""
    nanoseconds = max(0, round(seconds_ * 1e9))
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def seconds(time: Time) -> float:
    return float(time.sec) + float(time.nanosec) * 1e-9


def nanoseconds(time: Time) -> int:
    """A stamp as one integer, for exact comparisons."""
    return int(time.sec) * 1_000_000_000 + int(time.nanosec)


def header(time: float, frame_id: str = WORLD_FRAME) -> Header:
    return Header(stamp=stamp(time), frame_id=frame_id)


def point(values: Vec3) -> Point:
    return Point(x=float(values[0]), y=float(values[1]), z=float(values[2]))


def vec3_from(msg: Any) -> Vec3:
    return (float(msg.x), float(msg.y), float(msg.z))


def pose_to_msg(pose: Pose) -> PoseMsg:
    qx, qy, qz, qw = pose.orientation
    return PoseMsg(position=point(pose.translation), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def pose_from_msg(msg: PoseMsg) -> Pose:
    """Raises ValueError for a quaternion with no direction (all zeros, NaN)."""
    q = msg.orientation
    return Pose(vec3_from(msg.position), (q.x, q.y, q.z, q.w))


def end_goal(ros_goal: Any, result: ActionResult[Any]) -> None:
    """Give a served ROS 2 goal the end ``result`` says: succeeded, canceled (preempted on the client's
    cancel request) or aborted (failed, or preempted by the robot itself)."""
    if result.succeeded:
        ros_goal.succeed()
    elif result.status is GoalStatus.PREEMPTED and ros_goal.is_cancel_requested:
        ros_goal.canceled()
    else:
        ros_goal.abort()


def status_from_code(code: int) -> GoalStatus:
    try:
        return _STATUS_OF_CODE[int(code)]
    except KeyError:
        raise ValueError(f"unknown goal status code {code} (known: {sorted(_STATUS_OF_CODE)})") from None


def _finite_number(name: str, value: float) -> float:
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


# --- goals -----------------------------------------------------------------------------------


def cartesian_goal_to_msg(goal: CartesianGoal) -> MoveTip.Goal:
    return MoveTip.Goal(
        target=pose_to_msg(goal.target),
        speed=float(goal.speed),
        angular_speed=float(goal.angular_speed),
        stop_on_grasp=bool(goal.stop_on_grasp),
    )


def cartesian_goal_from_msg(msg: MoveTip.Goal) -> CartesianGoal:
    try:
        target = pose_from_msg(msg.target)
    except ValueError as exc:
        raise ValueError(f"bad target pose: {exc}") from exc
    return CartesianGoal(target, float(msg.speed), float(msg.angular_speed), bool(msg.stop_on_grasp))


def gripper_goal_to_msg(goal: GripperGoal) -> Suction.Goal:
    return Suction.Goal(on=bool(goal.suction), wait_for_grasp=bool(goal.wait_for_grasp), timeout=float(goal.timeout))


def gripper_goal_from_msg(msg: Suction.Goal) -> GripperGoal:
    return GripperGoal(bool(msg.on), bool(msg.wait_for_grasp), _finite_number("timeout", msg.timeout))


def perception_goal_to_msg(goal: PerceptionGoal) -> Locate.Goal:
    return Locate.Goal(object_name=goal.object_name)


def perception_goal_from_msg(msg: Locate.Goal) -> PerceptionGoal:
    if not msg.object_name:
        raise ValueError("object_name is empty")
    return PerceptionGoal(str(msg.object_name))


# --- feedback --------------------------------------------------------------------------------


def cartesian_feedback_to_msg(feedback: CartesianFeedback) -> MoveTip.Feedback:
    return MoveTip.Feedback(
        progress=float(feedback.progress), tip=pose_to_msg(feedback.tip), stamp=stamp(feedback.time)
    )


def cartesian_feedback_from_msg(msg: MoveTip.Feedback) -> CartesianFeedback:
    return CartesianFeedback(float(msg.progress), pose_from_msg(msg.tip), seconds(msg.stamp))


def gripper_feedback_to_msg(feedback: GripperFeedback) -> Suction.Feedback:
    return Suction.Feedback(
        suction=bool(feedback.suction),
        held_object=feedback.held_object or "",
        candidate_object=feedback.candidate_object or "",
    )


def gripper_feedback_from_msg(msg: Suction.Feedback) -> GripperFeedback:
    return GripperFeedback(bool(msg.suction), msg.held_object or None, msg.candidate_object or None)


# --- results ---------------------------------------------------------------------------------


def _result_fields(result: ActionResult[Any], time: float) -> dict[str, Any]:
    return {
        "status": STATUS_CODES[result.status],
        "success": result.succeeded,
        "reason": result.reason,
        "stamp": stamp(time),
    }


def cartesian_result_to_msg(result: ActionResult[Pose], tip: Pose, time: float) -> MoveTip.Result:
    """``tip``: X_WT when the goal ended (the result's own value when it has one)."""
    final = result.value if isinstance(result.value, Pose) else tip
    return MoveTip.Result(tip=pose_to_msg(final), **_result_fields(result, time))


def cartesian_result_from_msg(msg: MoveTip.Result) -> ActionResult[Pose]:
    status = status_from_code(msg.status)
    value = pose_from_msg(msg.tip) if status is not GoalStatus.REJECTED else None
    return ActionResult(status, msg.reason, value)


def gripper_result_to_msg(result: ActionResult[str], held_object: str | None, time: float) -> Suction.Result:
    held = result.value if isinstance(result.value, str) else held_object
    return Suction.Result(holding=bool(held), held_object=held or "", **_result_fields(result, time))


def gripper_result_from_msg(msg: Suction.Result) -> ActionResult[str]:
    return ActionResult(status_from_code(msg.status), msg.reason, msg.held_object or None)


def perception_result_to_msg(result: ActionResult[PerceivedObject], time: float) -> Locate.Result:
    fields = _result_fields(result, time)
    perceived = result.value
    if not isinstance(perceived, PerceivedObject):
        return Locate.Result(code=result.code, **fields)
    return Locate.Result(
        pose=pose_to_msg(perceived.pose),
        key_point=point(perceived.key_point),
        affordances=[point(a) for a in perceived.affordances],
        held=perceived.held,
        residual=float(perceived.residual or 0.0),  # None (not from the camera) goes as 0
        source=perceived.source,
        code=result.code,
        **fields,
    )


def perception_result_from_msg(msg: Locate.Result, name: str) -> ActionResult[PerceivedObject]:
    status = status_from_code(msg.status)
    value = None
    if status is GoalStatus.SUCCEEDED:
        value = PerceivedObject(
            name=name,
            pose=pose_from_msg(msg.pose),
            affordances=tuple(vec3_from(a) for a in msg.affordances),
            key_point=vec3_from(msg.key_point),
            held=bool(msg.held),
            source=msg.source or "perception",
            residual=float(msg.residual) if msg.residual > 0 else None,
        )
    return ActionResult(status, msg.reason, value, msg.code)


# --- observations ----------------------------------------------------------------------------


def observation_to_msgs(
    observation: Observation, agent: AgentSpec
) -> tuple[JointState, PoseStamped, Vacuum, ObjectStates]:
    """The four observation topics' messages, all with the observation's robot clock as stamp."""
    h = header(observation.time)
    joints = JointState(header=header(observation.time, ""), name=list(agent.joint_names))
    joints.position = [float(q) for q in observation.joint_positions]
    tip = PoseStamped(header=h, pose=pose_to_msg(observation.tip))
    vacuum = Vacuum(header=h, suction=observation.suction, held_object=observation.held_object or "")
    objects = ObjectStates(
        header=h,
        objects=[ObjectStateMsg(name=o.name, pose=pose_to_msg(o.pose), held=o.held) for o in observation.objects],
    )
    return joints, tip, vacuum, objects


def observation_from_msgs(
    joints: JointState, tip: PoseStamped, vacuum: Vacuum, objects: ObjectStates, agent: AgentSpec, wall_time: float
) -> Observation:
    """One Observation from the latest message of each topic; its time is the objects' stamp.
    Joint positions follow the agent's joint order (a JointState may list more joints, in any order)."""
    by_name = dict(zip(joints.name, joints.position, strict=False))
    if all(name in by_name for name in agent.joint_names):
        positions = tuple(float(by_name[name]) for name in agent.joint_names)
    else:
        positions = tuple(float(q) for q in joints.position)
    return Observation(
        time=seconds(objects.header.stamp),
        wall_time=wall_time,
        tip=pose_from_msg(tip.pose),
        joint_positions=positions,
        suction=bool(vacuum.suction),
        held_object=vacuum.held_object or None,
        objects=tuple(ObjectState(o.name, pose_from_msg(o.pose), bool(o.held)) for o in objects.objects),
    )


# --- description -----------------------------------------------------------------------------


def object_spec_to_msg(spec: ObjectSpec) -> ObjectSpecMsg:
    return ObjectSpecMsg(
        name=spec.name,
        color=spec.color,
        size=Vector3(x=float(spec.size[0]), y=float(spec.size[1]), z=float(spec.size[2])),
        centroid=point(spec.centroid),
        affordances=[point(a) for a in spec.affordances],
        mesh=[point(m) for m in spec.mesh],
        mass=float(spec.mass),
    )


def object_spec_from_msg(msg: ObjectSpecMsg) -> ObjectSpec:
    return ObjectSpec(
        name=msg.name,
        color=msg.color,
        size=vec3_from(msg.size),
        centroid=vec3_from(msg.centroid),
        affordances=tuple(vec3_from(a) for a in msg.affordances),
        mesh=tuple(vec3_from(m) for m in msg.mesh),
        mass=float(msg.mass),
    )


def describe_response(
    agent: AgentSpec,
    objects: tuple[ObjectSpec, ...],
    scene_name: str = "",
    targets: dict[str, tuple[float, float]] | None = None,
) -> Describe.Response:
    return Describe.Response(
        agent_name=agent.name,
        joint_names=list(agent.joint_names),
        tool_frame=agent.tool_frame,
        world_frame=WORLD_FRAME,
        objects=[object_spec_to_msg(o) for o in objects],
        scene_name=scene_name,
        targets=[ObjectTarget(name=n, x=float(x), y=float(y)) for n, (x, y) in (targets or {}).items()],
    )


def agent_from_describe(msg: Describe.Response) -> AgentSpec:
    return AgentSpec(name=msg.agent_name, joint_names=tuple(msg.joint_names), tool_frame=msg.tool_frame)


def objects_from_describe(msg: Describe.Response) -> tuple[ObjectSpec, ...]:
    return tuple(object_spec_from_msg(o) for o in msg.objects)


# --- camera ----------------------------------------------------------------------------------


def image_msg(frame: CameraFrame, frame_id: str) -> Image:
    """A color frame (H x W x 3 uint8) as an ``rgb8`` image."""
    pixels = np.ascontiguousarray(frame.image, dtype=np.uint8)
    height, width = pixels.shape[:2]
    msg = Image(header=header(frame.time, frame_id), height=height, width=width, encoding="rgb8")
    msg.is_bigendian = 0
    msg.step = width * 3
    msg.data = pixels.tobytes()
    return msg


def depth_image_msg(time: float, depth: np.ndarray, frame_id: str) -> Image:
    """A depth image (H x W float, m; inf where nothing is in range) as ``32FC1`` (REP 118)."""
    pixels = np.ascontiguousarray(depth, dtype=np.float32).reshape(depth.shape[0], depth.shape[1])
    height, width = pixels.shape
    msg = Image(header=header(time, frame_id), height=height, width=width, encoding="32FC1")
    msg.is_bigendian = 0
    msg.step = width * 4
    msg.data = pixels.tobytes()
    return msg


def frame_from_image_msg(msg: Image) -> CameraFrame:
    """An ``rgb8`` or ``bgr8`` image as a CameraFrame (H x W x 3 uint8, RGB)."""
    if msg.encoding not in ("rgb8", "bgr8"):
        raise ValueError(f"a color frame must be rgb8 or bgr8, not {msg.encoding!r}")
    rows = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.step)
    image = rows[:, : msg.width * 3].reshape(msg.height, msg.width, 3)
    if msg.encoding == "bgr8":
        image = image[:, :, ::-1]
    return CameraFrame(seconds(msg.header.stamp), np.array(image, dtype=np.uint8, copy=True))


def camera_info_msg(time: float, width: int, height: int, fov_y: float, frame_id: str) -> CameraInfo:
    """Pinhole intrinsics of a camera with vertical field of view ``fov_y`` (rad), square pixels and the
    principal point at the image centre (as Drake's ``CameraInfo(width, height, fov_y)``)."""
    focal = height / 2.0 / math.tan(fov_y / 2.0)
    cx, cy = width / 2.0 - 0.5, height / 2.0 - 0.5
    msg = CameraInfo(header=header(time, frame_id), width=width, height=height, distortion_model="plumb_bob")
    msg.d = [0.0] * 5
    msg.k = [focal, 0.0, cx, 0.0, focal, cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [focal, 0.0, cx, 0.0, 0.0, focal, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


# --- a RealSense's topics (the perception node's inputs) ---------------------------------------

DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")


def depth_mm_image_msg(time: float, depth: np.ndarray, frame_id: str) -> Image:
    """A depth image (H x W float, m) as a RealSense driver publishes it: ``16UC1`` in millimetres,
    rounded; 0 where there is no reading (NaN, inf, at or below 0, or beyond 65.535 m)."""
    metres = np.asarray(depth, dtype=np.float64)
    good = np.isfinite(metres) & (metres > 0.0) & (metres < 65.5355)
    pixels = np.where(good, np.rint(np.where(good, metres, 0.0) * 1000.0), 0.0).astype("<u2")
    height, width = pixels.shape
    msg = Image(header=header(time, frame_id), height=height, width=width, encoding="16UC1")
    msg.is_bigendian = 0
    msg.step = width * 2
    msg.data = np.ascontiguousarray(pixels).tobytes()
    return msg


def depth_from_image_msg(msg: Image) -> np.ndarray:
    """An aligned depth image as H x W float32 metres (0: no reading): ``16UC1`` (or ``mono16``) in
    millimetres, as realsense2_camera publishes it, or ``32FC1`` in metres (REP 118)."""
    if msg.encoding not in DEPTH_ENCODINGS:
        raise ValueError(f"a depth image must be one of {', '.join(DEPTH_ENCODINGS)}, not {msg.encoding!r}")
    wide = msg.encoding == "32FC1"
    size = 4 if wide else 2
    order = ">" if msg.is_bigendian else "<"
    data = bytes(msg.data)
    if msg.step < msg.width * size or len(data) < msg.step * msg.height:
        raise ValueError(
            f"a {msg.width} x {msg.height} {msg.encoding} image needs {msg.step * msg.height} bytes at step "
            f"{msg.step} (at least {msg.width * size}); it has {len(data)}"
        )
    rows = np.frombuffer(data, dtype=np.uint8, count=msg.step * msg.height).reshape(msg.height, msg.step)
    raw = np.ascontiguousarray(rows[:, : msg.width * size]).view(f"{order}{'f4' if wide else 'u2'}")
    if wide:
        metres = raw.astype(np.float32)
        return np.where(np.isfinite(metres) & (metres > 0.0), metres, np.float32(0.0)).astype(np.float32)
    return (raw.astype(np.float32) * np.float32(0.001)).astype(np.float32)


def intrinsics_from_camera_info(msg: CameraInfo) -> CameraIntrinsics:
    """The pinhole intrinsics of a ``CameraInfo`` (its K); ValueError for a camera with distortion
    (the estimator takes rectified images: a RealSense's color stream is, its ``d`` all zero) or an
    empty K (a driver not yet calibrated)."""
    k = [float(v) for v in msg.k]
    if len(k) != 9 or k[0] <= 0.0 or k[4] <= 0.0:
        raise ValueError(f"camera_info has no intrinsics (K = {k})")
    if any(abs(float(d)) > 1e-9 for d in msg.d):
        raise ValueError(
            f"camera_info has distortion {list(msg.d)} ({msg.distortion_model}); the estimator takes rectified "
            "images (use the driver's rectified color stream)"
        )
    return CameraIntrinsics(int(msg.width), int(msg.height), k[0], k[4], k[2], k[5])


def intrinsics_to_camera_info(time: float, intrinsics: CameraIntrinsics, frame_id: str) -> CameraInfo:
    """A ``CameraInfo`` of ``intrinsics`` (no distortion), as a RealSense driver publishes for its color stream."""
    i = intrinsics
    msg = CameraInfo(header=header(time, frame_id), width=i.width, height=i.height, distortion_model="plumb_bob")
    msg.d = [0.0] * 5
    msg.k = [i.fx, 0.0, i.cx, 0.0, i.fy, i.cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [i.fx, 0.0, i.cx, 0.0, 0.0, i.fy, i.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg
