"""The Drake digital twin of a Franka Panda with a vacuum gripper (issue 3).

    from instructo.robot.twin import DrakeTwin, TwinConfig
    with DrakeTwin(TwinConfig(meshcat=True)) as twin:
        print(twin.meshcat_url)
        twin.perception.send_goal(PerceptionGoal("red")).result()

Frames (monogram notation, X_AB is B's pose in A): W the world (robot base
at the origin, x forward, y left, z up, table top z = 0); H the Panda's hand
(``panda_hand``: z out of the flange, fingers along y); T the tool frame at
the end of the suction cup, X_HT = (rotation pi about x, 16 cm along H's z).
So T's identity orientation means the suction points straight down (-z of
W) with the hand in the Panda's natural ready yaw: H's x along W's x, the
fingers' axis along W's y; T's own z points up, away from the object. O is an
object's frame: a box's or cylinder's centre, a mesh file's own origin
(``scene_objects``).

Modules, one job each: ``scene`` (the scene as data, ``scenes/*.yaml``) and
``scene_objects`` (its boxes, cylinders and meshes, checked field by field),
``panda_model`` (the Panda from example-robot-data, converted and cached),
``builder`` (the diagram recipe), ``trajectory`` and ``pose_source``
(minimum-jerk motion), ``kinematics`` (the arm's own plant: IK and the
reachability dry run), ``vacuum`` and ``grasp_lock`` (the paper's grasp
model and the jump-free lock), ``camera`` (color and depth), ``perception``
(the ground truth; the camera's estimates come from ``instructo.perception``),
``goals`` (the three controllers' goals), ``faults`` (failures injected on purpose), ``engine``
(the simulator) and ``twin`` (the thread and the Robot interface).
"""

from instructo.robot.twin.config import TwinConfig
from instructo.robot.twin.engine import TwinSnapshot
from instructo.robot.twin.faults import Faults, InjectedFault
from instructo.robot.twin.scene import (
    BrickSpec,
    CameraSpec,
    GraspSpec,
    Scene,
    SceneError,
    SceneObject,
    ToolSpec,
    WorkspaceSpec,
    default_scene_path,
    load_scene,
)
from instructo.robot.twin.twin import DrakeTwin

__all__ = [
    "BrickSpec",
    "CameraSpec",
    "DrakeTwin",
    "Faults",
    "GraspSpec",
    "InjectedFault",
    "Scene",
    "SceneError",
    "SceneObject",
    "ToolSpec",
    "TwinConfig",
    "TwinSnapshot",
    "WorkspaceSpec",
    "default_scene_path",
    "load_scene",
]
