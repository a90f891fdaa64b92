"""Check before acting: sweep the tool, the held object and the arm along a planned path against the scene.

Before a Cartesian goal is sent, the tool (its parts in the tool frame T, from the robot's
``AgentSpec.tool``) and the object it holds (a box, where it sits on the tool now) are swept
along the path the tip will follow, against the table (its top at z = 0) and every other
object as a box at its latest known pose. The distances are Drake's: one small ``SceneGraph``
per check (the moving parts on one frame, the obstacles anchored), queried with
``ComputeSignedDistancePairwiseClosestPoints`` at poses sampled along the path every 5 mm
and 3 degrees. A minimum-jerk move follows the straight line (and the great arc of
orientations) whatever its timing, so sampling the geometric path covers it.

The arm (when the robot's ``AgentSpec.arm`` says where its links go): once the tool's sweep is
free, every link's convex piece is swept along the joint path of the robot's own dry run
(``ArmModel.link_path``) against the same obstacles and the table, in a second SceneGraph with
one frame per link. Its hits name the link: "the forearm (panda_link5) would hit pillar 12 cm
into the move". Clear travel also rises over the object a link would hit.

    check_goal(goal, tip, tool, held, obstacles, travel) -> Checked(goal, sweep, ...)
      direct path free ─────────────────────► the goal as it is
      blocked, travel "clear" ──────────────► the goal through waypoints: rise above the
                                              obstacles near the way (+ CLEAR_MARGIN), travel,
                                              descend to the same target; checked again
      blocked, travel "direct" (or still) ──► PathBlockedError: "the held red brick would hit
                                              yellow 6 cm into the move ..."

A pose *hits* something when a moving part is more than ``TOUCH_TOLERANCE`` inside it (a grasp
or a placing ends touching, at about zero distance); a contact present at the start only
counts if the move makes it deeper. All lengths in m, angles in rad, poses X_WT (tip in world).
"""

from __future__ import annotations

