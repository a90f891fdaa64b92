"""Fiducial markers on the real Drake twin: a grey box and a grey mesh part located by their markers,
in several places and turns, and the reasons a marker gives when it cannot say."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from instructo.errors import PerceptionError
from instructo.geometry import Pose
from instructo.perception import ObjectModel, RgbdFrame
from instructo.perception.markers import MarkerParams, locate_marker
from instructo.robot.interface import GoalStatus, PerceptionGoal
from instructo.robot.twin import DrakeTwin, TwinConfig

from .test_scene_objects import HEAD

HEX = Path(__file__).parents[3] / "src" / "instructo" / "robot" / "twin" / "scenes" / "carrier.obj"

MARKED = (
    HEAD
    + """
objects:
  - name: grey_box
    shape: box
    size: [0.10, 0.10, 0.05]
    rgba: [0.50, 0.50, 0.52, 1]
    position_xy: [0.55, 0.15]
    yaw_deg: 20
    marker: {dictionary: DICT_4X4_50, id: 3, size: 0.07, face: top}
  - name: part                       # the tray cell's hexagonal carrier, 2.5 times its size, grey
    shape: mesh
    mesh: carrier.obj
    scale: 0.0025
    rgba: [0.45, 0.45, 0.47, 1]
    position_xy: [0.45, -0.15]
    yaw_deg: -35
    marker: {dictionary: DICT_APRILTAG_16h5, id: 5, size: 0.06, face: top}
  - name: underneath                 # its marker faces the table: never seen
    shape: box
    size: [0.06, 0.06, 0.04]
    rgba: [0.50, 0.50, 0.50, 1]
    position_xy: [0.30, 0.30]
    marker: {dictionary: DICT_4X4_50, id: 8, size: 0.04, face: bottom}
  - name: sideways                   # its marker on the face turned 63 degrees from the camera
    shape: box
    size: [0.12, 0.12, 0.12]
    rgba: [0.50, 0.50, 0.50, 1]
    position_xy: [0.65, -0.30]
    yaw_deg: 20
    marker: {dictionary: DICT_4X4_50, id: 9, size: 0.09, face: right}
  - {name: red, shape: box, size: [0.04, 0.04, 0.05], rgba: [0.85, 0.10, 0.10, 1], position_xy: [0.35, 0.0]}
"""
)

POSITION_TOLERANCE = 0.003  # m: the bound
ANGLE_TOLERANCE = math.radians(2.0)


@pytest.fixture(scope="module")
def twin(tmp_path_factory):
    folder = tmp_path_factory.mktemp("marked")
    (folder / "carrier.obj").write_bytes(HEX.read_bytes())
    (folder / "marked.yaml").write_text(MARKED)
    with DrakeTwin(TwinConfig(scene=folder / "marked.yaml", cache_dir=folder / "cache")) as twin:
        yield twin


def _locate(twin: DrakeTwin, name: str):
    return twin.perception.send_goal(PerceptionGoal(name)).result(30)


def _yawed(x: float, y: float, z: float, yaw_deg: float) -> Pose:
    half = math.radians(yaw_deg) / 2.0
    return Pose((x, y, z), (0.0, 0.0, math.sin(half), math.cos(half)))


@pytest.mark.parametrize(
    "where",
    [
        {},  # as the scene puts them
        {"grey_box": _yawed(0.50, 0.05, 0.025, -60.0), "part": _yawed(0.60, -0.10, 0.0, 95.0)},
        {"grey_box": _yawed(0.50, 0.30, 0.025, 135.0), "part": _yawed(0.28, 0.13, 0.0, -170.0)},
    ],
    ids=["scene", "moved", "turned-round"],
)
def test_a_grey_box_and_a_mesh_part_are_located_by_their_markers(twin, where):
    if where:
        twin.resume(where)
    truth = {o.name: o.pose for o in twin.observe().objects}
    for name in ("grey_box", "part"):
        result = _locate(twin, name)
        assert result.status == GoalStatus.SUCCEEDED, result.reason
        seen = result.value
        assert seen.source == "camera"
        assert "marker" in result.reason
        error = seen.pose.distance_to(truth[name])
        angle = seen.pose.angle_to(truth[name])  # the whole turn: a marker leaves no symmetry to hide in
        assert error < POSITION_TOLERANCE, (name, error)
        assert angle < ANGLE_TOLERANCE, (name, math.degrees(angle))
    colour = _locate(twin, "red")  # the colour path beside them is untouched by the grey parts
    assert colour.status == GoalStatus.SUCCEEDED, colour.reason


def test_a_marker_facing_the_table_is_not_visible_with_its_reason(twin):
    result = _locate(twin, "underneath")
    assert result.status == GoalStatus.ABORTED
    assert result.code == "not_visible"
    assert "no marker 8 (DICT_4X4_50) in the camera image" in result.reason


def test_a_marker_turned_too_far_from_the_camera_is_oblique(twin):
    result = _locate(twin, "sideways")
    assert result.status == GoalStatus.ABORTED
    assert result.code == "oblique", result.reason
    assert "too oblique" in result.reason
    relaxed = locate_marker(
        twin.rgbd_frame(), _model(twin, "sideways"), _marker(twin, "sideways"), MarkerParams(max_obliquity=1.5)
    )
    truth = twin.observe().object("sideways").pose
    assert relaxed.pose.distance_to(truth) < 0.01  # seen, only too obliquely to trust


def test_a_marker_seen_twice_is_ambiguous(twin):
    frame = twin.rgbd_frame()
    marker = _marker(twin, "grey_box")
    found = locate_marker(frame, _model(twin, "grey_box"), marker)
    # a second print of the same marker: the pixels around the first, copied 120 px to the left
    rows, cols = np.nonzero(found.mask)
    top, bottom, left, right = rows.min() - 6, rows.max() + 6, cols.min() - 6, cols.max() + 6
    color = frame.color.copy()
    color[top:bottom, left - 120 : right - 120] = frame.color[top:bottom, left:right]
    twice = RgbdFrame(color, frame.depth, frame.intrinsics, frame.X_WC)
    with pytest.raises(PerceptionError) as caught:
        locate_marker(twice, _model(twin, "grey_box"), marker)
    assert caught.value.kind == "ambiguous"
    assert "is in the image 2 times" in str(caught.value)


def _model(twin: DrakeTwin, name: str) -> ObjectModel:
    return ObjectModel.from_attributes(twin.scene.object(name).object_spec)


def _marker(twin: DrakeTwin, name: str):
    marker = twin.scene.object(name).marker
    assert marker is not None
    return marker
