"""The Franka Panda model: PyPI ``example-robot-data``'s URDF, made loadable by Drake once, cached.

Drake rejects the package's STL and DAE meshes as shipped, so at first use the
visual DAE meshes are converted to OBJ (one ``.mtl`` per link, materials
named after the link, vertex normals included) and the URDF is rewritten next
to them into a cache folder::

    <cache_dir>/panda-<key>/panda.urdf
    <cache_dir>/panda-<key>/meshes/<link>.obj, <link>.mtl

``<key>`` hashes the source URDF and this converter's version, so a new
package release or converter reconverts. Two processes may convert at once:
each writes into its own temporary folder and renames it into place; the
loser throws its copy away. Nothing here is committed to the repository.

What the rewrite changes, and why:

- mesh paths point at the converted OBJ files;
- the arm's links (``panda_link0`` .. ``panda_link7``) keep their collision geometry as one convex
  piece each: the URDF's own collision STL (already convex), its hull written as
  ``meshes/collision/<link>.obj`` and declared convex (``drake:declare_convex``) with rigid
  hydroelastic properties and the bricks' friction, so an arm that meets an object pushes it;
  ``ARM_LINKS`` lists them with names for people (``ARM_LINK_LABELS``). The hand and the fingers
  lose theirs: the tool geometry the builder adds to the hand stands for them;
- the two finger joints become fixed joints at full opening (4 cm each), so
  the fingers stay clear of a 4 x 4 cm brick under the suction cup;
- a ``<transmission>`` per arm joint, so Drake creates actuators; Drake then
  takes each actuator's effort limit from the joint's ``<limit effort>``;
- ROS-only elements (``safety_controller``, unknown ``dynamics`` attributes)
  are dropped so Drake's parser has nothing to warn about.

Inertias, joint position and velocity limits, and effort limits are the URDF's own.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Cylinder,
    ProximityProperties,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, Frame, ModelInstanceIndex, RigidBody

from instructo.errors import RobotError
from instructo.robot.interface import ToolPart
from instructo.robot.twin.scene import ToolSpec

__all__ = [
    "ARM_JOINTS",
    "ARM_LINKS",
    "ARM_LINK_LABELS",
    "FINGER_OPENING",
    "X_HT",
    "PandaModel",
    "PandaParts",
    "add_panda",
    "default_cache_dir",
    "link_hull",
    "prepare_panda_model",
    "source_urdf_path",
]

CONVERTER_VERSION = "2"  # 2: the arm's links keep their (convex) collision geometry
ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
ARM_LINKS: tuple[str, ...] = tuple(f"panda_link{i}" for i in range(8))
# What a refusal calls each link: "the forearm (panda_link5) would hit pillar ..."
ARM_LINK_LABELS: dict[str, str] = {
    "panda_link0": "the base",
    "panda_link1": "the shoulder",
    "panda_link2": "the upper shoulder",
    "panda_link3": "the upper arm",
    "panda_link4": "the elbow",
    "panda_link5": "the forearm",
    "panda_link6": "the wrist",
    "panda_link7": "the flange",
}
_DRAKE_NS = "http://drake.mit.edu"
ET.register_namespace("drake", _DRAKE_NS)
FINGER_OPENING = 0.04  # m, each finger's travel from the hand's centre plane (the URDF's upper limit)
_FINGER_JOINT_SIGNS = {"panda_finger_joint1": 1.0, "panda_finger_joint2": -1.0}
_PACKAGE_PREFIX = "package://example-robot-data/"


@dataclass(frozen=True)
class PandaModel:
    """A Drake-loadable Panda: ``urdf`` inside its cache folder; ``converted`` is True when this
    call did the conversion (False: re-used a previous one)."""

    urdf: Path
    converted: bool


def default_cache_dir() -> Path:
    """``$INSTRUCTO_CACHE`` if set, else ``~/.cache/instructo``."""
    env = os.environ.get("INSTRUCTO_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "instructo"


def _share_dir() -> Path:
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as exc:
        raise RobotError("the Panda model needs the PyPI package example-robot-data") from exc
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))


def source_urdf_path() -> Path:
    """The shipped ``panda.urdf`` inside example-robot-data."""
    path = _share_dir() / "robots" / "panda_description" / "urdf" / "panda.urdf"
    if not path.is_file():
        raise RobotError(f"example-robot-data has no Panda URDF at {path}")
    return path


def prepare_panda_model(cache_dir: Path | None = None) -> PandaModel:
    """Convert the Panda once into ``cache_dir`` (default: ``default_cache_dir()``) and return it."""
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    source = source_urdf_path()
    key = hashlib.sha256(source.read_bytes() + CONVERTER_VERSION.encode()).hexdigest()[:12]
    final = cache / f"panda-{key}"
    if (final / "panda.urdf").is_file():
        return PandaModel(final / "panda.urdf", converted=False)
    cache.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".panda-", dir=cache))
    try:
        _convert(source, staging)
        try:
            staging.rename(final)
        except OSError:
            if not (final / "panda.urdf").is_file():  # not a lost race: a real failure
                raise
            return PandaModel(final / "panda.urdf", converted=False)
    except Exception as exc:
        raise RobotError(f"could not convert the Panda model into {cache}: {exc}") from exc
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return PandaModel(final / "panda.urdf", converted=True)


# --- conversion ------------------------------------------------------------------------------


def _convert(source: Path, out: Path) -> None:
    share = _share_dir()
    tree = ET.parse(source)
    robot = tree.getroot()
    (out / "meshes").mkdir()
    converted: dict[str, str] = {}
    (out / "meshes" / "collision").mkdir()
    for link in robot.findall("link"):
        for collision in link.findall("collision"):
            link.remove(collision)
            if link.get("name") in ARM_LINKS:
                link.append(_convex_collision(collision, share, out))
        for visual in link.findall("visual"):
            for mesh in visual.iter("mesh"):
                filename = mesh.get("filename", "")
                if not filename.startswith(_PACKAGE_PREFIX):
                    raise RobotError(f"unexpected mesh reference {filename!r}")
                if filename not in converted:
                    stem = Path(filename).stem
                    _write_obj(share / filename[len(_PACKAGE_PREFIX) :], out / "meshes", stem)
                    converted[filename] = f"meshes/{stem}.obj"
                mesh.set("filename", converted[filename])
    for joint in robot.findall("joint"):
        for element in joint.findall("safety_controller"):
            joint.remove(element)
        for dynamics in joint.findall("dynamics"):
            for attribute in list(dynamics.attrib):
                if attribute not in ("damping", "friction"):
                    del dynamics.attrib[attribute]
        name = joint.get("name", "")
        if name in _FINGER_JOINT_SIGNS:
            _fix_finger(joint, _FINGER_JOINT_SIGNS[name] * FINGER_OPENING)
    for joint_name in ARM_JOINTS:
        robot.append(_transmission(joint_name))
    tree.write(out / "panda.urdf", encoding="unicode", xml_declaration=True)


def _convex_collision(collision: ET.Element, share: Path, out: Path) -> ET.Element:
    """The collision element again, its mesh the convex hull of the shipped STL as an OBJ, declared
    convex, with rigid hydroelastic contact and the bricks' friction and dissipation."""
    import trimesh  # imported here: only the first run converts

    mesh = collision.find("geometry/mesh")
    filename = mesh.get("filename", "") if mesh is not None else ""
    if mesh is None or not filename.startswith(_PACKAGE_PREFIX):
        raise RobotError(f"unexpected collision geometry {ET.tostring(collision, encoding='unicode')!r}")
    shipped = trimesh.load(share / filename[len(_PACKAGE_PREFIX) :], force="mesh")
    assert isinstance(shipped, trimesh.Trimesh)  # force="mesh" makes one mesh of any mesh file
    hull = shipped.convex_hull
    stem = Path(filename).stem
    lines = [f"# convex hull of example-robot-data collision/{Path(filename).name}, by instructo"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in np.asarray(hull.vertices, dtype=float)]
    lines += [f"f {a} {b} {c}" for a, b, c in np.asarray(hull.faces, dtype=np.int64) + 1]
    (out / "meshes" / "collision" / f"{stem}.obj").write_text("\n".join(lines) + "\n")
    mesh.set("filename", f"meshes/collision/{stem}.obj")
    ET.SubElement(mesh, f"{{{_DRAKE_NS}}}declare_convex")
    properties = ET.SubElement(collision, f"{{{_DRAKE_NS}}}proximity_properties")
    ET.SubElement(properties, f"{{{_DRAKE_NS}}}rigid_hydroelastic")
    ET.SubElement(properties, f"{{{_DRAKE_NS}}}mu_static", value="0.8")
    ET.SubElement(properties, f"{{{_DRAKE_NS}}}mu_dynamic", value="0.6")
    ET.SubElement(properties, f"{{{_DRAKE_NS}}}hunt_crossley_dissipation", value="3.0")
    return collision