import contextlib
import itertools
import math
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
from pydrake.common import MemoryFile
from pydrake.common.eigen_geometry import Quaternion as DrakeQuaternion
from pydrake.geometry import (
    Box as DrakeBox,
)
from pydrake.geometry import (
    CollisionFilterDeclaration,
    Convex,
    Cylinder,
    FramePoseVector,
    GeometryFrame,
    GeometryId,
    GeometryInstance,
    GeometrySet,
    InMemoryMesh,
    ProximityProperties,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix

from instructo.errors import InstructoError, SkillError
from instructo.geometry import Pose, Vector3
from instructo.kg.store import GraphStore
from instructo.robot.interface import ArmLink, ArmModel, CartesianGoal, Observation, ToolPart
from instructo.skills.steps import TRAVELS

__all__ = [
    "CLEAR_MARGIN",
    "TOUCH_TOLERANCE",
    "TRAVELS",
    "Box",
    "Checked",
    "GraphSurroundings",
    "Held",
    "Hit",
    "PathBlockedError",
    "Surroundings",
    "Sweep",
    "check_goal",
    "held_box",
    "sweep",
]

TABLE = "the table"
TOUCH_TOLERANCE = 0.004  # m: deeper than this inside something is a hit
CLEAR_MARGIN = 0.02  # m: clear travel passes at least this far above the obstacles near its way
SAMPLE_STEP = 0.005  # m of tip travel between checked poses
SAMPLE_ANGLE = math.radians(3.0)  # rad of tip rotation between checked poses
_TABLE_SIZE = (10.0, 10.0, 0.5)  # m: the table as a box whose top face is z = 0 (wider than any reach)
_QUERY_RANGE = 0.05  # m: distances beyond this are not needed (reported clearance is capped there)
_ARM_QUERY_RANGE = 0.0  # m: the arm's sweep looks for penetration only (its clearance is not reported)


class PathBlockedError(SkillError):
    """A planned path would hit something; the message names it and where along the path."""


@dataclass(frozen=True)
class Box:
    """An obstacle: a box of ``size`` (m, along its own axes) centred at ``pose`` (X_WB)."""

    name: str
    size: Vector3
    pose: Pose


@dataclass(frozen=True)
class Held:
    """The held object: a box of ``size`` centred at ``X_TB`` in the tool frame."""

    name: str
    size: Vector3
    X_TB: Pose


@dataclass(frozen=True)
class Hit:
    """The first pose along a path where a moving part is inside an obstacle."""

    mover: str  # "the tool" | "the held red brick" | "the forearm (panda_link5)"
    obstacle: str  # an object's name, or "the table"
    along: float  # m of tip travel from the start of the path
    depth: float  # m inside

    def __str__(self) -> str:
        return f"{self.mover} would hit {self.obstacle} {self.along * 100:.0f} cm into the move"


@dataclass(frozen=True)
class Sweep:
    """What sweeping a path found: its first hit (None: free), the least distance seen."""

    hit: Hit | None
    clearance: float  # m, the least signed distance along the path (capped at 5 cm)
    nearest: str | None  # the obstacle at that distance
    length: float  # m of tip travel
    samples: int


@dataclass(frozen=True)
class Checked:
    """A goal that passed the check: as it was, or through waypoints over the obstacles."""

    goal: CartesianGoal
    sweep: Sweep
    direct: Sweep
    seconds: float  # wall time of the check

    @property
    def cleared(self) -> bool:
        """The direct path was blocked and the goal now travels over the obstacles."""
        return bool(self.goal.waypoints)

    def summary(self) -> dict[str, object]:
        """For the step's record: what was checked, what it cost, where the path went."""
        out: dict[str, object] = {
            "check_ms": round(self.seconds * 1000, 2),
            "samples": self.direct.samples + (self.sweep.samples if self.cleared else 0),
            "clearance_mm": round(self.sweep.clearance * 1000, 1),
            "length_m": round(self.sweep.length, 4),
            "direct_length_m": round(self.direct.length, 4),
        }
        if self.cleared:
            out["travel_z_m"] = round(self.goal.waypoints[-1].translation[2], 4)
            out["avoided"] = str(self.direct.hit)
        return out

    def note(self) -> str:
        if not self.cleared:
            return ""
        assert self.direct.hit is not None
        return (
            f"the direct path was blocked ({self.direct.hit}); travelled over it, the tip at "
            f"{self.goal.waypoints[-1].translation[2] * 100:.1f} cm"
        )


# --- the scene, as the graph knows it --------------------------------------------------------


@dataclass(frozen=True)
class Surroundings:
    """The objects as last known: each one's box (size and centre in its own frame) and pose X_WO."""

    sizes: Mapping[str, tuple[Vector3, Vector3]]  # name -> (size, centroid in O)
    poses: Mapping[str, Pose]

    def obstacles(self, exclude: set[str]) -> tuple[Box, ...]:
        boxes = []
        for name, pose in self.poses.items():
            if name in exclude or name not in self.sizes:
                continue
            size, centroid = self.sizes[name]
            boxes.append(Box(name, size, _compose(pose, Pose(centroid))))
        return tuple(boxes)


class GraphSurroundings:
    """Surroundings read from the graph: sizes from the Object nodes, poses from their latest
    Observed events. ``before_read`` runs first (the controller flushes its pending observations)."""

    def __init__(self, store: GraphStore, before_read: Callable[[], object] | None = None) -> None:
        self.store, self.before_read = store, before_read
        self._sizes: dict[str, tuple[Vector3, Vector3]] = {}

    def __call__(self) -> Surroundings:
        try:
            if self.before_read is not None:
                self.before_read()
            latest = self.store.observations.latest()
            if any(name not in self._sizes for name in latest):
                self._sizes = {o.name: (o.size, o.centroid) for o in self.store.objects()}
        except InstructoError as exc:
            raise SkillError(f"cannot check the path: the scene could not be read from the graph ({exc})") from exc
        poses = {name: Pose(o.translation, o.orientation) for name, o in latest.items() if name in self._sizes}
        return Surroundings(dict(self._sizes), poses)


def held_box(observation: Observation, surroundings: Surroundings) -> Held | None:
    """The held object as a box on the tool, placed from the robot's own reading (tip and object
    in one observation) or, if that lacks the object, from the graph's latest pose."""
    name = observation.held_object
    if name is None or name not in surroundings.sizes:
        return None
    size, centroid = surroundings.sizes[name]
    try:
        X_WO = observation.object(name).pose
    except KeyError:
        if name not in surroundings.poses:
            return None
        X_WO = surroundings.poses[name]
    X_TO = _compose(_inverse(observation.tip), X_WO)
    return Held(name, size, _compose(X_TO, Pose(centroid)))


# --- the check -------------------------------------------------------------------------------


def check_goal(
    goal: CartesianGoal,
    *,
    tip: Pose,
    tool: Sequence[ToolPart],
    held: Held | None,
    obstacles: Sequence[Box],
    travel: str = "clear",
    arm: ArmModel | None = None,
    joint_positions: tuple[float, ...] = (),
) -> Checked:
    """``goal`` if its path from ``tip`` is free, else (``travel="clear"``) the goal through
    waypoints over the obstacles; raises ``PathBlockedError`` naming what it would hit and where.
    With ``arm`` (and the arm's ``joint_positions`` now) the arm's links are swept too."""
    if travel not in TRAVELS:
        raise SkillError(f"travel must be one of {', '.join(map(repr, TRAVELS))}, got {travel!r}")
    started = time.perf_counter()
    query = _Query(tool, held, obstacles)

    def sweep_all(poses: tuple[Pose, ...]) -> Sweep:
        tool_sweep = query.sweep(poses)
        if tool_sweep.hit is not None or arm is None or not joint_positions:
            return tool_sweep
        path = arm.link_path(joint_positions, poses, goal.speed, goal.angular_speed)
        if not _links_may_touch(arm, path.X_WL, obstacles):
            return replace(tool_sweep, samples=tool_sweep.samples + len(path.along))
        with _ArmQuery.of(arm).among(obstacles) as arm_query:
            hit, samples = arm_query.sweep(path.along, path.X_WL)
        return replace(tool_sweep, hit=hit, samples=tool_sweep.samples + samples)

    direct = sweep_all((tip, *goal.waypoints, goal.target))
    if direct.hit is None:
        return Checked(goal, direct, direct, time.perf_counter() - started)
    if travel == "direct" or goal.stop_on_grasp or goal.waypoints:
        how = "travel='direct' goes straight" if travel == "direct" else "a guarded move goes straight"
        raise PathBlockedError(f"{direct.hit} ({how}; nothing moved)")
    waypoints = _over(tip, goal.target, query, obstacles, also=direct.hit.obstacle)
    if not waypoints:
        raise PathBlockedError(f"{direct.hit} (at its end: no way over it; nothing moved)")
    cleared = sweep_all((tip, *waypoints, goal.target))
    if cleared.hit is not None:
        raise PathBlockedError(f"{direct.hit}, and the way over it is blocked too: {cleared.hit} (nothing moved)")
    return Checked(replace(goal, waypoints=waypoints), cleared, direct, time.perf_counter() - started)


def sweep(poses: Sequence[Pose], *, tool: Sequence[ToolPart], held: Held | None, obstacles: Sequence[Box]) -> Sweep:
    """Sweep the tool and the held object along the straight legs between ``poses`` (X_WT)."""
    return _Query(tool, held, obstacles).sweep(tuple(poses))


class _Query:
    """One SceneGraph: the tool's parts and the held box on a frame that moves, the rest anchored."""

    def __init__(self, tool: Sequence[ToolPart], held: Held | None, obstacles: Sequence[Box]) -> None:
        self.scene_graph = scene_graph = SceneGraph()
        self.source = scene_graph.RegisterSource("clearance")
        self.frame = scene_graph.RegisterFrame(self.source, GeometryFrame("tool"))
        self.names: dict[GeometryId, str] = {}
        self.moving: list[tuple[np.ndarray, str]] = []  # corners in T, for heights and reach
        for part in tool:
            half = np.array(part.size, dtype=float) / 2.0
            if part.shape == "cylinder":
                shape: DrakeBox | Cylinder = Cylinder(part.size[0], part.size[2])
                half = np.array([part.size[0], part.size[0], part.size[2] / 2.0])
            else:
                shape = DrakeBox(*part.size)
            X_TP = RigidTransform(np.array(part.center, dtype=float))  # type: ignore[arg-type]
            self._add(X_TP, shape, "the tool", moving=True, label=part.name)
            self.moving.append((_corners(half, RigidTransform(np.array(part.center, dtype=float))), "the tool"))  # type: ignore[arg-type]
        if held is not None:
            X_TB = held.X_TB.to_rigid_transform()
            self._add(X_TB, DrakeBox(*held.size), f"the held {held.name} brick", moving=True)
            self.moving.append((_corners(np.array(held.size) / 2.0, X_TB), held.name))
        for box in obstacles:
            self._add(box.pose.to_rigid_transform(), DrakeBox(*box.size), box.name, moving=False)
        X_WTable = RigidTransform(np.array([0.0, 0.0, -_TABLE_SIZE[2] / 2.0]))  # type: ignore[arg-type]
        self._add(X_WTable, DrakeBox(*_TABLE_SIZE), TABLE, moving=False)
        self.context = scene_graph.CreateDefaultContext()
        self.port = scene_graph.get_source_pose_port(self.source)

    def _add(
        self, X: RigidTransform, shape: DrakeBox | Cylinder, name: str, *, moving: bool, label: str | None = None
    ) -> None:
        instance = GeometryInstance(X, shape, label or name)
        instance.set_proximity_properties(ProximityProperties())
        if moving:
            gid = self.scene_graph.RegisterGeometry(self.source, self.frame, instance)
        else:
            gid = self.scene_graph.RegisterAnchoredGeometry(self.source, instance)
        self.names[gid] = name

    def distances(self, X_WT: RigidTransform) -> dict[tuple[str, str], float]:
        """The least signed distance per (mover, obstacle) pair within 5 cm, at tip pose ``X_WT``."""
        poses = FramePoseVector()
        poses.set_value(self.frame, X_WT)
        self.port.FixValue(self.context, poses)
        query = self.scene_graph.get_query_output_port().Eval(self.context)
        found: dict[tuple[str, str], float] = {}
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(_QUERY_RANGE):  # type: ignore[attr-defined]
            a, b = self.names[pair.id_A], self.names[pair.id_B]
            key = (a, b) if a.startswith("the tool") or a.startswith("the held") else (b, a)
            found[key] = min(found.get(key, math.inf), float(pair.distance))
        return found

    def sweep(self, poses: tuple[Pose, ...]) -> Sweep:
        samples = _samples(poses)
        baseline: dict[tuple[str, str], float] = {}
        least, nearest = _QUERY_RANGE, None
        for index, (along, X_WT) in enumerate(samples):
            found = self.distances(X_WT)
            if index == 0:
                baseline = found
            worst: tuple[float, tuple[str, str]] | None = None
            for key, distance in found.items():
                if distance < least:
                    least, nearest = distance, key[1]
                allowed = min(baseline.get(key, 0.0), 0.0) - TOUCH_TOLERANCE
                if distance < allowed and (worst is None or distance < worst[0]):
                    worst = (distance, key)
            if worst is not None:
                distance, (mover, obstacle) = worst
                hit = Hit(mover, obstacle, along, -distance)
                return Sweep(hit, least, nearest, samples[-1][0], index + 1)
        return Sweep(None, least, nearest, samples[-1][0], len(samples))

    def lowest_below_tip(self, R_WT: RotationMatrix) -> float:
        """How far the lowest moving point is below the tip, with the tool turned to ``R_WT``."""
        R = R_WT.matrix()
        return max((-(R @ corners)[2].min() for corners, _ in self.moving), default=0.0)

    def reach(self, R_WT: RotationMatrix) -> float:
        """The farthest a moving point is from the tip horizontally, with the tool turned to ``R_WT``."""
        R = R_WT.matrix()
        return max((float(np.hypot(*(R @ c)[:2]).max()) for c, _ in self.moving), default=0.0)


class _ArmQuery:
    """One SceneGraph: each arm link's convex piece on a frame of its own, the obstacles and the
    table anchored; the links do not collide with each other. The links' part is made once per
    arm (Drake computes each convex piece's hull when it is registered: about 40 ms); each check
    registers its obstacles in it, sweeps, and removes them again (``with``), one check at a time."""

    _cache: ClassVar[dict[int, _ArmQuery]] = {}

    @classmethod
    def of(cls, arm: ArmModel) -> _ArmQuery:
        query = cls._cache.get(id(arm))
        if query is None or query.arm is not arm:
            query = cls._cache[id(arm)] = cls(arm)
        return query

    def __init__(self, arm: ArmModel) -> None:
        self.arm = arm
        self.lock = threading.Lock()
        self.scene_graph = scene_graph = SceneGraph()
        self.source = scene_graph.RegisterSource("arm clearance")
        self.frames = [scene_graph.RegisterFrame(self.source, GeometryFrame(link.name)) for link in arm.links]
        self.names: dict[GeometryId, str] = {}
        links = GeometrySet()
        for link, frame in zip(arm.links, self.frames, strict=True):
            instance = GeometryInstance(RigidTransform(), _convex(link), link.name)
            instance.set_proximity_properties(ProximityProperties())
            gid = scene_graph.RegisterGeometry(self.source, frame, instance)
            links.Add(gid)
            self.names[gid] = link.label
        self.movers = set(self.names.values())
        scene_graph.collision_filter_manager().Apply(CollisionFilterDeclaration().ExcludeWithin(links))
        self.port = scene_graph.get_source_pose_port(self.source)
        self.context = scene_graph.CreateDefaultContext()

    @contextlib.contextmanager
    def among(self, obstacles: Sequence[Box]) -> Iterator[_ArmQuery]:
        """The query with ``obstacles`` and the table in it, for the duration of the ``with``."""
        with self.lock:
            X_WTable = RigidTransform(np.array([0.0, 0.0, -_TABLE_SIZE[2] / 2.0]))  # type: ignore[arg-type]
            anchored = [(box.pose.to_rigid_transform(), box.size, box.name) for box in obstacles]
            added = []
            try:
                for X, size, name in (*anchored, (X_WTable, _TABLE_SIZE, TABLE)):
                    instance = GeometryInstance(X, DrakeBox(*size), name)
                    instance.set_proximity_properties(ProximityProperties())
                    gid = self.scene_graph.RegisterAnchoredGeometry(self.source, instance)
                    added.append(gid)
                    self.names[gid] = name
                self.context = self.scene_graph.CreateDefaultContext()
                yield self
            finally:
                for gid in added:
                    self.scene_graph.RemoveGeometry(self.source, gid)
                    del self.names[gid]

    def sweep(self, along: Sequence[float], X_WL: np.ndarray) -> tuple[Hit | None, int]:
        """The first hit along the links' path (a contact at the start counts only if it deepens),
        and how many samples were checked."""
        baseline: dict[tuple[str, str], float] = {}
        for k in range(len(along)):
            poses = FramePoseVector()
            for frame, X in zip(self.frames, X_WL[k], strict=True):
                poses.set_value(frame, RigidTransform(X))
            self.port.FixValue(self.context, poses)
            query = self.scene_graph.get_query_output_port().Eval(self.context)
            found: dict[tuple[str, str], float] = {}
            for pair in query.ComputeSignedDistancePairwiseClosestPoints(_ARM_QUERY_RANGE):  # type: ignore[attr-defined]
                a, b = self.names[pair.id_A], self.names[pair.id_B]
                key = (a, b) if a in self.movers else (b, a)
                found[key] = min(found.get(key, math.inf), float(pair.distance))
            if k == 0:
                baseline = found
            worst: tuple[float, tuple[str, str]] | None = None
            for key, distance in found.items():
                allowed = min(baseline.get(key, 0.0), 0.0) - TOUCH_TOLERANCE
                if distance < allowed and (worst is None or distance < worst[0]):
                    worst = (distance, key)
            if worst is not None:
                distance, (mover, obstacle) = worst
                return Hit(mover, obstacle, along[k], -distance), k + 1
        return None, len(along)


_HULLS: dict[int, list[np.ndarray]] = {}  # each arm's link hulls as (n, 3) arrays, by id(arm)


def _links_may_touch(arm: ArmModel, X_WL: np.ndarray, obstacles: Sequence[Box]) -> bool:
    """Whether any link's bounding box, anywhere along the path, comes within ``TOUCH_TOLERANCE`` of
    an obstacle's or below the table top (the base link excepted: it stands on it). When none does,
    no link can hit anything, and the exact query (milliseconds a sample) is not needed."""
    hulls = _HULLS.get(id(arm))
    if hulls is None or len(hulls) != len(arm.links):
        hulls = _HULLS[id(arm)] = [np.asarray(link.hull, dtype=float) for link in arm.links]
    low = np.empty((X_WL.shape[0], len(hulls), 3))
    high = np.empty_like(low)
    for i, hull in enumerate(hulls):
        points = np.einsum("kab,nb->kna", X_WL[:, i, :3, :3], hull) + X_WL[:, i, None, :3, 3]
        low[:, i], high[:, i] = points.min(axis=1), points.max(axis=1)
    if (low[:, 1:, 2] < -TOUCH_TOLERANCE).any():
        return True
    for box in obstacles:
        corners = _corners(np.asarray(box.size, dtype=float) / 2.0, box.pose.to_rigid_transform())
        box_low, box_high = corners.min(axis=1) - TOUCH_TOLERANCE, corners.max(axis=1) + TOUCH_TOLERANCE
        if ((low <= box_high) & (high >= box_low)).all(axis=-1).any():
            return True
    return False


_CONVEX: dict[tuple[str, int], Convex] = {}  # a link's hull as a Drake shape, made once per link


def _convex(link: ArmLink) -> Convex:
    key = (link.name, hash(link.hull))
    if key not in _CONVEX:
        obj = "\n".join(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in link.hull) + "\n"
        _CONVEX[key] = Convex(InMemoryMesh(mesh_file=MemoryFile(obj, ".obj", link.name)))
    return _CONVEX[key]


def _over(start: Pose, target: Pose, query: _Query, obstacles: Sequence[Box], also: str = "") -> tuple[Pose, ...]:
    """Waypoints that rise above the obstacles near the straight way from ``start`` to ``target``
    (and above ``also``, the one an arm link would hit, wherever it is; with ``CLEAR_MARGIN``),
    travel at that height, and descend to ``target``; () if none help."""
    rotations = [start.to_rigid_transform().rotation(), target.to_rigid_transform().rotation()]
    below = max(query.lowest_below_tip(R) for R in rotations)
    reach = max(query.reach(R) for R in rotations) + CLEAR_MARGIN
    a, b = np.array(start.translation[:2]), np.array(target.translation[:2])
    way = a + np.outer(np.linspace(0.0, 1.0, max(2, int(np.linalg.norm(b - a) / SAMPLE_STEP) + 2)), b - a)
    height = max(start.translation[2], target.translation[2])
    for box in obstacles:
        corners = _corners(np.array(box.size) / 2.0, box.pose.to_rigid_transform())
        low, high = corners[:2].min(axis=1), corners[:2].max(axis=1)
        gap = np.linalg.norm(np.maximum(np.maximum(low - way, way - high), 0.0), axis=1).min()
        if gap <= reach or box.name == also:
            height = max(height, float(corners[2].max()) + CLEAR_MARGIN + below)
    if height <= max(start.translation[2], target.translation[2]) + 1e-4:
        return ()  # nothing near the way stands higher: going over it is the direct path
    waypoints = []
    if height > start.translation[2] + 1e-4:
        waypoints.append(Pose((start.translation[0], start.translation[1], height), start.orientation))
    if height > target.translation[2] + 1e-4:
        waypoints.append(Pose((target.translation[0], target.translation[1], height), target.orientation))
    return tuple(waypoints)


def _samples(poses: tuple[Pose, ...]) -> list[tuple[float, RigidTransform]]:
    """Poses every 5 mm and 3 degrees along the straight legs (slerp for orientation), with the
    tip's distance travelled to each."""
    out = [(0.0, poses[0].to_rigid_transform())]
    along = 0.0
    for p, q in itertools.pairwise(poses):
        p0, p1 = np.array(p.translation), np.array(q.translation)
        q0, q1 = _quaternion(p), _quaternion(q)
        length = float(np.linalg.norm(p1 - p0))
        angle = 2.0 * math.acos(min(1.0, abs(float(np.dot(q0.wxyz(), q1.wxyz())))))
        n = max(1, math.ceil(length / SAMPLE_STEP), math.ceil(angle / SAMPLE_ANGLE))
        for k in range(1, n + 1):
            s = k / n
            rotation = RotationMatrix(q0.slerp(s, q1))
            out.append((along + s * length, RigidTransform(rotation, p0 + s * (p1 - p0))))
        along += length
    return out


def _quaternion(pose: Pose) -> DrakeQuaternion:
    x, y, z, w = pose.orientation
    return DrakeQuaternion(w, x, y, z)


def _corners(half: np.ndarray, X: RigidTransform) -> np.ndarray:
    """The 8 corners (3 x 8) of a box of half-extents ``half`` placed at ``X``."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float).T
    corners: np.ndarray = X.rotation().matrix() @ (signs * half[:, None]) + X.translation()[:, None]
    return corners


def _compose(a: Pose, b: Pose) -> Pose:
    return Pose.from_rigid_transform(a.to_rigid_transform() @ b.to_rigid_transform())


def _inverse(a: Pose) -> Pose:
    return Pose.from_rigid_transform(a.to_rigid_transform().inverse())
