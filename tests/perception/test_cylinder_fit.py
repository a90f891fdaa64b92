"""The cylinder fit on synthetic point clouds: the top disc and the side that face the camera."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from instructo.perception import ObjectModel, fit_cylinder
from instructo.perception.cylinder_fit import cylinder_distance

from .synthetic import CAMERA

CAMERA_W = CAMERA[:3, 3]


def puck(radius: float = 0.02, height: float = 0.03) -> ObjectModel:
    size = (2 * radius, 2 * radius, height)
    return ObjectModel("puck", (0.85, 0.1, 0.1), size, ((0, 0, height / 2),), shape="cylinder")


def seen(model: ObjectModel, centre, R=None, n: int = 4000, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """Points on the cylinder's surface that face the camera (top disc and side), in W."""
    R = np.eye(3) if R is None else R
    rng = np.random.default_rng(seed)
    r, h = model.radius, model.size[2] / 2
    a, u = rng.uniform(0, 2 * math.pi, n), rng.uniform(0, 1, n)
    top = np.column_stack([r * np.sqrt(u) * np.cos(a), r * np.sqrt(u) * np.sin(a), np.full(n, h)])
    side = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(-h, h, n)])
    normals = np.concatenate([np.tile([0.0, 0.0, 1.0], (n, 1)), side * [1 / r, 1 / r, 0]])
    q = np.concatenate([top, side])
    p = q @ R.T + centre
    facing = np.einsum("ij,ij->i", normals @ R.T, CAMERA_W - p) > 0
    return np.asarray(p[facing] + rng.normal(0.0, noise, (int(facing.sum()), 3)))


def test_the_signed_distance_of_a_cylinder_is_zero_on_its_surface_and_signed_off_it():
    q = np.array([[0.02, 0.0, 0.0], [0.0, 0.0, 0.015], [0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.03, 0.0, 0.025]])
    assert cylinder_distance(q, 0.02, 0.015) == pytest.approx([0.0, 0.0, -0.015, 0.01, math.hypot(0.01, 0.01)])


@pytest.mark.parametrize(("x", "y"), [(0.42, 0.05), (0.35, -0.2), (0.6, 0.25)])
def test_an_upright_puck_gives_its_top_centre_and_axis_to_a_fraction_of_a_millimetre(x, y):
    model = puck()
    centre = np.array([x, y, 0.015])
    fit = fit_cylinder(seen(model, centre), model, CAMERA_W)
    assert np.linalg.norm(fit.p_WO - centre) < 2e-4
    assert np.linalg.norm(fit.top_W - (centre + np.array([0, 0, 0.015]))) < 2e-4
    assert math.degrees(fit.tilt) < 0.5
    assert fit.rms < 1e-4 and fit.inlier_fraction > 0.97


def test_a_tilted_cylinder_reports_its_tilt():
    model = puck(0.025, 0.08)
    R = Rotation.from_euler("zy", [30.0, 12.0], degrees=True).as_matrix()
    centre = np.array([0.45, 0.0, 0.05])
    fit = fit_cylinder(seen(model, centre, R), model, CAMERA_W)
    assert math.degrees(fit.tilt) == pytest.approx(12.0, abs=0.5)
    assert np.linalg.norm(fit.p_WO - centre) < 5e-4
    assert fit.axis_W @ R[:, 2] > math.cos(math.radians(0.5))


def test_its_yaw_is_the_prior_one_kept_about_the_fitted_axis():
    model = puck()
    centre = np.array([0.45, 0.1, 0.015])
    points = seen(model, centre)
    assert np.allclose(fit_cylinder(points, model, CAMERA_W).R_WO, np.eye(3), atol=1e-2)
    prior = Rotation.from_euler("z", 70.0, degrees=True).as_matrix()
    fit = fit_cylinder(points, model, CAMERA_W, R_prior=prior)
    assert math.degrees(math.atan2(fit.R_WO[1, 0], fit.R_WO[0, 0])) == pytest.approx(70.0, abs=0.5)


def test_noisy_points_give_a_residual_of_the_noise_and_a_close_centre():
    model = puck()
    centre = np.array([0.5, -0.1, 0.015])
    fit = fit_cylinder(seen(model, centre, noise=0.0005), model, CAMERA_W)
    assert np.linalg.norm(fit.p_WO - centre) < 1e-3
    assert 0.0002 < fit.rms < 0.001


def test_points_of_another_size_fit_badly():
    points = seen(puck(0.03, 0.03), np.array([0.45, 0.0, 0.015]))
    fit = fit_cylinder(points, puck(0.02, 0.03), CAMERA_W)
    assert fit.inlier_fraction < 0.85 or fit.rms > 0.002


def test_too_few_points_are_refused():
    with pytest.raises(ValueError, match="at least 6 points"):
        fit_cylinder(np.zeros((3, 3)), puck(), CAMERA_W)