def link_hull(urdf: Path, link: str) -> np.ndarray:
    """The convex collision piece of one of ``ARM_LINKS`` in its link frame: vertices (N x 3), m."""
    path = urdf.parent / "meshes" / "collision" / f"{link.removeprefix('panda_')}.obj"
    rows = [line.split()[1:4] for line in path.read_text().splitlines() if line.startswith("v ")]
    return np.array(rows, dtype=float)


def _fix_finger(joint: ET.Element, offset_y: float) -> None:
    """Turn a prismatic finger joint into a fixed joint at ``offset_y`` along the hand's y."""
    origin = joint.find("origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    xyz[1] += offset_y
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics"):
        for element in joint.findall(tag):
            joint.remove(element)
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    origin.set("xyz", " ".join(repr(v) for v in xyz))


def _transmission(joint_name: str) -> ET.Element:
    transmission = ET.Element("transmission", name=f"{joint_name}_transmission")
    ET.SubElement(transmission, "type").text = "transmission_interface/SimpleTransmission"
    joint = ET.SubElement(transmission, "joint", name=joint_name)
    ET.SubElement(joint, "hardwareInterface").text = "hardware_interface/EffortJointInterface"
    actuator = ET.SubElement(transmission, "actuator", name=f"{joint_name}_motor")
    ET.SubElement(actuator, "mechanicalReduction").text = "1"
    return transmission


def _write_obj(source: Path, folder: Path, stem: str) -> None:
    """One OBJ (positions, normals, faces grouped by material) and its own ``<stem>.mtl``."""
    import trimesh  # imported here: only the first run converts

    scene = trimesh.load(source, force="scene")
    assert isinstance(scene, trimesh.Scene)  # force="scene" makes one of any mesh file
    groups: dict[tuple[int, ...], list[trimesh.Trimesh]] = {}
    for mesh in scene.dump():
        assert isinstance(mesh, trimesh.Trimesh)  # a robot's visual meshes: triangles only
        groups.setdefault(_rgba(mesh), []).append(mesh)
    obj = [f"# converted from example-robot-data {source.name} by instructo", f"mtllib {stem}.mtl"]
    mtl = [f"# materials of {stem}.obj"]
    offset = 0
    for index, (rgba, meshes) in enumerate(sorted(groups.items())):
        material = f"{stem}_material_{index}"
        r, g, b, a = (c / 255.0 for c in rgba)
        mtl += [f"newmtl {material}", f"Kd {r:.4f} {g:.4f} {b:.4f}", "Ka 0 0 0", "Ks 0.2 0.2 0.2", "Ns 20"]
        mtl.append(f"d {a:.4f}")
        obj.append(f"o {material}")
        chunk_v, chunk_n, chunk_f = [], [], []
        for mesh in meshes:
            vertices = np.asarray(mesh.vertices, dtype=float)
            faces = np.asarray(mesh.faces, dtype=np.int64)
            chunk_v.append(vertices)
            chunk_n.append(_vertex_normals(vertices, faces))
            chunk_f.append(faces + offset + sum(len(v) for v in chunk_v[:-1]))
        vertices = np.vstack(chunk_v)
        obj += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
        obj += [f"vn {x:.5f} {y:.5f} {z:.5f}" for x, y, z in np.vstack(chunk_n)]
        obj.append(f"usemtl {material}")
        obj += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in np.vstack(chunk_f) + 1]
        offset += len(vertices)
    (folder / f"{stem}.obj").write_text("\n".join(obj) + "\n")
    (folder / f"{stem}.mtl").write_text("\n".join(mtl) + "\n")


