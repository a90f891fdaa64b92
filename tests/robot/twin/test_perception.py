import math

import numpy as np
import pytest

from instructo.geometry import Pose
from instructo.perception import Estimate
from instructo.robot.sighting import from_camera
from instructo.robot.twin.perception import key_point, perceive
from instructo.robot.twin.scene import load_scene


@pytest.fixture(scope="module")
def yellow():
    return load_scene().brick("yellow").object_spec


def test_key_point_of_an_upright_brick_is_its_top_face_centre(yellow):
    seen = perceive(yellow, Pose((0.38, 0.2, 0.05)), held=False)
    assert seen.key_point == pytest.approx((0.38, 0.2, 0.10))
    assert len(seen.affordances) == len(yellow.affordances) and not seen.held


def test_key_point_follows_the_brick_when_it_lies_on_its_side(yellow):
    on_side = Pose((0.5, 0.0, 0.02), (math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)))  # 90 deg about x
    seen = perceive(yellow, on_side, held=True)
    assert seen.key_point == pytest.approx((0.5, 0.0, 0.04))  # a side-face centre is now the highest
    assert seen.held


def test_upside_down_brick_offers_its_bottom_face(yellow):
    flipped = Pose((0.5, 0.0, 0.05), (1.0, 0.0, 0.0, 0.0))
    assert perceive(yellow, flipped, held=False).key_point == pytest.approx((0.5, 0.0, 0.10))


def test_key_point_needs_affordances():
    with pytest.raises(ValueError):
        key_point(())
    assert key_point(((0, 0, 1.0), (1, 1, 1.0))) == (0, 0, 1.0)  # a tie goes to the first listed


def test_a_camera_estimate_is_reported_with_its_source_and_residual():
    top = (0.45, 0.02, 0.05)
    estimate = Estimate(
        name="red",
        pose=Pose((0.45, 0.02, 0.025)),
        affordances=(top,),
        key_point=top,
        yaw=0.0,
        tilt=0.0,
        residual=0.0004,
        inlier_fraction=0.95,
        visible_fraction=0.9,
        n_points=500,
        mask=np.zeros((4, 4), dtype=bool),
    )
    seen = from_camera(estimate)
    assert (seen.name, seen.pose, seen.affordances, seen.key_point) == ("red", estimate.pose, (top,), top)
    assert not seen.held and seen.source == "camera" and seen.residual == 0.0004
