"""The path check as a pure function: tool and held box swept against boxes and the table (Drake's
distances), direct paths refused with what and where, clear travel over the obstacles."""

from __future__ import annotations

import pytest

from instructo.errors import ValidationError
from instructo.geometry import Pose
from instructo.robot.interface import CartesianGoal, ObjectState, Observation, ToolPart
from instructo.skills import clearance
from instructo.skills.clearance import CLEAR_MARGIN, Box, Held, PathBlockedError, Surroundings, check_goal, sweep
from instructo.skills.steps import Step, validate_step

CUP = (ToolPart("cup", "cylinder", (0.012, 0.012, 0.02), (0.0, 0.0, 0.01)),)
TALL = Box("yellow", (0.04, 0.04, 0.10), Pose((0.55, 0.10, 0.05)))
RED = Held("red", (0.04, 0.04, 0.05), Pose((0.0, 0.0, -0.025)))  # hanging under the tip


def test_a_free_path_is_the_goal_unchanged():
    goal = CartesianGoal(Pose((0.55, -0.20, 0.25)))
    checked = check_goal(goal, tip=Pose((0.55, 0.20, 0.25)), tool=CUP, held=RED, obstacles=[TALL])
    assert checked.goal is goal and not checked.cleared
    assert checked.sweep.hit is None and checked.sweep.clearance == pytest.approx(0.05)  # capped at 5 cm
    assert checked.sweep.length == pytest.approx(0.40)


def test_the_distance_is_drakes_signed_distance_between_the_boxes():
    # red's bottom 2 cm above yellow's top, straight over it
    found = sweep([Pose((0.55, 0.10, 0.17))], tool=(), held=RED, obstacles=[TALL])
    assert found.hit is None and found.clearance == pytest.approx(0.02, abs=1e-9) and found.nearest == "yellow"


def test_direct_travel_through_a_brick_is_refused_naming_it_and_where():
    goal = CartesianGoal(Pose((0.55, -0.20, 0.13)))
    with pytest.raises(PathBlockedError, match=r"the held red brick would hit yellow (5|6) cm into the move"):
        check_goal(goal, tip=Pose((0.55, 0.20, 0.08)), tool=CUP, held=RED, obstacles=[TALL], travel="direct")


def test_clear_travel_rises_over_the_obstacles_on_the_way_and_descends_to_the_same_target():
    start, target = Pose((0.55, 0.20, 0.08)), Pose((0.55, -0.20, 0.13))
    checked = check_goal(CartesianGoal(target), tip=start, tool=CUP, held=RED, obstacles=[TALL])
    rise, over = checked.goal.waypoints
    assert checked.goal.target == target and checked.cleared
    assert rise.translation[:2] == pytest.approx(start.translation[:2])
    assert over.translation[:2] == pytest.approx(target.translation[:2])
    assert rise.translation[2] == pytest.approx(0.10 + CLEAR_MARGIN + 0.05)  # yellow's top + margin + red
    assert checked.sweep.hit is None and checked.sweep.clearance >= CLEAR_MARGIN - 1e-9
    assert "yellow" in checked.note() and checked.summary()["travel_z_m"] == pytest.approx(0.17)


def test_obstacles_far_from_the_way_do_not_raise_the_travel():
    far = Box("purple", (0.04, 0.04, 0.30), Pose((0.20, -0.50, 0.15)))
    goal = CartesianGoal(Pose((0.55, -0.20, 0.13)))
    checked = check_goal(goal, tip=Pose((0.55, 0.20, 0.08)), tool=CUP, held=RED, obstacles=[TALL, far])
    assert checked.goal.waypoints[0].translation[2] == pytest.approx(0.17)


def test_the_table_is_an_obstacle_and_a_target_inside_a_brick_cannot_be_cleared():
    with pytest.raises(PathBlockedError, match="the held red brick would hit the table"):
        check_goal(CartesianGoal(Pose((0.3, 0.0, 0.02))), tip=Pose((0.3, 0.0, 0.10)), tool=CUP, held=RED, obstacles=[])
    with pytest.raises(PathBlockedError, match="the tool would hit yellow"):
        inside = CartesianGoal(Pose((0.55, 0.10, 0.05)))
        check_goal(inside, tip=Pose((0.55, 0.30, 0.05)), tool=CUP, held=None, obstacles=[TALL])