def _rgba(mesh: object) -> tuple[int, ...]:
    visual = getattr(mesh, "visual", None)
    material = getattr(visual, "material", None)
    material_color = getattr(material, "main_color", None)
    color = getattr(visual, "main_color", (200, 200, 200, 255)) if material_color is None else material_color
    return tuple(int(c) for c in color)


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (unit length; +z for a vertex no face touches)."""
    corners = vertices[faces]
    face_normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 1e-12, normals / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])
    return normals


# --- the model in a plant --------------------------------------------------------------------


@dataclass(frozen=True)
class PandaParts:
    """What ``add_panda`` added: the model instance, the hand body and the tool frame T."""

    instance: ModelInstanceIndex
    hand: RigidBody
    tip_frame: Frame


def X_HT(tool: ToolSpec) -> RigidTransform:
    """The tool frame T in the hand frame H: at the suction tip, turned so that T is aligned with W
    when the hand points straight down in the Panda's ready posture (H's x along W's x)."""
    return RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, tool.tip_offset])  # type: ignore[no-any-return, call-overload]


def add_panda(plant: MultibodyPlant, urdf: Path, tool: ToolSpec, *, with_tool_geometry: bool = True) -> PandaParts:
    """Add the Panda welded at the world origin, the tool frame ``suction_tip`` on its hand and,
    with ``with_tool_geometry``, the suction rod and cup (visual and collision) and the wrist
    camera housing (visual)."""
    (instance,) = Parser(plant).AddModels(urdf)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("panda_link0", instance))
    hand = plant.GetBodyByName("panda_hand", instance)
    tip_frame = plant.AddFrame(FixedOffsetFrame("suction_tip", hand.body_frame(), X_HT(tool)))
    if with_tool_geometry:
        _add_tool_geometry(plant, hand, tool)
    return PandaParts(instance, hand, tip_frame)


