import math
from itertools import combinations

import pytest

from instructo.robot.twin.scene import SceneError, default_scene_path, load_scene

SHORT = ("red", "green", "blue")
TALL = ("yellow", "orange", "purple")


@pytest.fixture(scope="module")
def scene():
    return load_scene(default_scene_path())


def test_the_default_scene_has_the_papers_six_bricks(scene):
    assert scene.brick_names == SHORT + TALL
    for name in SHORT:
        assert scene.brick(name).size == pytest.approx((0.04, 0.04, 0.05))
    for name in TALL:
        assert scene.brick(name).size == pytest.approx((0.04, 0.04, 0.10))
    for brick in scene.bricks:
        pose = brick.initial_pose
        assert pose.translation[2] == pytest.approx(brick.size[2] / 2)  # resting on the table top z = 0
        assert pose.orientation == pytest.approx((0, 0, 0, 1))  # upright, yaw 0


def test_demo_targets_are_ten_cm_right_of_the_short_partner_far_from_start_and_free(scene):
    half_diagonal = math.hypot(0.04, 0.04) / 2
    for short, tall in zip(SHORT, TALL, strict=True):
        target = scene.targets[tall]
        sx, sy = scene.brick(short).position_xy
        assert target == pytest.approx((sx, sy - 0.10))
        assert math.dist(target, scene.brick(tall).position_xy) >= 0.15
        for brick in scene.bricks:  # a 4 x 4 cm footprint at the target touches no brick, any yaw
            assert math.dist(target, brick.position_xy) > 2 * half_diagonal
    for a, b in combinations(scene.targets.values(), 2):
        assert math.dist(a, b) > 2 * half_diagonal


def test_table_i_attributes_are_in_the_brick_frame(scene):
    spec = scene.brick("yellow").object_spec
    assert spec.centroid == (0.0, 0.0, 0.0)
    assert (0.0, 0.0, 0.05) in spec.affordances  # top-face centre, as in the paper's Table I
    assert (0.02, 0.02, 0.0) in spec.affordances
    assert len(spec.mesh) == 8 and (0.02, 0.02, 0.05) in spec.mesh and (0.02, 0.02, -0.05) in spec.mesh
    assert spec.color == "yellow" and spec.mass > 0


def test_camera_home_and_grasp_parameters(scene):
    assert (scene.camera.width, scene.camera.height) == (640, 480)
    assert scene.home_tip.translation == pytest.approx((0.45, 0.0, 0.30))
    assert scene.home_tip.orientation == pytest.approx((0, 0, 0, 1))
    assert 0 < scene.grasp.distance_threshold < 0.02 and scene.grasp.lock_time > 0


def test_another_scene_loads_from_its_path(tmp_path):
    path = tmp_path / "one.yaml"
    path.write_text(
        """
table: {size: [1, 1, 0.05], center_xy: [0.4, 0], rgba: [0.5, 0.5, 0.5, 1]}
bricks:
  - {name: cube, color: teal, rgba: [0.1, 0.6, 0.6, 1], size: [0.05, 0.05, 0.05],
     position_xy: [0.5, 0.1], yaw: 0.3}
camera: {position: [1, 0, 1], target: [0.4, 0, 0]}
home_tip: {translation: [0.4, 0, 0.3]}
grasp: {lock_time: 0.2}
"""
    )
    scene = load_scene(path)
    assert scene.name == "one" and scene.brick_names == ("cube",)
    assert scene.grasp.lock_time == 0.2 and scene.grasp.release_time == 0.1  # defaults fill the rest
    assert scene.bricks[0].initial_pose.angle_to(scene.home_tip) == pytest.approx(0.3)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1, 2]", "must hold a mapping"),
        ("table: {}", "missing section camera, home_tip"),
        (
            "table: {size: [1, 1, 0.05], center_xy: [0, 0], rgba: [1, 1, 1, 1]}\n"
            "bricks: [{name: a, color: r, rgba: [1,0,0,1], size: [0.04,0.04,0.05], position_xy: [0.5, 0]},"
            " {name: b, color: r, rgba: [1,0,0,1], size: [0.04,0.04,0.05], position_xy: [0.51, 0]}]\n"
            "camera: {position: [1, 0, 1], target: [0, 0, 0]}\nhome_tip: {translation: [0.4, 0, 0.3]}",
            "overlap",
        ),
        (
            "table: {size: [1, 1, 0.05], center_xy: [0, 0], rgba: [1, 1, 1, 1]}\nbricks: []\n"
            "camera: {position: [1, 0, 1], target: [0, 0, 0]}\nhome_tip: {translation: [0.4, 0, 0.3]}\n"
            "grasp: {lock_tme: 0.2}",
            "unknown GraspSpec keys",
        ),
    ],
)
def test_bad_scene_files_say_what_is_wrong(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SceneError, match=message):
        load_scene(path)


def test_unknown_brick_lists_the_known_ones(scene):
    with pytest.raises(SceneError, match="known: red, green, blue"):
        scene.brick("pink")


SCENE_WITH_ONE_BRICK = (
    "table: {{size: [1, 1, 0.05], center_xy: [0.4, 0], rgba: [0.5, 0.5, 0.5, 1]}}\n"
    "bricks: [{{name: red, color: red, rgba: [1, 0, 0, 1], size: [0.04, 0.04, 0.05], position_xy: [0.5, 0]{turn}}}]\n"
    "camera: {{position: [1, 0, 1], target: [0.4, 0, 0]}}\nhome_tip: {{translation: [0.4, 0, 0.3]}}\n"
)


def test_a_brick_can_be_turned_on_the_table_in_degrees(tmp_path):
    path = tmp_path / "turned.yaml"
    path.write_text(SCENE_WITH_ONE_BRICK.format(turn=", yaw_deg: -30"))
    brick = load_scene(path).bricks[0]
    assert brick.yaw == pytest.approx(math.radians(-30))
    assert brick.initial_pose.orientation == pytest.approx(
        (0, 0, math.sin(math.radians(-15)), math.cos(math.radians(-15)))
    )
    assert brick.initial_pose.translation == pytest.approx((0.5, 0.0, 0.025))  # still resting upright


@pytest.mark.parametrize(
    ("turn", "message"),
    [
        (", yaw_deg: 400", "yaw_deg: must be from -360 to 360 degrees, got 400"),
        (", yaw_deg: left", "yaw_deg: must be a number of degrees, got 'left'"),
        (", yaw_deg: .nan", "yaw_deg: must be a number of degrees"),
        (", yaw_deg: 30, yaw: 0.5", "yaw_deg: give yaw_deg \\(degrees\\) or yaw \\(radians\\), not both"),
    ],
)
def test_a_bad_turn_says_what_is_allowed(tmp_path, turn, message):
    path = tmp_path / "bad-turn.yaml"
    path.write_text(SCENE_WITH_ONE_BRICK.format(turn=turn))
    with pytest.raises(SceneError, match=f"object 'red', field {message}"):
        load_scene(path)
