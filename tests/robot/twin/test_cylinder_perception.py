"""Cylinders and look-alikes on the real Drake twin: a puck located from the camera, two pucks of one
colour told apart by where they were last seen, and the case where that cannot tell them apart."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import pytest

from instructo.geometry import Pose
from instructo.robot.interface import PerceptionGoal
from instructo.robot.twin import DrakeTwin, TwinConfig

from .test_scene_objects import HEAD

PUCK = "shape: cylinder, color: red, rgba: [0.85, 0.10, 0.10, 1]"
SCENE = (
    HEAD
    + f"""
objects:
  - {{name: puck_a, {PUCK}, radius: 0.02, height: 0.03, position_xy: [0.42, 0.12]}}
  - {{name: puck_b, {PUCK}, radius: 0.02, height: 0.03, position_xy: [0.50, -0.10]}}
  - {{name: tall, shape: cylinder, color: blue, rgba: [0.10, 0.25, 0.90, 1], radius: 0.025, height: 0.08,
      position_xy: [0.58, 0.20]}}
  - {{name: tray, shape: box, size: [0.10, 0.10, 0.02], fixed: true, rgba: [0.35, 0.35, 0.38, 1],
      position_xy: [0.30, -0.25]}}
"""
)


@pytest.fixture(scope="module")
def twin(tmp_path_factory: pytest.TempPathFactory) -> Iterator[DrakeTwin]:
    path = Path(tmp_path_factory.mktemp("pucks")) / "pucks.yaml"
    path.write_text(SCENE)
    with DrakeTwin(TwinConfig(scene=path, perception="camera")) as twin:
        yield twin


def truth(twin: DrakeTwin) -> dict[str, Pose]:
    return {o.name: o.pose for o in twin.observe().objects}


def at(x: float, y: float, z: float) -> Pose:
    return Pose((x, y, z), (0.0, 0.0, 0.0, 1.0))


def test_a_cylinder_is_located_within_3_mm_and_says_its_yaw_is_undefined(twin):
    result = twin.perception.send_goal(PerceptionGoal("tall")).result()
    assert result.succeeded, result.reason
    seen, true = result.value, truth(twin)["tall"]
    assert math.dist(seen.pose.translation, true.translation) < 0.003
    assert math.dist(seen.key_point, (true.translation[0], true.translation[1], 0.08)) < 0.003
    assert "yaw undefined (a cylinder" in result.reason and "tilt 0." in result.reason


def test_a_fixture_is_answered_from_the_scene(twin):
    result = twin.perception.send_goal(PerceptionGoal("tray")).result()
    assert result.succeeded and result.value.source == "scene"


def test_two_pucks_of_one_colour_without_sightings_are_not_guessed(twin):
    result = twin.perception.send_goal(PerceptionGoal("puck_a")).result()
    assert not result.succeeded and result.code == "ambiguous"
    assert "'puck_a' and 'puck_b'" in result.reason


def test_two_pucks_of_one_colour_are_told_apart_by_where_they_were_last_seen_after_one_moved(twin):
    start = twin.snapshot()
    try:
        before = truth(twin)
        last_seen = (("puck_a", before["puck_a"]), ("puck_b", before["puck_b"]))
        moved = at(0.36, 0.02, before["puck_a"].translation[2])  # 11 cm from where it was seen
        twin.resume({"puck_a": moved, "puck_b": before["puck_b"]})
        for name, expected in (("puck_a", moved), ("puck_b", before["puck_b"])):
            result = twin.perception.send_goal(PerceptionGoal(name, last_seen=last_seen)).result()
            assert result.succeeded, result.reason
            assert math.dist(result.value.pose.translation, expected.translation) < 0.003, name
    finally:
        twin.restore(start)


def test_last_sightings_that_do_not_tell_them_apart_fail_naming_both(twin):
    a, b = truth(twin)["puck_a"].translation, truth(twin)["puck_b"].translation
    middle = at((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, a[2])  # both last seen halfway between
    goal = PerceptionGoal("puck_b", last_seen=(("puck_a", middle), ("puck_b", middle)))
    result = twin.perception.send_goal(goal).result()
    assert not result.succeeded and result.code == "ambiguous"
    assert "cannot tell 'puck_b' and 'puck_a' apart" in result.reason
