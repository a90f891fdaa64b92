"""The twin's scene as typed data: frozen dataclasses loaded from a YAML file.

A scene is everything the builder needs besides the Panda itself: the table,
the bricks (with the paper's Table I attributes), the fixed workspace camera,
the tool on the hand, the grasp model's parameters, the robot's home tip pose
and the workspace bounds Cartesian goals must stay in. ``scenes/default.yaml``
is the paper's six-brick scene; ``load_scene(path)`` loads any other.

Frames and units (SI throughout: m, rad, kg, s): world W with the robot base
at the origin, x forward, y left, z up, table top at z = 0. A brick's frame O
sits at its centre with its axes along the box's edges; ``size`` is the box's
extent along O's x, y, z. A brick in a scene file rests upright on the table:
its initial pose is (x, y, size_z / 2) with yaw about W's z (``yaw_deg`` in degrees, or ``yaw`` in rad).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from instructo.errors import RobotError
from instructo.geometry import Pose, Vector3, as_vector3
from instructo.robot.interface import ObjectSpec

__all__ = [
    "BrickSpec",
    "CameraSpec",
    "GraspSpec",
    "Scene",
    "SceneError",
    "TableSpec",
    "ToolSpec",
    "WorkspaceSpec",
    "default_scene_path",
    "load_scene",
]

RGBA = tuple[float, float, float, float]


class SceneError(RobotError):
    """A scene file is missing, malformed or describes an impossible scene."""


def default_scene_path() -> Path:
    """The paper's scene, shipped with instructo."""
    return Path(__file__).with_name("scenes") / "default.yaml"


@dataclass(frozen=True)
class TableSpec:
    size: Vector3  # m; the top face is at z = 0
    center_xy: tuple[float, float]  # m, in W
    rgba: RGBA


@dataclass(frozen=True)
class BrickSpec:
    """A brick: a box with its Table I attributes, resting upright on the table at ``position_xy``."""

    name: str
    color: str
    rgba: RGBA
    size: Vector3  # m, along the brick frame O's axes
    position_xy: tuple[float, float]  # m, in W
    yaw: float = 0.0  # rad about W's z
    mass: float = 0.1  # kg

    @property
    def initial_pose(self) -> Pose:
        """X_WO at the start: resting on the table."""
        half = self.yaw / 2.0
        x, y = self.position_xy
        return Pose((x, y, self.size[2] / 2.0), (0.0, 0.0, math.sin(half), math.cos(half)))

    @property
    def object_spec(self) -> ObjectSpec:
        """The paper's Table I attributes, in the brick's own frame O."""
        hx, hy, hz = (s / 2.0 for s in self.size)
        affordances: tuple[Vector3, ...] = (
            (0.0, 0.0, hz),  # top-face centre: the key point when upright
            (hx, 0.0, 0.0),  # side-face centres
            (-hx, 0.0, 0.0),
            (0.0, hy, 0.0),
            (0.0, -hy, 0.0),
            (hx, hy, 0.0),  # midpoints of the vertical edges (Table I's [0.02, 0.02, 0])
            (-hx, hy, 0.0),
            (-hx, -hy, 0.0),
            (hx, -hy, 0.0),
            (0.0, 0.0, -hz),  # bottom-face centre: the key point when upside down
        )
        corners = tuple((sx * hx, sy * hy, sz * hz) for sz, sx, sy in itertools.product((1.0, -1.0), repeat=3))
        return ObjectSpec(
            name=self.name,
            color=self.color,
            size=self.size,
            centroid=(0.0, 0.0, 0.0),
            affordances=affordances,
            mesh=corners,
            mass=self.mass,
        )


@dataclass(frozen=True)
class CameraSpec:
    """The fixed workspace camera (the paper's static RealSense), looking from ``position`` at ``target``."""

    position: Vector3  # m, in W
    target: Vector3  # m, in W
    width: int = 640
    height: int = 480
    fov_y: float = math.radians(45.0)  # rad


@dataclass(frozen=True)
class ToolSpec:
    """The custom tool on the Panda hand, in the hand frame H (z out of the flange).

    A suction rod and cup on H's z axis end at ``tip_offset``, beyond the (open,
    fixed) fingers; the wrist camera housing is a box beside the hand."""

    tip_offset: float = 0.16  # m, along H's z: the suction tip, origin of the tool frame T
    rod_radius: float = 0.008
    cup_radius: float = 0.012
    cup_length: float = 0.02
    camera_size: Vector3 = (0.025, 0.09, 0.025)
    camera_position: Vector3 = (0.055, 0.0, 0.035)  # box centre in H


@dataclass(frozen=True)
class GraspSpec:
    """The paper's vacuum model: lock after the tip stays within ``distance_threshold`` of an object's
    surface for ``lock_time``; release after suction has been off for ``release_time``."""

    distance_threshold: float = 0.002  # m
    lock_time: float = 0.1  # s
    release_time: float = 0.1  # s


@dataclass(frozen=True)
class WorkspaceSpec:
    """An axis-aligned box in W the tool tip must stay in (goals outside it are rejected)."""

    min: Vector3 = (-0.2, -0.7, 0.0)
    max: Vector3 = (0.9, 0.7, 0.9)

    def contains(self, p: Sequence[float]) -> bool:
        return all(lo <= v <= hi for lo, v, hi in zip(self.min, p, self.max, strict=True))


