"""Camera perception on the real Drake twin: moved and turned bricks, a hidden brick, an ambiguous color."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from instructo import Session
from instructo.errors import PerceptionError, ValidationError
from instructo.perception import ObjectModel, locate
from instructo.robot.interface import GoalStatus, GripperGoal, PerceptionGoal
from instructo.robot.twin import DrakeTwin, TwinConfig, default_scene_path

# Bricks moved off their rows and turned: each side of every brick at some angle to the camera.
TURNED = {
    "red": ((0.60, 0.24), 33.0),
    "green": ((0.50, 0.05), -62.5),
    "blue": ((0.62, -0.22), 12.0),
    "yellow": ((0.36, 0.22), 75.0),
    "orange": ((0.40, -0.05), -20.0),
    "purple": ((0.45, -0.28), 44.0),
}


def scene_file(folder: Path, name: str, changes: dict[str, dict[str, Any]]) -> Path:
    scene = yaml.safe_load(default_scene_path().read_text())
    for brick in scene["bricks"]:
        brick.update(changes.get(brick["name"], {}))
    scene.pop("targets")
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


@pytest.fixture(scope="module")
def turned_twin(tmp_path_factory: pytest.TempPathFactory) -> Iterator[DrakeTwin]:
    changes = {name: {"position_xy": list(xy), "yaw_deg": yaw} for name, (xy, yaw) in TURNED.items()}
    path = scene_file(tmp_path_factory.mktemp("scenes"), "turned", changes)
    with DrakeTwin(TwinConfig(scene=path, perception="camera")) as twin:
        yield twin


@pytest.fixture(scope="module")
def noisy_twin(tmp_path_factory: pytest.TempPathFactory) -> Iterator[DrakeTwin]:
    """The turned scene seen by a D415-like camera (robot/twin/camera_noise.py)."""
    changes = {name: {"position_xy": list(xy), "yaw_deg": yaw} for name, (xy, yaw) in TURNED.items()}
    path = scene_file(tmp_path_factory.mktemp("scenes"), "turned", changes)
    with DrakeTwin(TwinConfig(scene=path, perception="camera", camera_noise="d415", camera_seed=11)) as twin:
        yield twin


@pytest.fixture(scope="module")
def trouble_twin(tmp_path_factory: pytest.TempPathFactory) -> Iterator[DrakeTwin]:
    """Red right behind the tall yellow brick as the camera sees it; green painted blue."""
    blue = {"color": "blue", "rgba": [0.10, 0.25, 0.90, 1.0], "position_xy": [0.62, 0.22]}
    changes = {
        "yellow": {"position_xy": [0.45, 0.0]},
        "red": {"position_xy": [0.401, 0.043]},  # 6.5 cm behind yellow on the line to the camera
        "orange": {"position_xy": [0.38, 0.25]},
        "green": blue,
    }
    path = scene_file(tmp_path_factory.mktemp("scenes"), "trouble", changes)
    with DrakeTwin(TwinConfig(scene=path, perception="camera")) as twin:
        yield twin


def rotation_error_deg(q_true: tuple[float, ...], q_seen: tuple[float, ...], model: ObjectModel) -> float:
    R_true, R_seen = Rotation.from_quat(q_true).as_matrix(), Rotation.from_quat(q_seen).as_matrix()
    return min(math.degrees(Rotation.from_matrix(R_true.T @ R_seen @ S).magnitude()) for S in model.symmetries())


def test_moved_and_turned_bricks_are_located_within_the_targets(turned_twin: DrakeTwin):
    truth = {state.name: state.pose for state in turned_twin.observe().objects}
    for spec in turned_twin.objects():
        result = turned_twin.perception.send_goal(PerceptionGoal(spec.name)).result()
        assert result.succeeded, result.reason
        assert result.reason.startswith("camera: residual")
        seen, true = result.value, truth[spec.name]
        assert seen is not None and not seen.held
        model = ObjectModel.from_attributes(spec)
        assert math.dist(seen.pose.translation, true.translation) < 0.003, spec.name
        assert rotation_error_deg(true.orientation, seen.pose.orientation, model) < 2.0, spec.name
        true_top = true.transform_point((0.0, 0.0, spec.size[2] / 2))
        assert math.dist(seen.key_point, true_top) < 0.003, spec.name  # the key point: the top-face centre
        assert TURNED[spec.name][1] % 90 == pytest.approx(
            math.degrees(Rotation.from_quat(true.orientation).as_euler("xyz")[2]) % 90, abs=0.5
        )  # the scene really turned it (yaw_deg)


def test_on_d415_frames_the_moved_and_turned_bricks_are_located_within_the_targets(noisy_twin: DrakeTwin):
    frame = noisy_twin.rgbd_frame()
    assert frame.depth_std is not None and (frame.depth == 0).any()  # noisy, with holes
    assert noisy_twin.locate_frames > 1  # a locate averages frames of the static scene
    truth = {state.name: state.pose for state in noisy_twin.observe().objects}
    blind = dataclasses.replace(frame, depth_std=None)  # the fixed millimetres set on exact frames
    refused = 0
    for spec in noisy_twin.objects():
        model = ObjectModel.from_attributes(spec)
        try:
            locate(blind, model)
        except PerceptionError:
            refused += 1
        result = noisy_twin.perception.send_goal(PerceptionGoal(spec.name)).result()
        assert result.succeeded, result.reason
        seen, true = result.value, truth[spec.name]
        assert seen is not None
        assert math.dist(seen.pose.translation, true.translation) < 0.003, spec.name
        assert rotation_error_deg(true.orientation, seen.pose.orientation, model) < 2.0, spec.name
    assert refused >= 4  # without the noise-aware tolerances most are refused


def test_the_estimator_gives_the_same_answer_on_the_twins_frame(turned_twin: DrakeTwin):
    frame = turned_twin.rgbd_frame()
    assert frame.color.shape == (480, 640, 3) and frame.depth.dtype == np.float32
    assert np.isfinite(frame.depth).mean() > 0.5  # the table and robot have depth; the sky has none
    spec = turned_twin.objects()[0]
    estimate = locate(frame, ObjectModel.from_attributes(spec))
    goal = turned_twin.perception.send_goal(PerceptionGoal(spec.name)).result().value
    assert goal is not None and estimate.pose.translation == pytest.approx(goal.pose.translation, abs=1e-9)


def test_a_hidden_brick_fails_with_a_reason_that_says_so(trouble_twin: DrakeTwin):
    result = trouble_twin.perception.send_goal(PerceptionGoal("red")).result()
    assert result.status is GoalStatus.ABORTED
    assert "'red' is partly hidden" in result.reason or "'red' is not visible" in result.reason
    assert trouble_twin.perception.send_goal(PerceptionGoal("yellow")).result().succeeded  # the one in front


def test_two_bricks_of_one_color_are_ambiguous(trouble_twin: DrakeTwin):
    for name, other in (("blue", "green"), ("green", "blue")):  # no sightings to tell them apart by
        result = trouble_twin.perception.send_goal(PerceptionGoal(name)).result()
        assert result.status is GoalStatus.ABORTED
        assert f"'{name}' is ambiguous: cannot tell '{name}' and '{other}' apart: 2 regions" in result.reason


def test_the_skill_ends_with_the_estimators_reason(trouble_twin: DrakeTwin, tmp_path: Path):
    with Session(data_dir=tmp_path, robot=trouble_twin) as session:
        result = session.pickup_brick("blue", offset=3)
        assert result.status == "failed"
        assert "Perception goal aborted: 'blue' is ambiguous" in result.reason
        assert session.state()["robot"]["tip_translation"] == pytest.approx([0.45, 0.0, 0.30], abs=0.003)  # not moved


def test_the_held_brick_is_known_from_the_grasp_and_cut_out_of_the_image():
    with DrakeTwin(TwinConfig(perception="camera")) as twin:
        held_brick_is_known_from_the_grasp(twin)


def held_brick_is_known_from_the_grasp(twin: DrakeTwin) -> None:
    red = twin.perception.send_goal(PerceptionGoal("red")).result().value
    assert red is not None
    from instructo.geometry import Pose
    from instructo.robot.interface import CartesianGoal

    x, y, z = red.key_point
    assert twin.cartesian.send_goal(CartesianGoal(Pose((x, y, z + 0.03)))).result().succeeded
    assert twin.gripper.send_goal(GripperGoal(suction=True)).result().succeeded
    grasp = CartesianGoal(Pose((x, y, z - 0.01)), speed=0.02, stop_on_grasp=True)
    assert twin.cartesian.send_goal(grasp).result().succeeded
    assert twin.cartesian.send_goal(CartesianGoal(Pose((x, y, z + 0.08)))).result().succeeded
    held = twin.perception.send_goal(PerceptionGoal("red")).result()
    assert held.succeeded and held.value is not None and held.value.held
    assert held.reason == "held: pose from the grasp"
    now = twin.observe().object("red").pose  # (the twin settles after every goal: the held brick sways a little)
    assert held.value.pose.distance_to(now) < 2e-4 and held.value.pose.angle_to(now) < 0.01
    blue = twin.perception.send_goal(PerceptionGoal("blue")).result()
    assert blue.succeeded and blue.reason.startswith("camera:")


def test_perception_is_camera_or_simulator():
    assert TwinConfig().perception == "camera"  # the default; the simulator's ground truth for comparison
    with pytest.raises(ValidationError, match="unknown perception 'lidar'; known: camera"):
        TwinConfig(perception="lidar")  # type: ignore[arg-type]


def test_a_brick_the_arm_hides_later_is_recalled_where_the_camera_saw_it(tmp_path: Path):
    """The survey at start sees every brick; green held between yellow and the camera hides yellow from the
    camera, and the skill goes on from yellow's last camera sighting (it was never touched), saying so."""
    with DrakeTwin(TwinConfig(perception="camera")) as twin, Session(data_dir=tmp_path, robot=twin) as session:
        store = session.local.store
        session.local.controller.world.flush()
        for name in ("red", "green", "blue", "yellow", "orange", "purple"):
            sighting = store.observations.latest_sighting(name, ("camera",))  # the survey's, in the graph
            assert sighting is not None and sighting.residual is not None and sighting.residual < 0.002
        assert session.pickup_brick("green", offset=3).ok
        assert session.move_by_object("yellow", translation=[16, -12, 11]).ok  # green between it and the camera
        hidden = twin.perception.send_goal(PerceptionGoal("yellow")).result()
        assert hidden.status.value == "aborted" and hidden.code in ("occluded", "not_visible"), hidden.reason
        located = session.locate("yellow")
        assert located.ok and located.value["source"] == "camera"
        truth = twin.observe().object("yellow").pose.translation
        assert located.value["centroid"] == pytest.approx(truth, abs=0.003)
        step = store.task(located.element_id).result["steps"][0]
        assert "hidden from the camera now; where the camera saw it" in step["reason"]
        above = session.move_by_object("yellow", translation=[0, 0, 8])  # its Locate recalls yellow too
        assert above.ok and "hidden from the camera now" in store.task(above.element_id).result["steps"][0]["reason"]
        tip = session.state()["robot"]["tip_translation"]
        assert tip[:2] == pytest.approx(truth[:2], abs=0.003)  # right above it


def test_a_brick_hidden_since_the_start_fails_with_the_cameras_reason(trouble_twin: DrakeTwin, tmp_path: Path):
    with Session(data_dir=tmp_path, robot=trouble_twin) as session:
        result = session.locate("red")  # behind yellow from the start: no sighting to recall
        assert result.status == "failed" and "'red' is partly hidden" in result.reason, result.reason
