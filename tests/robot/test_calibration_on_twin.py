"""``instructo calibrate-camera`` on the real Drake twin: from a camera pose wrong by 2 cm and 2 degrees,
the board on the tool brings it back within 2 mm and 0.2 degrees, and perception follows the file."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from instructo.cli import main
from instructo.errors import RobotError
from instructo.geometry import Pose
from instructo.perception.calibration import BoardSpec, board_image, detect_board
from instructo.robot.calibration import CameraCalibration, calibration_poses, read_calibration
from instructo.robot.interface import GoalStatus, PerceptionGoal
from instructo.robot.twin import DrakeTwin, TwinConfig
from instructo.robot.twin.camera import X_WC_looking_at
from instructo.robot.twin.scene import default_scene_path, load_scene


def _true_X_WC() -> Pose:
    camera = load_scene().camera
    return Pose.from_rigid_transform(X_WC_looking_at(np.array(camera.position), np.array(camera.target)))


def _off_by(pose: Pose, metres: float, degrees: float) -> Pose:
    """``pose`` moved ``metres`` along a slanted axis and turned ``degrees`` about another."""
    shift = np.array([1.0, -2.0, 1.5]) / np.linalg.norm([1.0, -2.0, 1.5]) * metres
    turn = Rotation.from_rotvec(np.array([0.3, 1.0, -0.4]) / np.linalg.norm([0.3, 1.0, -0.4]) * math.radians(degrees))
    R = turn * Rotation.from_quat(pose.orientation)
    x, y, z, w = R.as_quat()
    return Pose(tuple(np.asarray(pose.translation) + shift), (x, y, z, w))


@pytest.fixture
def wrong_scene(tmp_path):
    """The paper's scene whose calibration file puts the camera 2 cm and 2 degrees from where it is."""
    data = yaml.safe_load(default_scene_path().read_text())
    data["camera"]["calibration"] = "camera-calibration.yaml"
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(data))
    wrong = _off_by(_true_X_WC(), 0.02, 2.0)
    CameraCalibration(wrong, math.nan, math.nan, 0, 0).write(tmp_path / "camera-calibration.yaml")
    return path


def test_calibration_recovers_the_camera_pose_from_two_centimetres_and_two_degrees_off(wrong_scene, capsys):
    truth = _true_X_WC()
    before = load_scene(wrong_scene).camera.calibrated
    assert before is not None
    assert before.distance_to(truth) == pytest.approx(0.02, abs=1e-9)
    assert math.degrees(before.angle_to(truth)) == pytest.approx(2.0, abs=1e-6)

    assert main(["calibrate-camera", "--scene", str(wrong_scene)]) == 0
    printed = capsys.readouterr().out
    assert "written to" in printed and "residual" in printed

    after = read_calibration(wrong_scene.parent / "camera-calibration.yaml")
    assert after.X_WC.distance_to(truth) < 0.002, after.X_WC.distance_to(truth)
    assert math.degrees(after.X_WC.angle_to(truth)) < 0.2, math.degrees(after.X_WC.angle_to(truth))
    assert after.views == 8 and after.points > 100
    assert after.residual_px < 1.0  # pixels: a camera whose pose explains every view's corners
    assert load_scene(wrong_scene).camera.calibrated == after.X_WC  # the scene now reads it


def test_perception_takes_the_camera_pose_from_the_calibration_file(wrong_scene):
    """With the wrong calibration a brick is seen centimetres off; that is what calibration is for."""
    with DrakeTwin(TwinConfig(scene=wrong_scene)) as twin:
        truth = twin.observe().object("red").pose
        seen = twin.perception.send_goal(PerceptionGoal("red")).result(30)
        assert seen.status == GoalStatus.SUCCEEDED, seen.reason
        assert seen.value.pose.distance_to(truth) > 0.01


def test_a_scene_without_a_calibration_file_says_how_to_name_one(tmp_path, capsys):
    path = tmp_path / "cell.yaml"
    path.write_text(default_scene_path().read_text())
    assert main(["calibrate-camera", "--scene", str(path)]) == 2
    assert "names no calibration file: add `calibration: camera-calibration.yaml`" in capsys.readouterr().err


def test_a_malformed_calibration_file_says_what_it_needs(tmp_path):
    (tmp_path / "bad.yaml").write_text("residual_px: 1\n")
    with pytest.raises(RobotError, match=r"malformed .* it needs X_WC: \{translation"):
        read_calibration(tmp_path / "bad.yaml")


def test_the_board_is_detected_corner_for_corner_at_a_cameras_scale():
    """The board printed at 4000 px/m, seen at 500 px/m (markers 20 px across, as the twin's camera sees
    them): every corner found, within 0.1 px of where it is (the ECC refinement; OpenCV's own corners sit
    half a pixel off in this pixel-centre convention)."""
    board = BoardSpec()
    image = cv2.resize(board_image(board), None, fx=0.125, fy=0.125, interpolation=cv2.INTER_AREA)
    pixels, points = detect_board(np.dstack([image] * 3), board)
    assert len(pixels) == 4 * board.columns * board.rows
    expected = (points[:, :2] + board.margin) * 500.0 - 0.5  # pixel centres at integers
    assert np.abs(pixels - expected).max() < 0.1


def test_calibration_poses_turn_the_board_towards_the_camera():
    camera = load_scene().camera
    poses = calibration_poses(camera.position, 8)
    assert len(poses) == 8 and len({p.translation for p in poses}) == 8
    for pose in poses:
        yaw = 2.0 * math.atan2(pose.orientation[2], pose.orientation[3])
        x, y, _ = pose.translation
        towards = math.atan2(camera.position[1] - y, camera.position[0] - x)
        assert abs(math.degrees(yaw - towards)) == pytest.approx(12.0, abs=1e-6)
    with pytest.raises(RobotError, match="2 to 12 poses"):
        calibration_poses(camera.position, 20)
