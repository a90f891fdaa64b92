"""The simulation and everything read from or written to it; used by the twin's simulation thread only.

The engine owns the Drake ``Simulator`` and its context. Time advances only
through ``advance``; everything else reads the state (poses, vacuum) or
makes the few run-time changes the twin needs (start a path, hold still,
switch suction, apply the vacuum's grasp decision, snapshot and restore).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import ProximityProperties, Role, RoleAssign, SceneGraph
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import CoulombFriction
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Parameters, System
from pydrake.systems.sensors import RgbdSensor

from instructo.geometry import Pose
from instructo.perception import CameraIntrinsics, RgbdFrame
from instructo.robot.interface import ObjectState, Observation
from instructo.robot.twin.builder import Station
from instructo.robot.twin.camera_noise import CAMERA_NOISE, NoisyCamera
from instructo.robot.twin.config import NOISY_LOCATE_FRAMES, TwinConfig
from instructo.robot.twin.faults import FaultInjector
from instructo.robot.twin.trajectory import MinimumJerkPose, PosePath

__all__ = ["Engine", "TwinSnapshot"]

ImageKind = Literal["color", "depth"]
_MOVING_SPEED = 1e-3  # m/s (bricks) and rad/s (arm joints, brick rotation): below this, at rest
_FRICTION_PROPERTY = ("material", "coulomb_friction")  # where Drake reads a geometry's friction


@dataclass(frozen=True, eq=False)
class TwinSnapshot:
    """An opaque copy of the whole twin state: the clock, every system's discrete and abstract state
    (plant positions and velocities, controllers, vacuum, the motion under way) and the plant's
    parameters (joint locks, active grasp welds). The scene graph's own state is left out: it holds
    only what the plant's poses and the scene (fixed at build time) determine, plus the renderer.

    Restoring is exact (bitwise). Running the same goals again from a snapshot reproduces the motion
    to round-off (1e-16 m seen), not always bitwise: the order in which the geometry engine's
    broad phase reports contact pairs depends on its history, which is not state.

    ``portable`` is the part that can be written down (``DrakeTwin.encode_snapshot``) and restored
    on another twin of the same scene, in another process: every system's discrete state (the
    plant's positions and velocities, the controllers, the vacuum), the motion under way and the
    held brick. It leaves out the contact solver's memory of its last step, so a snapshot restored
    from it (``_systems`` empty) puts every body where it was, to the bit, but the motion after it
    may differ from the original's by the solver's round-off."""

    time: float  # robot clock at the snapshot, s
    _systems: tuple[tuple[str, tuple[np.ndarray, ...], tuple[AbstractValue, ...], Parameters | None], ...]
    _owner: int
    portable: Mapping[str, np.ndarray] = field(default_factory=dict)


class Engine:
    def __init__(self, station: Station, config: TwinConfig) -> None:
        self.station = station
        self.config = config
        self.simulator = Simulator(station.diagram)
        self.context = self.simulator.get_mutable_context()
        station.set_initial_state(self.context)
        self.simulator.Initialize()
        s = station
        self._plant_context = s.plant.GetMyMutableContextFromRoot(self.context)
        self._pose_context = s.pose_source.GetMyMutableContextFromRoot(self.context)
        self._ik_context = s.diff_ik.GetMyMutableContextFromRoot(self.context)
        self._interp_context = s.interpolator.GetMyMutableContextFromRoot(self.context)
        self._vacuum_context = s.vacuum.GetMyMutableContextFromRoot(self.context)
        self._camera_context = s.camera.GetMyContextFromRoot(self.context)
        # the camera model degrading every frame (None: exact frames); its frame counter is the simulation
        # thread's, like everything here
        self.camera_noise: NoisyCamera | None = None
        self.locate_frames = 1
        self._set_camera_model(config)
        # the latest image of each kind with the scene state it shows (see camera_image)
        self._images: dict[ImageKind, tuple[bytes, np.ndarray]] = {}
        self.renders: dict[ImageKind, int] = {"color": 0, "depth": 0}  # images rendered, not reused
        # the brick locked to the tool, read from the plant's weld switches when None (asked several
        # times a control period, changed only here: by the grasp decision, place and restore)
        self._held: tuple[int | None] | None = None
        # the failures TwinConfig.faults asks for (None: none, and advance does nothing more): apply_variation
        self.faults: FaultInjector | None = None
        # the fixtures never move: where the scene welds them
        self._fixture_states = tuple(ObjectState(f.name, f.initial_pose, False) for f in s.scene.fixtures)
        inspector = s.scene_graph.model_inspector()
        self._body_of = {  # collision geometry -> the plant body it belongs to
            geometry: s.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry)).index()
            for geometry in inspector.GetAllGeometryIds(Role.kProximity)
        }
        # what the variation knobs scale (TwinConfig.friction_scale, mass_scale), as built
        self._friction = {g: inspector.GetProximityProperties(g) for g in self._body_of}
        self._masses = tuple(body.default_mass() for body in s.bricks)
        self._friction_scale = 1.0  # the scale the scene graph's copy in the context has now
        self.apply_variation(config)
        # the state before anything ran (time 0, the scene's poses): each new scene starts from it
        self._initial = self.snapshot()

    # --- time ----------------------------------------------------------------------------

    @property
    def time(self) -> float:
        return self.context.get_time()

    def advance(self) -> None:
        """Advance one control period, then carry out the vacuum's grasp decision."""
        period = self.config.control_period
        self.simulator.AdvanceTo((round(self.time / period) + 1) * period)
        self.apply_grasp_decision()
        faults = self.faults
        if faults is not None and faults.after_advance(self.time, self.held(), self.station.scene.brick_names):
            self.let_go()

    def let_go(self) -> None:
        """The vacuum fails (an injected fault): suction off and the held brick released at once; it falls."""
        vacuum = self.station.vacuum
        vacuum.set_suction(self._vacuum_context, False)
        vacuum.set_held(self._vacuum_context, None)
        self.apply_grasp_decision()
        if self.faults is not None:
            self.faults.took_hold(None)

    # --- variation and new scenes ----------------------------------------------------------

    def apply_variation(self, config: TwinConfig) -> None:
        """Make the run-time knobs of ``config`` hold: every contact's friction scaled by
        ``friction_scale`` (each geometry's coefficients, so every pair's combined one scales alike),
        every movable object's mass (and inertia) by ``mass_scale``, the camera pose the estimator is
        told off by ``camera_pose_error``, and a new fault injector for ``faults``."""
        self.config = config
        s = self.station
        if config.friction_scale != self._friction_scale:
            source = s.plant.get_source_id()
            assert source is not None  # the plant is registered with its scene graph
            graph_context = s.scene_graph.GetMyMutableContextFromRoot(self.context)
            for geometry, built in self._friction.items():
                properties = ProximityProperties(built)
                friction: CoulombFriction = built.GetProperty(*_FRICTION_PROPERTY)  # type: ignore[assignment]
                scaled = CoulombFriction(
                    friction.static_friction() * config.friction_scale,
                    friction.dynamic_friction() * config.friction_scale,
                )
                properties.UpdateProperty(*_FRICTION_PROPERTY, scaled)
                s.scene_graph.AssignRole(graph_context, source, geometry, properties, RoleAssign.kReplace)
            self._friction_scale = config.friction_scale
        for body, mass in zip(s.bricks, self._masses, strict=True):
            body.SetMass(self._plant_context, mass * config.mass_scale)
        faults = config.faults
        self.faults = FaultInjector(faults) if faults is not None and faults.any else None

    def begin_scene(self, brick_poses: Mapping[int, Pose], config: TwinConfig) -> None:
        """Start over as a twin built for ``config`` would start: the state at time 0 restored (the
        clock, the arm at home, the controllers, the vacuum), the bricks at ``brick_poses`` (the new
        scene's), at rest, and ``config``'s run-time knobs applied (``apply_variation``)."""
        self.restore(self._initial)
        plant, context = self.station.plant, self._plant_context
        for index, pose in brick_poses.items():
            body = self.station.bricks[index]
            plant.SetFreeBodyPose(context, body, pose.to_rigid_transform())
            plant.SetFreeBodySpatialVelocity(context, body, SpatialVelocity.Zero())
        self._held = None
        self.apply_variation(config)
        self._set_camera_model(config)  # the scene's own seed: its frames as a fresh twin's would be
        self.simulator.Initialize()

    def _set_camera_model(self, config: TwinConfig) -> None:
        camera = self.station.scene.camera
        noise = config.camera_noise if config.camera_noise is not None else camera.noise
        seed = config.camera_seed if config.camera_seed is not None else camera.seed
        self.camera_noise = NoisyCamera(CAMERA_NOISE[noise], seed) if noise != "none" else None
        frames = config.locate_frames
        self.locate_frames = frames if frames is not None else (1 if self.camera_noise is None else NOISY_LOCATE_FRAMES)

    # --- reading -------------------------------------------------------------------------

    def arm_positions(self) -> np.ndarray:
        return self.station.plant.GetPositions(self._plant_context, self.station.panda.instance)  # type: ignore[return-value]

    def commanded_positions(self) -> np.ndarray:
        return self.station.diff_ik.get_output_port().Eval(self._ik_context)  # type: ignore[return-value]

    def tip_pose(self) -> Pose:
        """Measured X_WT."""
        return Pose.from_rigid_transform(self.station.panda.tip_frame.CalcPoseInWorld(self._plant_context))

    def path(self) -> PosePath:
        return self.station.pose_source.trajectory(self._pose_context)

    def desired_tip(self) -> Pose:
        """Commanded X_WT now."""
        return self.path().pose(self.time)

    def brick_pose(self, index: int) -> Pose:
        body = self.station.bricks[index]
        return Pose.from_rigid_transform(self.station.plant.EvalBodyPoseInWorld(self._plant_context, body))

    def contact_forces(self) -> tuple[float, float]:
        """Net contact force (N) the rest of the world exerts on the tool (hand, rod and cup), and on
        the brick it holds (0 when none): what a wrist force sensor would split into touching and
        placing. Contact between the tool and its held brick is internal and left out."""
        held = self.held()
        hand = self.station.panda.hand.index()
        brick = self.station.bricks[held].index() if held is not None else None
        inside = {hand, brick}
        on_tool, on_brick = np.zeros(3), np.zeros(3)
        results = self.station.plant.get_contact_results_output_port().Eval(self._plant_context)
        body_of = self._body_of
        # Only contacts touching the tool or its brick count; the others (bricks resting on the table,
        # most of them, every tick) are passed over before their force is read.
        pairs = []
        for i in range(results.num_point_pair_contacts()):  # type: ignore[attr-defined]
            info = results.point_pair_contact_info(i)  # type: ignore[attr-defined]  # force on B
            a, b = info.bodyB_index(), info.bodyA_index()
            if a in inside or b in inside:
                pairs.append((a, b, info.contact_force()))
        for i in range(results.num_hydroelastic_contacts()):  # type: ignore[attr-defined]
            info = results.hydroelastic_contact_info(i)  # type: ignore[attr-defined]  # force on A, the body of geometry M
            surface = info.contact_surface()
            a, b = body_of[surface.id_M()], body_of[surface.id_N()]
            if a in inside or b in inside:
                pairs.append((a, b, info.F_Ac_W().translational()))
        for a, b, force_on_a in pairs:
            for body, other, force in ((a, b, force_on_a), (b, a, -force_on_a)):
                if other in inside:
                    continue
                if body == hand:
                    on_tool += force
                elif body == brick:
                    on_brick += force
        return float(np.linalg.norm(on_tool)), float(np.linalg.norm(on_brick))

    def held(self) -> int | None:
        """The brick locked to the tool now."""
        if self._held is None:
            self._held = (self.station.grasp_lock.attached(self._plant_context),)
        return self._held[0]

    def suction(self) -> bool:
        return self.station.vacuum.suction(self._vacuum_context)

    def candidate(self) -> int | None:
        return self.station.vacuum.candidate(self._vacuum_context)

    def distances(self) -> np.ndarray:
        """Suction tip to every brick's surface, m."""
        return self.station.vacuum.distances(self._vacuum_context)

    def moving(self) -> bool:
        """Does the hand or a free brick still move faster than 1 mm/s (1 mrad/s)? (Differential IK's
        slow pull towards its nominal posture moves the elbow, not the tool: that is not motion here.)"""
        held = self.held()
        bodies = [self.station.panda.hand] + [b for i, b in enumerate(self.station.bricks) if i != held]
        for body in bodies:
            V = self.station.plant.EvalBodySpatialVelocityInWorld(self._plant_context, body)
            if np.linalg.norm(V.translational()) > _MOVING_SPEED or np.linalg.norm(V.rotational()) > _MOVING_SPEED:
                return True
        return False

    def observation(self) -> Observation:
        held = self.held()
        names = self.station.scene.brick_names
        return Observation(
            time=self.time,
            wall_time=time.time(),
            tip=self.tip_pose(),
            joint_positions=tuple(float(q) for q in self.arm_positions()),
            suction=self.suction(),
            held_object=None if held is None else names[held],
            objects=tuple(ObjectState(name, self.brick_pose(index), index == held) for index, name in enumerate(names))
            + self._fixture_states,
        )

    def render(self) -> np.ndarray:
        """A color image (H x W x 3 uint8) from the workspace camera, of the scene as it is now (degraded
        by the camera model, if any)."""
        if self.camera_noise is not None:
            return self.rgbd().color
        return self.camera_image("color")

    def rgbd(self) -> RgbdFrame:
        """A color and depth frame from the workspace camera, with its intrinsics and pose X_WC, degraded by
        the camera model if there is one (each call its next frame, made from the exact images of
        ``camera_image``: a scene rendered once, however many noisy frames are asked of it)."""
        exact = self.exact_rgbd()
        return exact if self.camera_noise is None else self.camera_noise.degrade(exact)

    def exact_rgbd(self) -> RgbdFrame:
        """The rendered frame as it is, without the camera model: color and depth (what the camera
        perception reads; no label image, which it does not)."""
        camera = self.station.camera
        core = camera.default_color_render_camera().core()
        info = core.intrinsics()  # type: ignore[no-untyped-call]
        # Drake puts pixel (u, v)'s centre at image coordinates (u + 0.5, v + 0.5) (measured: without this
        # the estimates sat half a pixel off); the estimator puts it at (u, v), so shift the principal point.
        intrinsics = CameraIntrinsics(
            info.width(), info.height(), info.focal_x(), info.focal_y(), info.center_x() - 0.5, info.center_y() - 0.5
        )
        X_WC = camera.default_X_PB() @ core.sensor_pose_in_camera_body()  # the sensor's parent is the world
        calibrated = self.station.scene.camera.calibrated
        if calibrated is not None:  # perception takes the calibration's pose, as on a real cell
            X_WC = calibrated.to_rigid_transform()
        error = self.config.camera_pose_error  # X_CB: the estimator believes the camera is off by this (evaluate)
        if error is not None:
            X_WC = X_WC @ error.to_rigid_transform()
        return RgbdFrame(
            color=self.camera_image("color"),
            depth=self.camera_image("depth"),
            intrinsics=intrinsics,
            X_WC=X_WC.GetAsMatrix4(),
            time=self.time,
        )

    def render_depth(self) -> np.ndarray:
        """A depth image (H x W float32, m along the camera's z; inf out of range or no reading), of the
        scene as it is now."""
        if self.camera_noise is not None:
            depth = self.rgbd().depth
            return np.where(depth > 0, depth, np.float32(np.inf)).astype(np.float32)
        return self.camera_image("depth")

    def camera_image(self, kind: ImageKind) -> np.ndarray:
        """The workspace camera's ``kind`` image of the scene as it is now (a copy: the caller's to change).

        The one place the twin renders. A render is kept with the scene state it shows, every body's
        pose (the plant's positions, bit for bit), and given again while nothing has moved: a restore to
        the same state, a locate after the task's last frame, every locate of a survey. Drake's own
        cache forgets its images whenever the context changes at all, moved or not."""
        key = self.scene_key()
        kept = self._images.get(kind)
        if kept is None or kept[0] != key:
            camera = self.station.camera
            image: np.ndarray
            if kind == "color":
                color = camera.color_image_output_port().Eval(self._camera_context)
                image = np.array(color.data[:, :, :3], dtype=np.uint8, copy=True)  # type: ignore[attr-defined]
            else:
                depth = camera.depth_image_32F_output_port().Eval(self._camera_context)
                image = np.array(depth.data[:, :, 0], dtype=np.float32, copy=True)  # type: ignore[attr-defined]
            kept = self._images[kind] = (key, image)
            self.renders[kind] += 1
        return kept[1].copy()

    def scene_key(self) -> bytes:
        """What the camera's picture depends on: the pose of every body, i.e. the plant's positions."""
        return np.asarray(self.station.plant.GetPositions(self._plant_context)).tobytes()

    # --- writing -------------------------------------------------------------------------

    def start_path(self, path: PosePath) -> None:
        self.station.pose_source.set_trajectory(self._pose_context, path)

    def hold_here(self) -> None:
        """Hold the arm where it is now: controllers reset to the measured joint positions."""
        q = self.arm_positions()
        self.station.diff_ik.SetPositions(self._ik_context, q)  # type: ignore[arg-type]
        self.station.interpolator.set_initial_position(self._interp_context, q)  # type: ignore[arg-type]
        here = Pose.from_rigid_transform(self.station.kinematics.tip_pose(q))
        self.station.pose_source.hold(self._pose_context, here)

    def set_suction(self, on: bool) -> None:
        self.station.vacuum.set_suction(self._vacuum_context, on)

    def apply_grasp_decision(self) -> None:
        """Make the plant's lock agree with the vacuum model's decision."""
        wanted = self.station.vacuum.held(self._vacuum_context)
        if wanted == self.held():
            return
        self._held = None
        if wanted is None:
            self.station.grasp_lock.release(self._plant_context)
        else:
            self.station.grasp_lock.attach(self._plant_context, wanted)

    def place(self, brick_poses: Mapping[int, Pose], arm_positions: np.ndarray | None, held: int | None) -> None:
        """Put the world where a record says it was: these bricks at these poses (the others where
        they are), the arm at ``arm_positions``, everything at rest, and brick ``held`` (if any)
        locked to the tool with the suction on. The controllers hold the arm there."""
        plant, context, arm = self.station.plant, self._plant_context, self.station.panda.instance
        if arm_positions is not None:
            plant.SetPositions(context, arm, arm_positions)  # type: ignore[arg-type]
        plant.SetVelocities(context, arm, np.zeros(plant.num_velocities(arm)))  # type: ignore[arg-type]
        for index, pose in brick_poses.items():
            body = self.station.bricks[index]
            plant.SetFreeBodyPose(context, body, pose.to_rigid_transform())
            plant.SetFreeBodySpatialVelocity(context, body, SpatialVelocity.Zero())
        self._held = None
        self.station.grasp_lock.release(context)
        vacuum = self.station.vacuum
        vacuum.set_suction(self._vacuum_context, held is not None)
        vacuum.set_held(self._vacuum_context, held)
        if held is not None:
            self.station.grasp_lock.attach(context, held)
        self.simulator.Initialize()
        self.hold_here()
        if self.faults is not None:  # a world put back: what it holds is no new grasp
            self.faults.took_hold(self.held())

    # --- snapshots -----------------------------------------------------------------------

    def snapshot(self) -> TwinSnapshot:
        systems = []
        for system in self._stateful_systems():
            context = system.GetMyContextFromRoot(self.context)
            discrete = tuple(
                context.get_discrete_state(i).get_value().copy() for i in range(context.num_discrete_state_groups())
            )
            abstract = tuple(context.get_abstract_state(i).Clone() for i in range(context.num_abstract_states()))
            parameters = context.get_parameters().Clone() if _has_parameters(context) else None
            systems.append((system.get_name(), discrete, abstract, parameters))
        return TwinSnapshot(self.time, tuple(systems), id(self), self.portable())  # type: ignore[arg-type]

    def portable(self) -> dict[str, np.ndarray]:
        """The state as named arrays (see ``TwinSnapshot.portable``)."""
        arrays = {"time": np.array([self.time])}
        for system in self._stateful_systems():
            context = system.GetMyContextFromRoot(self.context)
            for i in range(context.num_discrete_state_groups()):
                arrays[f"{system.get_name()}/{i}"] = np.array(context.get_discrete_state(i).get_value(), copy=True)
        path = self.path()
        start, goal = path.start, path.goal
        arrays["path"] = np.array(
            [*start.translation, *start.orientation, *goal.translation, *goal.orientation, path.t0, path.duration]
        )
        held = self.held()
        arrays["held"] = np.array([-1 if held is None else held])
        return arrays

    def restore(self, snapshot: TwinSnapshot) -> None:
        if not snapshot._systems:
            self._restore_portable(snapshot.portable)
            return
        if snapshot._owner != id(self):
            raise ValueError("this snapshot was taken of another twin")
        self._held = None
        self.context.SetTime(snapshot.time)
        for system, (name, discrete, abstract, parameters) in zip(
            self._stateful_systems(), snapshot._systems, strict=True
        ):
            assert system.get_name() == name
            context = system.GetMyMutableContextFromRoot(self.context)
            for i, value in enumerate(discrete):
                context.SetDiscreteState(i, value)  # type: ignore[arg-type]
            for i, state in enumerate(abstract):
                context.get_mutable_abstract_state(i).SetFrom(state)
            if parameters is not None:
                context.get_mutable_parameters().SetFrom(parameters)
        self.simulator.Initialize()  # the simulator refuses to go on from a clock it did not set
        if self.path().t_end > self.time:  # a motion was under way: its goal is gone, so hold
            self.hold_here()
        if self.faults is not None:  # a world put back: what it holds is no new grasp
            self.faults.took_hold(self.held())

    def _restore_portable(self, arrays: Mapping[str, np.ndarray]) -> None:
        """Return to a portable state (checked against this twin's first: the same systems and sizes)."""
        now = self.portable()
        if set(arrays) != set(now) or any(np.shape(arrays[k]) != np.shape(v) for k, v in now.items()):
            raise ValueError("this snapshot is of another robot or scene: its state does not fit this twin")
        held = int(arrays["held"][0])
        if held >= len(self.station.bricks):
            raise ValueError(f"this snapshot holds brick {held}; the scene has {len(self.station.bricks)}")
        self.context.SetTime(float(arrays["time"][0]))
        for system in self._stateful_systems():
            context = system.GetMyMutableContextFromRoot(self.context)
            for i in range(context.num_discrete_state_groups()):
                context.SetDiscreteState(i, np.asarray(arrays[f"{system.get_name()}/{i}"]))  # type: ignore[arg-type]
        p = [float(v) for v in arrays["path"]]
        start, goal = Pose(tuple(p[0:3]), tuple(p[3:7])), Pose(tuple(p[7:10]), tuple(p[10:14]))  # type: ignore[arg-type]
        self.start_path(MinimumJerkPose(start, goal, p[14], p[15]))
        self._held = None
        self.station.grasp_lock.release(self._plant_context)  # the held brick's weld (G's pose is in the state)
        if held >= 0:
            self.station.plant.SetConstraintActiveStatus(self._plant_context, self.station.grasp_lock.welds[held], True)
        self.simulator.Initialize()
        if self.path().t_end > self.time:
            self.hold_here()
        if self.faults is not None:  # a world put back: what it holds is no new grasp
            self.faults.took_hold(self.held())

    def _stateful_systems(self) -> list[System]:
        return [
            system
            for system in self.station.diagram.GetSystems()
            if not isinstance(system, SceneGraph) and not isinstance(system, RgbdSensor)
        ]


def _has_parameters(context: Context) -> bool:
    return context.num_numeric_parameter_groups() > 0 or context.num_abstract_parameters() > 0