def tool_parts(tool: ToolSpec) -> tuple[ToolPart, ...]:
    """The tool's geometry in the tool frame T (z up from the tip), as the skills' path check sees
    it: the cup and rod, the hand's body box and the wrist camera housing (which the twin shows
    but does not collide with: checking it too errs on the safe side)."""
    rod_start = 0.06  # as in _add_tool_geometry: H's z runs down, T's z = tip_offset - H's z
    rod_length = tool.tip_offset - tool.cup_length - rod_start
    cx, cy, cz = tool.camera_position
    return (
        ToolPart(
            "suction cup",
            "cylinder",
            (tool.cup_radius, tool.cup_radius, tool.cup_length),
            (0.0, 0.0, tool.cup_length / 2.0),
        ),
        ToolPart(
            "suction rod",
            "cylinder",
            (tool.rod_radius, tool.rod_radius, rod_length),
            (0.0, 0.0, tool.tip_offset - rod_start - rod_length / 2.0),
        ),
        ToolPart("hand", "box", (0.06, 0.21, 0.08), (0.0, 0.0, tool.tip_offset - 0.02)),
        ToolPart("wrist camera", "box", tool.camera_size, (cx, -cy, tool.tip_offset - cz)),
    )


def _add_tool_geometry(plant: MultibodyPlant, hand: RigidBody, tool: ToolSpec) -> None:
    rod_start = 0.06  # m along H's z: the bottom of the hand's body
    rod_length = tool.tip_offset - tool.cup_length - rod_start
    rod = RigidTransform([0.0, 0.0, rod_start + rod_length / 2.0])  # type: ignore[call-overload]
    cup = RigidTransform([0.0, 0.0, tool.tip_offset - tool.cup_length / 2.0])  # type: ignore[call-overload]
    steel = np.array([0.70, 0.72, 0.75, 1.0])
    rubber = np.array([0.12, 0.12, 0.14, 1.0])
    plant.RegisterVisualGeometry(hand, rod, Cylinder(tool.rod_radius, rod_length), "suction_rod", steel)  # type: ignore[arg-type]
    plant.RegisterVisualGeometry(hand, cup, Cylinder(tool.cup_radius, tool.cup_length), "suction_cup", rubber)  # type: ignore[arg-type]
    camera = RigidTransform(list(tool.camera_position))  # type: ignore[call-overload]
    plant.RegisterVisualGeometry(hand, camera, Box(*tool.camera_size), "wrist_camera", rubber)  # type: ignore[arg-type]
    rigid = ProximityProperties()
    AddRigidHydroelasticProperties(0.004, rigid)
    AddContactMaterial(dissipation=3.0, friction=CoulombFriction(0.8, 0.6), properties=rigid)
    plant.RegisterCollisionGeometry(hand, rod, Cylinder(tool.rod_radius, rod_length), "suction_rod", rigid)
    plant.RegisterCollisionGeometry(hand, cup, Cylinder(tool.cup_radius, tool.cup_length), "suction_cup", rigid)
    # The hand's body as one box (its mesh is visual only); the fingers have no collision geometry.
    plant.RegisterCollisionGeometry(hand, RigidTransform([0.0, 0.0, 0.02]), Box(0.06, 0.21, 0.08), "hand", rigid)  # type: ignore[call-overload]
