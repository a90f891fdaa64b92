"""The robot action interface: all that the skills above ever see of a robot.

Each low-level controller (Cartesian motion, vacuum gripper, perception) is an
action server in the style of ROS actions: ``send_goal`` returns a
``GoalHandle`` that gives feedback, a result (succeeded, aborted with a reason,
preempted, or rejected with a reason) and can be cancelled. The Drake digital
twin implements it; a real-robot transport implements the same protocol, so
nothing above this module changes when the robot does.

Frames and units: world frame W (robot base at the origin, x forward, y left,
z up, table top at z = 0); the tool frame T sits at the end of the suction
cup, and its identity orientation points the suction straight down (-z of W)
with the hand's fingers axis along W's y. Metres, radians, seconds.

Concurrency rule (documented, tested): each action server runs one goal at a
time; a goal sent while another is active on the same server is REJECTED with
a reason (cancel first). Different servers may run at once (suction can be
switched on during a move).
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar, runtime_checkable

from instructo.geometry import Pose, Vector3

if TYPE_CHECKING:
    import numpy as np


class GoalStatus(enum.StrEnum):
    """Lifecycle of a goal; the last four are terminal."""

    PENDING = "pending"
    ACTIVE = "active"
    SUCCEEDED = "succeeded"
    ABORTED = "aborted"
    PREEMPTED = "preempted"
    REJECTED = "rejected"

    @property
    def terminal(self) -> bool:
        return self in (GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.PREEMPTED, GoalStatus.REJECTED)


# --- goals -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class CartesianGoal:
    """Move the tool frame T to ``target`` (X_WT) along a minimum-jerk path in Cartesian space.

    The duration follows from the distance and the speeds: the slower of
    translation (``speed`` in m/s, average) and rotation (``angular_speed`` in
    rad/s, average) sets it. ``stop_on_grasp`` makes a guarded move that ends
    (succeeded) as soon as the vacuum holds an object.

    ``waypoints``: poses X_WT the tip passes through on its way to ``target``, in order (the
    skills' clear travel: rise, travel, descend). Each leg is a minimum-jerk straight move of
    its own, at rest at every waypoint; the duration is the sum of the legs'.
    """

    target: Pose
    speed: float = 0.10
    angular_speed: float = 0.8
    stop_on_grasp: bool = False
    waypoints: tuple[Pose, ...] = ()


@dataclass(frozen=True)
class GripperGoal:
    """Switch the vacuum. With ``wait_for_grasp`` the goal succeeds only once an object is held
    (aborted after ``timeout`` seconds of robot time otherwise); switching off succeeds once
    the held object is released."""

    suction: bool
    wait_for_grasp: bool = False
    timeout: float = 2.0


@dataclass(frozen=True)
class PerceptionGoal:
    """Locate an object: its pose, its affordance points and its key point, in the world frame.

    ``last_seen``: where the world model last had objects (name, X_WO), as data for the camera: objects
    of one colour and shape are told apart by it, and a cylinder keeps the yaw it had (the camera
    cannot see a cylinder's yaw). Empty: nothing known."""

    object_name: str
    last_seen: tuple[tuple[str, Pose], ...] = ()


# --- feedback and results --------------------------------------------------------------------


@dataclass(frozen=True)
class CartesianFeedback:
    progress: float  # 0..1 along the trajectory's time
    tip: Pose  # measured X_WT
    time: float  # robot clock, s


@dataclass(frozen=True)
class GripperFeedback:
    suction: bool
    held_object: str | None
    candidate_object: str | None  # object within the grasp threshold while the timer runs


@dataclass(frozen=True)
class PerceivedObject:
    """What perception reports of an object, all in the world frame."""

    name: str
    pose: Pose  # X_WO
    affordances: tuple[Vector3, ...]
    key_point: Vector3  # the affordance farthest from the table along the vertical
    held: bool
    # "camera" (estimated from images), "simulator" (ground truth), "grasp" (held), "scene" (a fixture's)
    source: str = "perception"
    residual: float | None = None  # m: how far the camera's points lie from the fitted box (camera only)


ValueT_co = TypeVar("ValueT_co", covariant=True)
GoalT_contra = TypeVar("GoalT_contra", contravariant=True)
FeedbackT_co = TypeVar("FeedbackT_co", covariant=True)


@dataclass(frozen=True)
class ActionResult(Generic[ValueT_co]):
    """The end of a goal: ``value`` is the final X_WT (Cartesian), the held object's name or
    None (gripper), or a PerceivedObject (perception)."""

    status: GoalStatus
    reason: str = ""
    value: ValueT_co | None = None
    # why an aborted goal ended, for the skills to act on; perception: "not_visible", "occluded",
    # "ambiguous", "bad_fit" or "oblique" (``instructo.errors.PerceptionError.kind``); "" when not said
    code: str = ""

    @property
    def succeeded(self) -> bool:
        return self.status is GoalStatus.SUCCEEDED


# --- scene and state -------------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectSpec:
    """An object's static attributes (the paper's Table I), in the object's own frame O.

    ``shape`` is "box", "cylinder" (its axis along O's z: radius ``size[0] / 2``, height
    ``size[2]``) or "mesh" (``mesh`` then holds its convex hull's vertices). ``size`` is always
    the extents of the object's bounding box along O's axes and ``centroid`` that box's centre
    in O. ``color`` is a name for people and English; ``rgba`` (0..1) is the object's own colour,
    what a camera looks for (empty: unknown, the name's nominal colour then). A ``fixed`` object
    (a fixture) is welded to the table and never moves; ``places`` are named points in O
    (referred to as "object.place")."""

    name: str
    color: str
    size: Vector3  # bounding-box extents along O's axes, m
    centroid: Vector3  # the bounding box's centre in O, m
    affordances: tuple[Vector3, ...]  # candidate grasp / reference points in O
    mesh: tuple[Vector3, ...]  # surface points (corners, rim points or hull vertices) in O
    mass: float = 0.1  # kg
    shape: str = "box"  # "box" | "cylinder" | "mesh"
    rgba: tuple[float, ...] = ()  # the object's own colour, 0..1; () unknown
    fixed: bool = False
    places: tuple[tuple[str, Vector3], ...] = ()  # (name, point in O, m)


@dataclass(frozen=True)
class ToolPart:
    """One convex part of the tool (with the hand it is mounted on), in the tool frame T.

    ``shape`` "box": ``size`` is its extents along T's axes; "cylinder": ``size`` is
    (radius, radius, length), its axis along T's z. ``center`` is its centre in T, m."""

    name: str
    shape: str  # "box" | "cylinder"
    size: Vector3
    center: Vector3


@dataclass(frozen=True)
class ArmLink:
    """One link of the arm as the path check sees it: ``hull``, the vertices of its convex collision
    piece in the link's own frame L (m); ``name``, the model's link name; ``label``, what a message
    calls it ("the forearm (panda_link5)")."""

    name: str
    label: str
    hull: tuple[Vector3, ...]


@dataclass(frozen=True)
class ArmPath:
    """Where the arm's links go along a planned tip path: at sample k the tip has travelled
    ``along[k]`` m and link i (in ``ArmModel.links`` order) is at ``X_WL[k, i]`` (4 x 4, in W)."""

    along: tuple[float, ...]
    X_WL: np.ndarray  # (samples, links, 4, 4)


@runtime_checkable
class ArmModel(Protocol):
    """The arm's links and where they go along a tip path, for checking the whole arm before a move
    (a robot that cannot say leaves ``AgentSpec.arm`` None: then only the tool is checked).
    ``link_path`` may be called from any thread."""

    @property
    def links(self) -> tuple[ArmLink, ...]: ...

    def link_path(
        self, joint_positions: tuple[float, ...], poses: tuple[Pose, ...], speed: float, angular_speed: float
    ) -> ArmPath:
        """The links' poses along the straight minimum-jerk legs through ``poses`` (X_WT, the first
        where the tip is now, at ``joint_positions``), as the robot's controller would follow them."""
        ...


@dataclass(frozen=True)
class AgentSpec:
    """The robot's static attributes (the paper's Table II); ``tool``: the tool's geometry, for
    checking paths against the scene before they are sent (empty: unknown); ``arm``: the arm's
    links and their path, for checking the whole arm too (None: unknown)."""

    name: str
    joint_names: tuple[str, ...]
    tool_frame: str = "suction_tip"
    tool: tuple[ToolPart, ...] = ()
    arm: ArmModel | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class ObjectState:
    name: str
    pose: Pose  # X_WO
    held: bool


@dataclass(frozen=True)
class Observation:
    """A time-stamped reading of the robot and every object."""

    time: float  # robot clock, s
    wall_time: float  # UNIX epoch, s
    tip: Pose  # X_WT
    joint_positions: tuple[float, ...]
    suction: bool
    held_object: str | None
    objects: tuple[ObjectState, ...] = field(default_factory=tuple)

    def object(self, name: str) -> ObjectState:
        for state in self.objects:
            if state.name == name:
                return state
        raise KeyError(name)


@dataclass(frozen=True)
class CameraFrame:
    """A color image (H x W x 3, uint8) from the fixed workspace camera."""

    time: float
    image: np.ndarray


# --- the protocols ---------------------------------------------------------------------------


@runtime_checkable
class GoalHandle(Protocol[FeedbackT_co, ValueT_co]):
    """One goal, seen from the client side: PENDING -> ACTIVE -> a terminal status.

    Every method returns at once except ``result`` with a timeout, so a behaviour's
    ``update()`` polls it with ``result(timeout=0)``.
    """

    @property
    def goal_id(self) -> str: ...

    @property
    def status(self) -> GoalStatus: ...

    @property
    def feedback(self) -> FeedbackT_co | None:
        """The latest feedback the server published, or None before the first."""
        ...

    def done(self) -> bool: ...

    def result(self, timeout: float | None = None) -> ActionResult[ValueT_co] | None:
        """The result, waiting up to ``timeout`` seconds (None: forever); None if not done yet."""
        ...

    def cancel(self) -> None:
        """Ask the server to stop this goal; it ends PREEMPTED (or as it already ended)."""
        ...

    def add_done_callback(self, callback: Callable[[ActionResult[ValueT_co]], None]) -> None:
        """Call ``callback(result)`` once the goal ends (at once if it already has)."""
        ...


class ActionClient(Protocol[GoalT_contra, FeedbackT_co, ValueT_co]):
    """One low-level controller's action server, seen from the client side."""

    def send_goal(self, goal: GoalT_contra) -> GoalHandle[FeedbackT_co, ValueT_co]: ...


class Robot(Protocol):
    """A robot (or its twin) as the skills use it."""

    @property
    def agent(self) -> AgentSpec: ...

    @property
    def cartesian(self) -> ActionClient[CartesianGoal, CartesianFeedback, Pose]: ...

    @property
    def gripper(self) -> ActionClient[GripperGoal, GripperFeedback, str]: ...

    @property
    def perception(self) -> ActionClient[PerceptionGoal, None, PerceivedObject]: ...

    def objects(self) -> tuple[ObjectSpec, ...]:
        """The objects this robot knows: the movable ones and the fixtures (``ObjectSpec.fixed``)."""
        ...

    def observe(self) -> Observation:
        """The current state, now."""
        ...

    def subscribe(self, callback: Callable[[Observation], None]) -> Callable[[], None]:
        """Deliver observations at a fixed rate and at the end of every goal; returns unsubscribe."""
        ...

    def stop(self) -> None:
        """Cancel every goal and hold still where the robot is."""
        ...

    def snapshot(self) -> Any:
        """An opaque copy of the whole robot and scene state."""
        ...

    def restore(self, snapshot: Any) -> None:
        """Return to a snapshot exactly (cancels running goals first)."""
        ...

    def encode_snapshot(self, snapshot: Any) -> bytes:
        """A snapshot as bytes, to keep on disk (undo after a restart)."""
        ...

    def decode_snapshot(self, data: bytes) -> Any:
        """A snapshot for ``restore`` from ``encode_snapshot``'s bytes, written by this robot (or one of
        the same model and scene) in any process; RobotError if the bytes are not one."""
        ...

    def camera_frame(self) -> CameraFrame:
        """A fresh image from the fixed workspace camera."""
        ...

    def close(self) -> None: ...
