"""The Drake digital twin of a Franka Panda with a vacuum gripper (issue 3).

    from instructo.robot.twin import DrakeTwin, TwinConfig
    with DrakeTwin(TwinConfig(meshcat=True)) as twin:
        print(twin.meshcat_url)
        twin.perception.send_goal(PerceptionGoal("red")).result()

Modules, one job each: ``scene`` (the scene as data, ``scenes/*.yaml``),
``panda_model`` (the Panda from example-robot-data, converted and cached),
``builder`` (the diagram recipe), ``trajectory`` and ``pose_source``
(minimum-jerk motion), ``kinematics`` (the arm's own plant: IK and the
reachability dry run), ``vacuum`` and ``grasp_lock`` (the paper's grasp
model and the jump-free lock), ``camera``, ``perception``, ``goals`` (the
three controllers' goals), ``engine`` (the simulator) and ``twin`` (the
thread and the Robot interface).
"""

from instructo.robot.twin.config import TwinConfig
from instructo.robot.twin.engine import TwinSnapshot
from instructo.robot.twin.scene import (
    BrickSpec,
    CameraSpec,
    GraspSpec,
    Scene,
    SceneError,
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
    "GraspSpec",
    "Scene",
    "SceneError",
    "ToolSpec",
    "TwinConfig",
    "TwinSnapshot",
    "WorkspaceSpec",
    "default_scene_path",
    "load_scene",
]
