"""One recipe that builds the twin's diagram from a scene and a config (and never mutates either).

    pose source --X_WT_desired--> differential IK --q--> interpolator --(q, v)--> plant (PD in SAP)
    plant --body_poses--> vacuum gripper          scene graph --query--> workspace camera
                                                  scene graph --> Meshcat (optional)

The arm is position-controlled by the plant's own implicit PD actuators
(joint stiffness below; effort limits from the URDF) with gravity switched
off for the Panda: ideal gravity compensation, as on the real robot.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common import MemoryFile
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    Convex,
    Cylinder,
    HalfSpace,
    InMemoryMesh,
    Mesh,
    Meshcat,
    MeshcatParams,
    ProximityProperties,
    SceneGraph,
    Shape,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.inverse_kinematics import DifferentialInverseKinematicsIntegrator
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains, RigidBody, SpatialInertia
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import StateInterpolatorWithDiscreteDerivative
from pydrake.systems.sensors import RgbdSensor
from pydrake.visualization import AddDefaultVisualization

from instructo.errors import RobotError
from instructo.geometry import Pose
from instructo.robot.twin.camera import add_workspace_camera
from instructo.robot.twin.config import TwinConfig
from instructo.robot.twin.grasp_lock import GraspLock, add_grasp_lock
from instructo.robot.twin.kinematics import ArmKinematics
from instructo.robot.twin.markers import add_board, add_marker
from instructo.robot.twin.panda_model import X_HT, PandaParts, add_panda, default_cache_dir
from instructo.robot.twin.pose_source import MinimumJerkPoseSource
from instructo.robot.twin.scene import Scene, SceneError, TableSpec
from instructo.robot.twin.scene_objects import SceneObject
from instructo.robot.twin.vacuum import VacuumGripper

__all__ = ["Station", "build_station"]

# Joint stiffness (N m / rad) of the implicit PD; damping makes each joint near critical for ~0.5 kg m^2.
_STIFFNESS = (6000.0, 6000.0, 6000.0, 6000.0, 1500.0, 1500.0, 1500.0)
_EFFECTIVE_INERTIA = 0.5
_BRICK_MODULUS = 1e6  # Pa, hydroelastic modulus of the (compliant) bricks; see config.py
_DISSIPATION = 3.0  # s/m, Hunt-Crossley
_FRICTION = CoulombFriction(static_friction=0.8, dynamic_friction=0.6)


class _NoDeformableHalfSpaceNote(logging.Filter):
    """Drake notes at every build that a rigid half-space takes no part in deformable contact: the
    twin has no deformable bodies, so the note (the table's half-space) says nothing here."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "half spaces are not currently supported for deformable contact" not in record.getMessage()


logging.getLogger("drake").addFilter(_NoDeformableHalfSpaceNote())


@dataclass(frozen=True)
class Station:
    """The built diagram and handles on its parts."""

    scene: Scene
    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    panda: PandaParts
    bricks: tuple[RigidBody, ...]  # the movable objects' free bodies, in ``scene.bricks`` order
    fixtures: tuple[RigidBody, ...]  # the fixed objects' bodies (welded to the world), ``scene.fixtures`` order
    grasp_lock: GraspLock
    pose_source: MinimumJerkPoseSource
    diff_ik: DifferentialInverseKinematicsIntegrator
    interpolator: StateInterpolatorWithDiscreteDerivative
    vacuum: VacuumGripper
    camera: RgbdSensor
    kinematics: ArmKinematics
    home_positions: np.ndarray  # q at the scene's home tip pose
    meshcat: Meshcat | None

    def set_initial_state(self, root_context: Context) -> None:
        """Arm at home, bricks where the scene puts them, nothing held, controllers at rest."""
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        self.plant.SetPositions(plant_context, self.panda.instance, self.home_positions)  # type: ignore[arg-type]
        self.plant.SetVelocities(plant_context, self.panda.instance, np.zeros(len(self.home_positions)))  # type: ignore[arg-type]
        for spec, body in zip(self.scene.bricks, self.bricks, strict=True):
            self.plant.SetFreeBodyPose(plant_context, body, spec.initial_pose.to_rigid_transform())
        self.grasp_lock.initialize(plant_context)
        self.diff_ik.SetPositions(self.diff_ik.GetMyMutableContextFromRoot(root_context), self.home_positions)  # type: ignore[arg-type]
        self.interpolator.set_initial_position(
            self.interpolator.GetMyMutableContextFromRoot(root_context),
            self.home_positions,  # type: ignore[arg-type]
        )
        home = Pose.from_rigid_transform(self.kinematics.tip_pose(self.home_positions))
        self.pose_source.hold(self.pose_source.GetMyMutableContextFromRoot(root_context), home)


def build_station(scene: Scene, config: TwinConfig, panda_urdf: Path) -> Station:
    builder = DiagramBuilder()
    # 1. The plant and scene graph: discrete SAP plant with the configured contact model.
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=config.time_step,
            contact_model=config.contact_model,
            discrete_contact_approximation=config.contact_approximation,
        ),
        builder,
    )
    # 2. Models: the Panda with its tool (gravity compensated), the table, the movable objects (free
    #    bodies), the fixtures (welded where the scene puts them), the grasp lock.
    panda = add_panda(plant, panda_urdf, scene.tool)
    plant.set_gravity_enabled(panda.instance, False)
    table = _add_table(plant, scene.table)
    bricks = tuple(_add_object(plant, obj) for obj in scene.bricks)
    fixtures = tuple(_add_object(plant, obj) for obj in scene.fixtures)
    #    Markers on the objects that carry one, and the calibration board on the tool when asked for:
    #    textured plates for the camera only, their images made at first use in the cache folder.
    cache = config.cache_path or default_cache_dir()
    for obj, body in zip(scene.bricks + scene.fixtures, bricks + fixtures, strict=True):
        if obj.marker is not None:
            add_marker(plant, body, obj, cache)
    if config.calibration_board is not None:
        mount = config.calibration_board
        add_board(plant, panda.hand, X_HT(scene.tool) @ mount.X_TB.to_rigid_transform(), mount.board, cache)
    grasp_lock = add_grasp_lock(plant, panda.hand, bricks)
    # 3. Actuators: implicit PD position control on every arm joint (gains before Finalize).
    for index in range(plant.num_actuators()):  # GetJointActuatorIndices(instance) is empty before Finalize
        actuator = plant.get_mutable_joint_actuator(JointActuatorIndex(index))
        if actuator.model_instance() != panda.instance:
            continue
        kp = _STIFFNESS[int(actuator.joint().name()[-1]) - 1]
        actuator.set_controller_gains(PdControllerGains(p=kp, d=2.0 * np.sqrt(kp * _EFFECTIVE_INERTIA)))
    # 4. Finalize the plant. The arm does not collide with itself (its convex links overlap at the
    #    joints, and the hand's tool box overlaps the flange), nor its links with the table: the
    #    table's half-space overlaps every link's bounding box, so each link would be tested against
    #    it every step (measured: real-time factor 7.1 -> 4.8), and the goal's checks and the path
    #    check keep the arm off the table. The tool (on the hand) still touches the table.
    plant.Finalize()
    panda_bodies = [plant.get_body(index) for index in plant.GetBodyIndices(panda.instance)]
    links = plant.CollectRegisteredGeometries([body for body in panda_bodies if body != panda.hand])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration()
        .ExcludeWithin(plant.CollectRegisteredGeometries(panda_bodies))
        .ExcludeBetween(links, plant.CollectRegisteredGeometries([table]))
    )
    # 5. Controllers: minimum-jerk pose source -> differential IK -> (q, v) -> the arm's PD.
    kinematics = ArmKinematics(panda_urdf, scene.tool, config.control_period)
    home_positions = kinematics.solve_ik(scene.home_tip.to_rigid_transform())
    if home_positions is None:
        raise RobotError(f"scene {scene.name!r}: the home tip pose {scene.home_tip} is out of the Panda's reach")
    _check_places_reachable(scene, kinematics)
    # AddSystem returns the system it was given, typed only as a System: keep the concrete ones
    pose_source = MinimumJerkPoseSource(scene.home_tip, lookahead=config.control_period)
    builder.AddSystem(pose_source)
    diff_ik = DifferentialInverseKinematicsIntegrator(
        kinematics.plant, kinematics.tip_frame, config.control_period, kinematics.params
    )
    builder.AddSystem(diff_ik)
    diff_ik.set_name("differential_ik")
    interpolator = StateInterpolatorWithDiscreteDerivative(
        len(home_positions), config.control_period, suppress_initial_transient=True
    )
    builder.AddSystem(interpolator)
    interpolator.set_name("desired_state")
    builder.Connect(pose_source.get_output_port(), diff_ik.GetInputPort("X_AE_desired"))
    builder.Connect(diff_ik.get_output_port(), interpolator.get_input_port())
    builder.Connect(interpolator.get_output_port(), plant.get_desired_state_input_port(panda.instance))
    # 6. The vacuum gripper's grasp model, fed by the plant's body poses.
    vacuum = VacuumGripper(
        scene.grasp,
        int(panda.hand.index()),
        X_HT(scene.tool),
        [int(body.index()) for body in bricks],
        scene.bricks,
        config.control_period,
    )
    builder.AddSystem(vacuum)
    builder.Connect(plant.get_body_poses_output_port(), vacuum.get_input_port())
    # 7. Sensors and views: the fixed workspace camera; Meshcat on localhost when asked for.
    camera = add_workspace_camera(builder, scene_graph, scene.camera)
    meshcat = None
    if config.meshcat:
        meshcat = Meshcat(MeshcatParams(host="localhost"))
        AddDefaultVisualization(builder, meshcat=meshcat)
    # 8. Build.
    diagram = builder.Build()
    diagram.set_name(f"instructo_twin_{scene.name}")
    return Station(
        scene=scene,
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        panda=panda,
        bricks=bricks,
        fixtures=fixtures,
        grasp_lock=grasp_lock,
        pose_source=pose_source,
        diff_ik=diff_ik,
        interpolator=interpolator,
        vacuum=vacuum,
        camera=camera,
        kinematics=kinematics,
        home_positions=home_positions,
        meshcat=meshcat,
    )


