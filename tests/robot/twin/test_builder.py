import pytest

from instructo.robot.twin.builder import build_station
from instructo.robot.twin.config import TwinConfig
from instructo.robot.twin.engine import Engine
from instructo.robot.twin.panda_model import prepare_panda_model
from instructo.robot.twin.scene import load_scene

ONE_BRICK = """
name: one_brick
table: {size: [1.0, 1.0, 0.05], center_xy: [0.35, 0.0], rgba: [0.6, 0.5, 0.4, 1]}
bricks:
  - {name: cube, color: teal, rgba: [0.1, 0.6, 0.6, 1], size: [0.05, 0.05, 0.05],
     position_xy: [0.5, -0.1], yaw: 0.4}
camera: {position: [1.2, 0.0, 0.8], target: [0.4, 0.0, 0.0], width: 320, height: 240}
home_tip: {translation: [0.4, 0.1, 0.35]}
"""


@pytest.fixture(scope="module")
def station(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "one_brick.yaml"
    path.write_text(ONE_BRICK)
    return build_station(load_scene(path), TwinConfig(), prepare_panda_model().urdf)


def test_the_diagram_has_the_named_systems_and_wiring(station):
    names = {system.get_name() for system in station.diagram.GetSystems()}
    assert {
        "minimum_jerk_pose_source",
        "differential_ik",
        "desired_state",
        "vacuum_gripper",
        "workspace_camera",
    } <= names
    graph = station.diagram.GetGraphvizString()
    assert "minimum_jerk_pose_source" in graph and "X_AE_desired" in graph
    plant = station.plant
    assert plant.get_desired_state_input_port(station.panda.instance).size() == 14
    assert plant.is_gravity_enabled(station.panda.instance) is False
    assert plant.time_step() == TwinConfig().time_step
    assert [body.name() for body in station.bricks] == ["cube"]
    assert station.meshcat is None  # off by default
    camera_outputs = {station.camera.GetOutputPort(name) for name in ("color_image", "depth_image_32f", "label_image")}
    for source_system, output_index in station.diagram.connection_map().values():
        assert source_system.get_output_port(output_index) not in camera_outputs  # renders only on demand


def test_a_scene_from_inline_yaml_smoke_runs_and_starts_at_home(station):
    engine = Engine(station, TwinConfig())
    start = engine.brick_pose(0)
    for _ in range(20):  # 0.2 s
        engine.advance()
    assert engine.time == pytest.approx(0.2)
    assert engine.tip_pose().distance_to(station.scene.home_tip) < 1e-5
    assert engine.brick_pose(0).distance_to(start) < 1e-5  # resting, not sinking or sliding
    assert engine.brick_pose(0).angle_to(start) < 1e-5
    assert engine.held() is None and not engine.suction()
    assert engine.render().shape == (240, 320, 3)
