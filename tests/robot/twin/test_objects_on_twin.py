"""Boxes, cylinders, meshes and fixtures in the real Drake twin: built, resting, rendered, grasped."""

import re
from pathlib import Path

import numpy as np
import pytest

from instructo.robot.twin.builder import build_station
from instructo.robot.twin.config import TwinConfig
from instructo.robot.twin.engine import Engine
from instructo.robot.twin.panda_model import prepare_panda_model
from instructo.robot.twin.scene import SceneError, load_scene

from .test_scene_objects import CELL, HEAD, write_carrier


@pytest.fixture(scope="module")
def engine(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cell")
    write_carrier(folder)
    (folder / "cell.yaml").write_text(CELL)
    station = build_station(load_scene(folder / "cell.yaml"), TwinConfig(), prepare_panda_model().urdf)
    return Engine(station, TwinConfig())


def test_every_shape_is_built_fixtures_welded_and_all_rest_on_the_table(engine):
    station = engine.station
    assert [b.name() for b in station.bricks] == ["red", "puck_blue", "carrier"]
    assert [b.name() for b in station.fixtures] == ["tray"]
    start = [engine.brick_pose(i) for i in range(3)]
    for _ in range(30):  # 0.3 s
        engine.advance()
    for i, pose in enumerate(start):
        assert engine.brick_pose(i).distance_to(pose) < 1e-4, station.bricks[i].name()  # resting, not sinking
    observed = {o.name: o for o in engine.observation().objects}
    assert set(observed) == {"red", "puck_blue", "carrier", "tray"}  # the fixture too, where it is welded
    assert observed["tray"].pose.translation == pytest.approx((0.50, -0.15, 0.01))


def test_the_camera_sees_each_object_in_its_own_colour(engine):
    image = engine.render().astype(int)
    blue = (image[:, :, 2] > 150) & (image[:, :, 0] < 80) & (image[:, :, 1] < 120)
    green = (image[:, :, 1] > 110) & (image[:, :, 0] < 80) & (image[:, :, 2] < 80)
    assert blue.sum() > 50 and green.sum() > 50  # the puck and the mesh are drawn


def test_the_vacuum_measures_to_a_cylinders_top_face(engine):
    distances = engine.distances()
    tip = np.array(engine.tip_pose().translation)
    puck = np.array(engine.brick_pose(1).translation)
    expected = np.hypot(max(np.hypot(*(tip - puck)[:2]) - 0.02, 0.0), tip[2] - puck[2] - 0.015)
    assert distances[1] == pytest.approx(expected, abs=1e-9)


def test_a_place_the_tool_cannot_reach_pointing_down_is_refused(tmp_path: Path):
    path = tmp_path / "far.yaml"
    path.write_text(
        HEAD + "objects:\n  - {name: shelf, shape: box, size: [0.1, 0.1, 0.02], fixed: true, rgba: [0.3, 0.3, 0.3, 1],"
        " position_xy: [0.5, 0.0], places: {far: [0.0, 0.0, 0.9]}}\n"
    )
    with pytest.raises(
        SceneError, match=re.escape("object 'shelf', field places.far: the tool cannot reach shelf.far")
    ):
        build_station(load_scene(path), TwinConfig(), prepare_panda_model().urdf)