@dataclass(frozen=True)
class Scene:
    name: str
    table: TableSpec
    bricks: tuple[BrickSpec, ...]
    camera: CameraSpec
    home_tip: Pose  # X_WT the robot starts at
    tool: ToolSpec = field(default_factory=ToolSpec)
    grasp: GraspSpec = field(default_factory=GraspSpec)
    workspace: WorkspaceSpec = field(default_factory=WorkspaceSpec)
    targets: Mapping[str, tuple[float, float]] = field(default_factory=dict)  # demo goals: brick -> (x, y)

    def brick(self, name: str) -> BrickSpec:
        for brick in self.bricks:
            if brick.name == name:
                return brick
        raise SceneError(f"no brick {name!r} in scene {self.name!r}; known: {', '.join(self.brick_names)}")

    @property
    def brick_names(self) -> tuple[str, ...]:
        return tuple(brick.name for brick in self.bricks)

    def object_specs(self) -> tuple[ObjectSpec, ...]:
        return tuple(brick.object_spec for brick in self.bricks)


# --- loading ---------------------------------------------------------------------------------


def load_scene(path: Path | str | None = None) -> Scene:
    """Load a scene file (default: the paper's scene); raises SceneError saying what is wrong."""
    scene_path = Path(path) if path is not None else default_scene_path()
    try:
        data = yaml.safe_load(scene_path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise SceneError(f"cannot read scene file {scene_path}: {exc}") from exc
    if not isinstance(data, dict):
        raise SceneError(f"scene file {scene_path} must hold a mapping")
    try:
        scene = _scene_from_dict(data, default_name=scene_path.stem)
    except (KeyError, TypeError, ValueError) as exc:
        raise SceneError(f"scene file {scene_path}: {exc!r}") from exc
    _validate(scene)
    return scene


def _scene_from_dict(data: Mapping[str, Any], default_name: str) -> Scene:
    table = data["table"]
    home = data["home_tip"]
    camera = data["camera"]
    return Scene(
        name=str(data.get("name", default_name)),
        table=TableSpec(as_vector3(table["size"]), _xy(table["center_xy"]), _rgba(table["rgba"])),
        bricks=tuple(
            BrickSpec(
                name=str(b["name"]),
                color=str(b["color"]),
                rgba=_rgba(b["rgba"]),
                size=as_vector3(b["size"]),
                position_xy=_xy(b["position_xy"]),
                yaw=_yaw(b),
                mass=float(b.get("mass", 0.1)),
            )
            for b in data["bricks"]
        ),
        camera=CameraSpec(
            position=as_vector3(camera["position"]),
            target=as_vector3(camera["target"]),
            width=int(camera.get("width", 640)),
            height=int(camera.get("height", 480)),
            fov_y=float(camera.get("fov_y", math.radians(45.0))),
        ),
        home_tip=Pose(tuple(home["translation"]), tuple(home.get("orientation", (0.0, 0.0, 0.0, 1.0)))),
        tool=_dataclass_from(ToolSpec, data.get("tool", {})),
        grasp=_dataclass_from(GraspSpec, data.get("grasp", {})),
        workspace=_dataclass_from(WorkspaceSpec, data.get("workspace", {})),
        targets={str(k): _xy(v) for k, v in (data.get("targets") or {}).items()},
    )


def _dataclass_from(cls: type, values: Mapping[str, Any]) -> Any:
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = set(values) - known
    if unknown:
        raise ValueError(f"unknown {cls.__name__} keys {sorted(unknown)}; known: {sorted(known)}")
    converted = {k: as_vector3(v) if isinstance(v, list) else float(v) for k, v in values.items()}
    return cls(**converted)


def _yaw(brick: Mapping[str, Any]) -> float:
    """A brick's yaw about W's z, rad: ``yaw_deg`` (degrees) or ``yaw`` (rad), not both."""
    if "yaw_deg" in brick and "yaw" in brick:
        raise ValueError(f"brick {brick.get('name')!r}: give yaw_deg (degrees) or yaw (rad), not both")
    if "yaw_deg" in brick:
        return math.radians(float(brick["yaw_deg"]))
    return float(brick.get("yaw", 0.0))


def _xy(values: Sequence[float]) -> tuple[float, float]:
    x, y = (float(v) for v in values)
    return (x, y)


def _rgba(values: Sequence[float]) -> RGBA:
    r, g, b, a = (float(v) for v in values)
    return (r, g, b, a)


def _validate(scene: Scene) -> None:
    names = scene.brick_names
    if len(set(names)) != len(names):
        raise SceneError(f"scene {scene.name!r}: brick names must be unique, got {names}")
    for brick in scene.bricks:
        if min(brick.size) <= 0 or brick.mass <= 0:
            raise SceneError(f"brick {brick.name!r}: size and mass must be positive")
    for a, b in itertools.combinations(scene.bricks, 2):
        if _footprints_overlap(a.position_xy, a.size, b.position_xy, b.size):
            raise SceneError(f"bricks {a.name!r} and {b.name!r} overlap")
    unknown = set(scene.targets) - set(names)
    if unknown:
        raise SceneError(f"targets name unknown bricks {sorted(unknown)}; known: {', '.join(names)}")
    tool = scene.tool
    if tool.tip_offset <= tool.cup_length or min(tool.rod_radius, tool.cup_radius) <= 0:
        raise SceneError("tool: tip_offset must exceed cup_length and radii must be positive")


def _footprints_overlap(a_xy: tuple[float, float], a_size: Vector3, b_xy: tuple[float, float], b_size: Vector3) -> bool:
    """Conservative: the footprints' circumscribed circles (any yaw) intersect."""
    ra = math.hypot(a_size[0], a_size[1]) / 2.0
    rb = math.hypot(b_size[0], b_size[1]) / 2.0
    return math.dist(a_xy, b_xy) < ra + rb