def test_touching_at_the_end_is_allowed_and_a_contact_at_the_start_may_be_left():
    # a placing: red lowered onto the table ends touching it
    check_goal(CartesianGoal(Pose((0.3, 0.0, 0.05))), tip=Pose((0.3, 0.0, 0.08)), tool=CUP, held=RED, obstacles=[])
    # the tool 6 mm inside yellow's top (deeper than the tolerance) may rise out of it
    up = CartesianGoal(Pose((0.55, 0.10, 0.2)))
    check_goal(up, tip=Pose((0.55, 0.10, 0.094)), tool=CUP, held=None, obstacles=[TALL])


def test_a_guarded_move_is_never_rerouted():
    goal = CartesianGoal(Pose((0.55, 0.10, 0.05)), stop_on_grasp=True)
    with pytest.raises(PathBlockedError, match="a guarded move goes straight"):
        check_goal(goal, tip=Pose((0.55, 0.10, 0.13)), tool=CUP, held=None, obstacles=[TALL])


def test_unknown_travel_is_refused():
    with pytest.raises(clearance.SkillError, match="travel must be one of"):
        goal = CartesianGoal(Pose((0.3, 0, 0.2)))
        check_goal(goal, tip=Pose((0.3, 0, 0.3)), tool=CUP, held=None, obstacles=[], travel="fly")
    with pytest.raises(ValidationError, match="'travel' must be one of"):
        validate_step(Step("Cartesian", "Move", {"target": {"frame": "tip"}, "travel": "fly"}))


def test_the_held_box_comes_from_the_robots_reading_and_obstacles_leave_it_out():
    surroundings = Surroundings(
        {"red": ((0.04, 0.04, 0.05), (0.0, 0.0, 0.0)), "yellow": ((0.04, 0.04, 0.10), (0.0, 0.0, 0.0))},
        {"red": Pose((0.5, 0.2, 0.0)), "yellow": Pose((0.55, 0.10, 0.05))},  # the graph's red is stale
    )
    reading = Observation(
        0.0, 0.0, Pose((0.55, 0.20, 0.08)), (), True, "red", (ObjectState("red", Pose((0.55, 0.20, 0.055)), True),)
    )
    held = clearance.held_box(reading, surroundings)
    assert held is not None and held.X_TB.translation == pytest.approx((0.0, 0.0, -0.025))
    assert [b.name for b in surroundings.obstacles({"red"})] == ["yellow"]


def test_the_arms_exact_query_is_skipped_only_where_no_link_can_touch_anything():
    """The bounding-box test before the arm's exact sweep: it may say 'maybe' too often, never 'no' wrongly."""
    import numpy as np

    from instructo.geometry import Pose
    from instructo.robot.interface import ArmLink
    from instructo.skills.clearance import Box, _links_may_touch

    cube = tuple((x, y, z) for x in (-0.05, 0.05) for y in (-0.05, 0.05) for z in (-0.05, 0.05))

    class Arm:
        links = (ArmLink("base", "the base", cube), ArmLink("link", "the link", cube))

    def path(*link_positions: tuple[float, float, float]) -> np.ndarray:
        X = np.tile(np.eye(4), (len(link_positions), 2, 1, 1))
        X[:, 0, :3, 3] = (0.0, 0.0, 0.0)  # the base stands on the table (half of it below its top)
        X[:, 1, :3, 3] = link_positions
        return X

    pillar = Box("pillar", (0.06, 0.06, 0.6), Pose((0.0, 0.35, 0.3), (0.0, 0.0, 0.0, 1.0)))
    assert not _links_may_touch(Arm(), path((0.3, 0.0, 0.5), (0.2, 0.1, 0.5)), [pillar])
    assert _links_may_touch(Arm(), path((0.3, 0.0, 0.5), (0.05, 0.30, 0.5)), [pillar])  # passes through it
    assert _links_may_touch(Arm(), path((0.3, 0.0, 0.5), (0.3, 0.0, 0.04)), [pillar])  # below the table top
    assert not _links_may_touch(Arm(), path((0.3, 0.0, 0.5), (0.3, 0.0, 0.052)), [])  # just above it
