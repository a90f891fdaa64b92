"""The twin's scene as typed data: frozen dataclasses loaded from a YAML file.

A scene is everything the builder needs besides the Panda itself: the table,
the objects (boxes, cylinders and meshes with the paper's Table I attributes;
fixtures welded to the table, with named places), the fixed workspace camera,
the tool on the hand, the grasp model's parameters, the robot's home tip pose
and the workspace bounds Cartesian goals must stay in. ``scenes/default.yaml``
is the paper's six-brick scene; ``load_scene(path)`` loads any other.

    scene file --yaml--> sections --scene_objects.parse_object / parse_brick--> SceneObject
               --checks (names, overlaps, colours the camera can segment)--> Scene

Frames and units (SI throughout: m, rad, kg, s): world W with the robot base
at the origin, x forward, y left, z up, table top at z = 0. An object rests
upright on the table at ``position_xy``, turned about W's z by its optional
``yaw_deg`` (degrees, from -360 to 360; or ``yaw`` in radians, not both); its
frame O is described in ``scene_objects``. ``bricks:`` entries are a
shorthand for boxes with the paper's ten Table I affordances; ``objects:``
entries name their ``shape``. Every mistake is a ``SceneError`` naming the
file, the object and the field, and saying what is allowed. Whether each
place can be reached with the tool pointing down is checked when the twin is
built (it needs the arm's kinematics).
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
from instructo.perception import ColorWindow
from instructo.robot.calibration import read_calibration
from instructo.robot.interface import ObjectSpec
from instructo.robot.twin.camera_noise import NOISE_MODELS
from instructo.robot.twin.scene_objects import ObjectError, SceneObject, footprints_overlap, parse_brick, parse_object

__all__ = [
    "SECTIONS",
    "BrickSpec",
    "CameraSpec",
    "GraspSpec",
    "Scene",
    "SceneError",
    "SceneObject",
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


#: The older name of ``SceneObject`` (every object was a brick then).
BrickSpec = SceneObject

#: The sections a scene file may have.
SECTIONS = ("name", "table", "bricks", "objects", "camera", "home_tip", "tool", "grasp", "workspace", "targets")


@dataclass(frozen=True)
class CameraSpec:
    """The fixed workspace camera (the paper's static RealSense), looking from ``position`` at ``target``."""

    position: Vector3  # m, in W
    target: Vector3  # m, in W
    width: int = 640
    height: int = 480
    fov_y: float = math.radians(45.0)  # rad
    # the calibration file the scene names (``calibration:``, relative to the scene file), and the pose X_WC
    # it holds once ``instructo calibrate-camera`` wrote it: what perception takes for the camera's pose.
    # The twin's camera itself stays at ``position``, looking at ``target`` (the truth a calibration finds).
    calibration: Path | None = None
    calibrated: Pose | None = None
    noise: str = "none"  # the camera model degrading its frames (camera_noise.NOISE_MODELS); none: exact
    seed: int = 0  # the noise's seed: the same seed, the same frames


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
    """``objects``: every object, in the file's order (its ``bricks:`` first, then its ``objects:``)."""

    name: str
    table: TableSpec
    objects: tuple[SceneObject, ...]
    camera: CameraSpec
    home_tip: Pose  # X_WT the robot starts at
    tool: ToolSpec = field(default_factory=ToolSpec)
    grasp: GraspSpec = field(default_factory=GraspSpec)
    workspace: WorkspaceSpec = field(default_factory=WorkspaceSpec)
    targets: Mapping[str, tuple[float, float]] = field(default_factory=dict)  # demo goals: object -> (x, y) in W

    @property
    def bricks(self) -> tuple[SceneObject, ...]:
        """The movable objects (the twin's free bodies, what the vacuum can hold), in scene order."""
        return tuple(o for o in self.objects if not o.fixed)

    @property
    def fixtures(self) -> tuple[SceneObject, ...]:
        """The fixed objects: welded to the table, never moved, always obstacles."""
        return tuple(o for o in self.objects if o.fixed)

    def brick(self, name: str) -> SceneObject:
        """A movable object by name."""
        for brick in self.bricks:
            if brick.name == name:
                return brick
        raise SceneError(f"no movable object {name!r} in scene {self.name!r}; known: {', '.join(self.brick_names)}")

    def object(self, name: str) -> SceneObject:
        """Any object (movable or fixed) by name."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise SceneError(f"no object {name!r} in scene {self.name!r}; known: {', '.join(self.object_names)}")

    @property
    def brick_names(self) -> tuple[str, ...]:
        return tuple(brick.name for brick in self.bricks)

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(obj.name for obj in self.objects)

    def object_specs(self) -> tuple[ObjectSpec, ...]:
        """Every object's Table I attributes: the movable ones, then the fixtures."""
        return tuple(o.object_spec for o in self.bricks + self.fixtures)


# --- loading ---------------------------------------------------------------------------------


def shipped_scenes() -> list[str]:
    """The names of the cells instructo ships (``scenes/*.yaml``): ``default``, ``tray``."""
    return sorted(p.stem for p in default_scene_path().parent.glob("*.yaml"))


def scene_file(path: Path | str | None) -> Path:
    """The file a scene argument names: a path, or the name of a shipped cell (``"tray"``)."""
    if path is None:
        return default_scene_path()
    given = Path(path)
    if given.suffix or given.exists():
        return given
    shipped = default_scene_path().parent / f"{given.name}.yaml"
    if shipped.exists():
        return shipped
    raise SceneError(
        f"no scene file {given} and no shipped cell named {given.name!r}; shipped: {', '.join(shipped_scenes())}"
    )


def load_scene(path: Path | str | None = None) -> Scene:
    """Load a scene file, or a shipped cell by name (default: the paper's scene); raises SceneError
    saying what is wrong."""
    scene_path = scene_file(path)
    try:
        data = yaml.safe_load(scene_path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise SceneError(f"cannot read scene file {scene_path}: {exc}") from exc
    if not isinstance(data, dict):
        raise SceneError(f"scene file {scene_path} must hold a mapping")
    unknown = [k for k in data if k not in SECTIONS]
    if unknown:
        raise SceneError(
            f"scene file {scene_path}: unknown section {', '.join(map(repr, unknown))}; allowed: {', '.join(SECTIONS)}"
        )
    missing = [k for k in ("table", "camera", "home_tip") if k not in data]
    if missing:
        raise SceneError(f"scene file {scene_path}: missing section {', '.join(missing)}")
    if "bricks" not in data and "objects" not in data:
        raise SceneError(f"scene file {scene_path}: no objects; give an objects: list (or bricks:, the paper's boxes)")
    try:
        objects = _objects(data, scene_path.parent)
        _check_objects(objects)
        scene = _scene_from_dict(data, objects, default_name=scene_path.stem, folder=scene_path.parent)
    except ObjectError as exc:
        raise SceneError(f"scene file {scene_path}: {exc}") from exc
    except (KeyError, TypeError, ValueError) as exc:
        raise SceneError(f"scene file {scene_path}: {exc!r}") from exc
    try:
        _validate(scene)
    except SceneError as exc:
        raise SceneError(f"scene file {scene_path}: {exc}") from exc
    return scene


def _objects(data: Mapping[str, Any], folder: Path) -> tuple[SceneObject, ...]:
    found = []
    for section, parse in (("bricks", None), ("objects", folder)):
        entries = data.get(section) or []
        if not isinstance(entries, list):
            raise ObjectError(f"{section} must be a list of entries, got {entries!r}")
        for index, entry in enumerate(entries):
            found.append(parse_brick(entry, index) if parse is None else parse_object(entry, index, parse))
    return tuple(found)


def _check_objects(objects: Sequence[SceneObject]) -> None:
    """Unique names, no two objects overlapping, and a colour the camera can segment for every movable one."""
    seen: set[str] = set()
    for obj in objects:
        if obj.name in seen:
            raise ObjectError(
                f"object {obj.name!r}, field name: two objects are named {obj.name!r}; names must be unique"
            )
        seen.add(obj.name)
    for a, b in itertools.combinations(objects, 2):
        if footprints_overlap(a, b):
            raise ObjectError(
                f"objects {a.name!r} and {b.name!r} overlap: their outlines on the table intersect "
                "(every object rests on the table at its position_xy; move one)"
            )
    markers: dict[tuple[str, int], str] = {}
    for obj in objects:
        if obj.marker is None:
            continue
        key = (obj.marker.dictionary.replace("H", "h"), obj.marker.id)
        if key in markers:
            raise ObjectError(
                f"object {obj.name!r}, field marker.id: {markers[key]!r} carries marker {obj.marker.id} of "
                f"{obj.marker.dictionary} too; each object needs a marker of its own (the camera could not tell "
                "them apart)"
            )
        markers[key] = obj.name
    window = ColorWindow()
    for obj in objects:
        if obj.fixed or obj.marker is not None:
            continue  # a fixture's pose comes from the scene, a marked object's from its marker: no colour needed
        problem = window.unsegmentable(obj.rgba[:3])
        if problem:
            raise ObjectError(
                f"object {obj.name!r}, field rgba: the camera cannot segment {list(obj.rgba)}: {problem}; "
                "give it a saturated, not too dark colour (saturation at least "
                f"{window.min_saturation:g}, value at least {window.min_value:g}), give it a marker, "
                "or make it fixed: true"
            )
        for other in objects:
            if (
                other.fixed
                and window.unsegmentable(other.rgba[:3]) is None
                and window.same_hue(obj.rgba[:3], other.rgba[:3])
            ):
                raise ObjectError(
                    f"object {obj.name!r}, field rgba: its hue is within {window.hue_tolerance:g} degrees of the "
                    f"fixture {other.name!r}'s, so the camera cannot tell them apart; give one of them another hue"
                )


def _scene_from_dict(
    data: Mapping[str, Any], objects: tuple[SceneObject, ...], default_name: str, folder: Path
) -> Scene:
    table = data["table"]
    home = data["home_tip"]
    camera = data["camera"]
    return Scene(
        name=str(data.get("name", default_name)),
        table=TableSpec(as_vector3(table["size"]), _xy(table["center_xy"]), _rgba(table["rgba"])),
        objects=objects,
        camera=_camera(camera, folder),
        home_tip=Pose(tuple(home["translation"]), tuple(home.get("orientation", (0.0, 0.0, 0.0, 1.0)))),
        tool=_dataclass_from(ToolSpec, data.get("tool", {})),
        grasp=_dataclass_from(GraspSpec, data.get("grasp", {})),
        workspace=_dataclass_from(WorkspaceSpec, data.get("workspace", {})),
        targets={str(k): _target(v, objects) for k, v in (data.get("targets") or {}).items()},
    )


def _camera(camera: Mapping[str, Any], folder: Path) -> CameraSpec:
    """The camera entry; ``calibration``: a file relative to the scene's folder (read when it exists)."""
    calibration, calibrated = None, None
    if camera.get("calibration") is not None:
        calibration = (folder / str(camera["calibration"])).resolve()
        if calibration.exists():
            calibrated = read_calibration(calibration).X_WC
    return CameraSpec(
        position=as_vector3(camera["position"]),
        target=as_vector3(camera["target"]),
        width=int(camera.get("width", 640)),
        height=int(camera.get("height", 480)),
        fov_y=float(camera.get("fov_y", math.radians(45.0))),
        calibration=calibration,
        calibrated=calibrated,
        noise=_camera_noise(camera.get("noise", "none")),
        seed=int(camera.get("seed", 0)),
    )


def _camera_noise(value: Any) -> str:
    """A camera model's name, checked (``camera: {noise: d415}``)."""
    if value is None or value is False:  # YAML reads a bare ``none`` as the string, ``null``/``off`` as these
        return "none"
    if not isinstance(value, str) or value not in NOISE_MODELS:
        raise ObjectError(f"camera, field noise: unknown camera model {value!r}; allowed: {', '.join(NOISE_MODELS)}")
    return value


def _target(value: Any, objects: Sequence[SceneObject]) -> tuple[float, float]:
    """A demo goal: (x, y) in W, or a place, ``"tray.slot1"``, where that place is in W at the start."""
    if not isinstance(value, str):
        return _xy(value)
    owner, _, place = value.partition(".")
    found = next((o for o in objects if o.name == owner), None)
    if found is None or not place:
        raise ValueError(f"target {value!r}: a place is 'object.place', of an object of this scene")
    try:
        point = found.place(place)
    except KeyError as exc:
        raise ValueError(f"target {value!r}: {exc.args[0]}") from None
    x, y, _ = found.initial_pose.to_rigid_transform().multiply(point)
    return (float(x), float(y))


def _dataclass_from(cls: type, values: Mapping[str, Any]) -> Any:
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = set(values) - known
    if unknown:
        raise ValueError(f"unknown {cls.__name__} keys {sorted(unknown)}; known: {sorted(known)}")
    converted = {k: as_vector3(v) if isinstance(v, list) else float(v) for k, v in values.items()}
    return cls(**converted)


def _xy(values: Sequence[float]) -> tuple[float, float]:
    x, y = (float(v) for v in values)
    return (x, y)


def _rgba(values: Sequence[float]) -> RGBA:
    r, g, b, a = (float(v) for v in values)
    return (r, g, b, a)


def _validate(scene: Scene) -> None:
    names = scene.brick_names
    unknown = set(scene.targets) - set(names)
    if unknown:
        raise SceneError(f"targets name unknown movable objects {sorted(unknown)}; known: {', '.join(names)}")
    tool = scene.tool
    if tool.tip_offset <= tool.cup_length or min(tool.rod_radius, tool.cup_radius) <= 0:
        raise SceneError("tool: tip_offset must exceed cup_length and radii must be positive")