def _add_table(plant: MultibodyPlant, table: TableSpec) -> RigidBody:
    instance = plant.AddModelInstance("table")
    body = plant.AddRigidBody("table", instance, SpatialInertia.SolidBoxWithMass(20.0, *table.size))
    x, y = table.center_xy
    plant.WeldFrames(plant.world_frame(), body.body_frame(), RigidTransform([x, y, -table.size[2] / 2.0]))  # type: ignore[call-overload]
    rigid = ProximityProperties()
    AddRigidHydroelasticProperties(rigid)
    AddContactMaterial(dissipation=_DISSIPATION, friction=_FRICTION, properties=rigid)
    # The table's collision geometry is its top face as a rigid half-space (z <= 0): the same plane a
    # box's top face is, wherever a brick can be (the workspace lies within the table top), but its
    # contact with a brick's soft mesh is found analytically instead of against a triangulated box of
    # some thousand triangles (measured: about 15% of the twin's time; see config.py).
    X_BTop = RigidTransform([0.0, 0.0, table.size[2] / 2.0])  # type: ignore[call-overload]
    plant.RegisterCollisionGeometry(body, X_BTop, HalfSpace(), "table", rigid)
    plant.RegisterVisualGeometry(body, RigidTransform(), Box(*table.size), "table", np.array(table.rgba))  # type: ignore[arg-type]
    return body


