import math

import numpy as np
import pytest

from instructo.errors import PerceptionError, RobotError
from instructo.perception import ObjectModel, locate

from .synthetic import Box, brick, render, yaw_pose

RED = brick("red", "red")
TALL_YELLOW = brick("yellow", "yellow", height=0.10)


def test_an_estimate_reports_pose_key_point_and_how_sure_it_is():
    estimate = locate(
        render([Box(RED, yaw_pose(0.45, 0.02, 0.025, 25.0)), Box(TALL_YELLOW, yaw_pose(0.5, -0.1, 0.05, 0))]), RED
    )
    assert estimate.pose.translation == pytest.approx((0.45, 0.02, 0.025), abs=3e-4)
    assert estimate.key_point == pytest.approx((0.45, 0.02, 0.05), abs=3e-4)  # the top-face centre
    assert math.degrees(estimate.yaw) == pytest.approx(25.0, abs=0.2) and estimate.tilt < 0.01
    assert len(estimate.affordances) == len(RED.affordances)
    assert estimate.residual < 1e-4 and 0.8 < estimate.visible_fraction <= 1.0 and 0.7 < estimate.confidence <= 1.0
    assert "residual" in estimate.summary()


def test_an_object_out_of_view_is_not_visible():
    with pytest.raises(PerceptionError, match="'red' is not visible: no region of its color") as caught:
        locate(render([Box(TALL_YELLOW, yaw_pose(0.45, 0.0, 0.05, 0))]), RED)
    assert caught.value.kind == "not_visible" and isinstance(caught.value, RobotError)


def test_two_objects_of_one_color_are_ambiguous():
    frame = render([Box(RED, yaw_pose(0.45, 0.1, 0.025, 0)), Box(RED, yaw_pose(0.45, -0.1, 0.025, 30))])
    with pytest.raises(PerceptionError, match="ambiguous: 2 separate regions of its color") as caught:
        locate(frame, RED)
    assert caught.value.kind == "ambiguous"


def test_two_objects_of_one_color_side_by_side_are_ambiguous_too():
    frame = render([Box(RED, yaw_pose(0.45, 0.0, 0.025, 0)), Box(RED, yaw_pose(0.45, -0.041, 0.025, 0))])
    with pytest.raises(PerceptionError, match="ambiguous: its color covers") as caught:
        locate(frame, RED)
    assert caught.value.kind == "ambiguous"


def test_an_object_mostly_hidden_behind_another_is_occluded_not_guessed():
    # a grey wall 6 cm tall between the camera (at (0.85, -0.35, 0.55)) and the red brick hides most of it
    wall = ObjectModel("wall", (0.5, 0.5, 0.5), (0.01, 0.2, 0.06), ((0, 0, 0.03),))
    hidden = [
        Box(RED, yaw_pose(0.45, 0.0, 0.025, 0)),
        Box(wall, yaw_pose(0.48, -0.026, 0.03, -41), rgb=(0.5, 0.5, 0.5)),
    ]
    with pytest.raises(PerceptionError, match=r"'red' is partly hidden: 4\d% of its outline is visible") as caught:
        locate(render(hidden), RED)
    assert caught.value.kind == "occluded"


def test_an_object_known_otherwise_is_cut_out_of_the_image():
    held = yaw_pose(0.45, -0.1, 0.1, 0)
    frame = render([Box(RED, yaw_pose(0.45, 0.1, 0.025, 10)), Box(RED, held)])
    other = brick("held red", "red")
    estimate = locate(frame, RED, exclude=[(other, held)])
    assert estimate.pose.translation == pytest.approx((0.45, 0.1, 0.025), abs=3e-4)
    assert not np.any(estimate.mask & ~np.isfinite(frame.depth))
