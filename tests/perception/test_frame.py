import numpy as np
import pytest

from instructo.perception import CameraIntrinsics, RgbdFrame
from instructo.perception.backprojection import back_project


def test_intrinsics_from_a_field_of_view_match_drakes_camera_info():
    k = CameraIntrinsics.from_fov_y(640, 480, 0.7854)  # the default scene's camera
    assert k.fx == pytest.approx(579.40975, abs=1e-4) and k.fx == k.fy
    assert (k.cx, k.cy) == (319.5, 239.5)
    assert k.K[0, 2] == k.cx and k.K[2, 2] == 1.0


def test_projection_and_back_projection_are_inverse():
    k = CameraIntrinsics(64, 48, 50.0, 52.0, 31.0, 24.5)
    rng = np.random.default_rng(3)
    v, u = rng.integers(0, 48, 20), rng.integers(0, 64, 20)
    depth = np.zeros((48, 64), dtype=np.float32)
    depth[v, u] = rng.uniform(0.3, 2.0, 20).astype(np.float32)
    mask = depth > 0
    X_WC = np.eye(4)
    X_WC[:3, 3] = (1.0, 2.0, 3.0)
    frame = RgbdFrame(np.zeros((48, 64, 3), np.uint8), depth, k, X_WC)
    points = back_project(frame, mask)
    assert len(points) == mask.sum()
    uv = k.project(points - X_WC[:3, 3])
    rows, cols = np.nonzero(mask)
    assert uv == pytest.approx(np.column_stack([cols, rows]), abs=1e-4)


def test_pixels_without_depth_give_no_points():
    k = CameraIntrinsics(4, 3, 10.0, 10.0, 1.5, 1.0)
    depth = np.array([[0, np.nan, np.inf, 1.0]] * 3, dtype=np.float32)
    frame = RgbdFrame(np.zeros((3, 4, 3), np.uint8), depth, k, np.eye(4))
    assert len(back_project(frame, np.ones((3, 4), bool))) == 3


def test_a_frame_refuses_images_that_do_not_match_its_intrinsics():
    k = CameraIntrinsics(4, 3, 10.0, 10.0, 1.5, 1.0)
    color, depth = np.zeros((3, 4, 3), np.uint8), np.zeros((3, 4), np.float32)
    with pytest.raises(ValueError, match="color must be 3 x 4 x 3 uint8"):
        RgbdFrame(color[:, :3], depth, k, np.eye(4))
    with pytest.raises(ValueError, match="depth must be 3 x 4 float32"):
        RgbdFrame(color, depth.astype(np.float64), k, np.eye(4))
    with pytest.raises(ValueError, match="right-handed"):
        RgbdFrame(color, depth, k, np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="focal lengths"):
        CameraIntrinsics(4, 3, 0.0, 10.0, 1.5, 1.0)


def test_a_crop_is_the_same_camera_looking_through_a_window():
    k = CameraIntrinsics(64, 48, 50.0, 52.0, 31.0, 24.5)
    depth = np.random.default_rng(1).uniform(0.5, 1.5, (48, 64)).astype(np.float32)
    X_WC = np.eye(4)
    frame = RgbdFrame(np.zeros((48, 64, 3), np.uint8), depth, k, X_WC)
    window = frame.crop(10, 5, 20, 12)
    mask = np.zeros((48, 64), bool)
    mask[5:17, 10:30] = True
    assert back_project(window, np.ones((12, 20), bool)) == pytest.approx(back_project(frame, mask))
    with pytest.raises(ValueError, match="not inside"):
        frame.crop(50, 0, 20, 10)
