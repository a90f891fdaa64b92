import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from instructo.perception import fit_box
from instructo.perception.backprojection import back_project
from instructo.perception.box_fit import box_distance
from instructo.perception.model import pose_matrix
from instructo.perception.segmentation import ColorWindow, color_mask

from .synthetic import CAMERA, Box, brick, render, yaw_pose


def seen_points(model, pose):
    frame = render([Box(model, pose)])
    return back_project(frame, color_mask(frame.color, model.color, ColorWindow()))


def test_the_signed_distance_of_a_box_is_zero_on_its_faces_and_signed_off_them():
    half = np.array([0.02, 0.02, 0.05])
    q = np.array([[0.02, 0.0, 0.01], [0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.03, 0.03, 0.05]])
    assert box_distance(q, half) == pytest.approx([0.0, -0.02, 0.01, math.hypot(0.01, 0.01)])


@pytest.mark.parametrize("yaw_deg", [0.0, 17.0, 44.0, 46.0, -80.0, 135.0])
def test_a_turned_upright_brick_is_recovered_to_a_fraction_of_a_millimetre(yaw_deg):
    model = brick(height=0.10)
    truth = yaw_pose(0.42, 0.05, 0.05, yaw_deg)
    fit = fit_box(seen_points(model, truth), model, CAMERA[:3, 3])
    R_true, p_true = pose_matrix(truth)
    assert np.linalg.norm(fit.p_WO - p_true) < 2e-4
    errors = [Rotation.from_matrix(R_true.T @ fit.R_WO @ S).magnitude() for S in model.symmetries()]
    assert math.degrees(min(errors)) < 0.2
    yaw = math.degrees(math.atan2(fit.R_WO[1, 0], fit.R_WO[0, 0]))
    assert -45.0 - 1e-6 <= yaw <= 45.0 + 1e-6  # the symmetric equivalent nearest the identity
    assert fit.rms < 1e-4 and fit.inlier_fraction > 0.97


def test_a_brick_lying_on_its_side_is_found_lying():
    model = brick(height=0.10)
    truth = yaw_pose(0.45, 0.0, 0.02, 30.0, tilt_deg=90.0)
    fit = fit_box(seen_points(model, truth), model, CAMERA[:3, 3])
    assert np.linalg.norm(fit.p_WO - pose_matrix(truth)[1]) < 5e-4
    assert abs(fit.R_WO[2, 2]) < 0.01  # its long axis is horizontal


def test_too_few_points_are_refused():
    with pytest.raises(ValueError, match="at least 6 points"):
        fit_box(np.zeros((3, 3)), brick(), np.ones(3))


def test_the_fits_jacobian_matches_finite_differences():
    from instructo.perception.box_fit import _jacobian, _residuals

    rng = np.random.default_rng(7)
    half = np.array([0.02, 0.02, 0.05])
    centre = np.array([0.4, 0.0, 0.05])
    P = rng.uniform(-0.06, 0.06, (40, 3)) + centre
    P_free = P + rng.normal(0, 0.004, P.shape)
    for _ in range(5):
        x = np.concatenate([rng.normal(0, 0.8, 3), centre + rng.normal(0, 0.01, 3)])
        numeric = np.zeros((80, 6))
        for k in range(6):
            step = np.zeros(6)
            step[k] = 1e-7
            numeric[:, k] = (_residuals(x + step, P, P_free, half) - _residuals(x - step, P, P_free, half)) / 2e-7
        assert _jacobian(x, P, P_free, half) == pytest.approx(numeric, abs=1e-5)