def _add_object(plant: MultibodyPlant, obj: SceneObject) -> RigidBody:
    """A box, cylinder or mesh (its convex hull for contact, the mesh itself for the camera); a fixed
    object is welded to the world where the scene puts it, a movable one is a free body."""
    instance = plant.AddModelInstance(obj.name)
    cx, cy, cz = obj.centroid
    box = SpatialInertia.SolidBoxWithMass(obj.mass, *obj.size)
    inertia = box.Shift(np.array([-cx, -cy, -cz]))  # type: ignore[arg-type]  # about O, not the box's centre
    if obj.shape == "cylinder":
        z = np.array([0.0, 0.0, 1.0])
        inertia = SpatialInertia.SolidCylinderWithMass(obj.mass, obj.radius, obj.height, z)  # type: ignore[arg-type]
    body = plant.AddRigidBody(obj.name, instance, inertia)
    collision, visual = _shapes(obj)
    compliant = ProximityProperties()
    AddCompliantHydroelasticProperties(min(obj.size) / 2.0, _BRICK_MODULUS, compliant)
    AddContactMaterial(dissipation=_DISSIPATION, friction=_FRICTION, properties=compliant)
    plant.RegisterCollisionGeometry(body, RigidTransform(), collision, obj.name, compliant)
    plant.RegisterVisualGeometry(body, RigidTransform(), visual, obj.name, np.array(obj.rgba))  # type: ignore[arg-type]
    if obj.fixed:
        plant.WeldFrames(plant.world_frame(), body.body_frame(), obj.initial_pose.to_rigid_transform())
    return body


def _shapes(obj: SceneObject) -> tuple[Shape, Shape]:
    """(collision, visual) geometry of an object, in its frame O."""
    if obj.shape == "cylinder":
        return Cylinder(obj.radius, obj.height), Cylinder(obj.radius, obj.height)
    if obj.shape == "mesh" and obj.mesh_data is not None:
        data = obj.mesh_data
        hull = InMemoryMesh(mesh_file=MemoryFile(data.hull_obj, ".obj", f"{obj.name}_hull.obj"))
        visual = InMemoryMesh(mesh_file=MemoryFile(data.obj, ".obj", f"{obj.name}.obj"))
        return Convex(hull), Mesh(visual)
    return Box(*obj.size), Box(*obj.size)


def _check_places_reachable(scene: Scene, kinematics: ArmKinematics) -> None:
    """Every place of every object can be reached by the tool pointing straight down (at some turn
    about the vertical), from the objects' poses in the scene file."""
    for obj in scene.objects:
        X_WO = obj.initial_pose
        for name, p_OP in obj.places:
            p_WP = X_WO.transform_point(p_OP)
            turns = (0.0, np.pi / 2, -np.pi / 2, np.pi)
            if any(
                kinematics.solve_ik(RigidTransform(RollPitchYaw(0.0, 0.0, turn), list(p_WP))) is not None  # type: ignore[call-overload]
                for turn in turns
            ):
                continue
            x, y, z = p_WP
            raise SceneError(
                f"object {obj.name!r}, field places.{name}: the tool cannot reach {obj.name}.{name} at "
                f"({x:.3f}, {y:.3f}, {z:.3f}) m pointing down (inverse kinematics found no joint positions "
                "within the Panda's limits); move the object or the place within the arm's reach"
            )
