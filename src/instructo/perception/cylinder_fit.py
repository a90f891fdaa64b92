"""Fitting an object's cylinder to the 3-D points seen of it: its axis, its top disc's centre, its pose X_WO.

The known radius and height do most of the work, as the box's size does in ``box_fit``. Every point
seen lies on the top disc or on the side facing the camera, so the fit minimises each point's
distance to the cylinder's surface (the capped cylinder's signed distance function) over five
parameters: the axis's tilt (its direction is (a_x, a_y, 1) normalised: upright cylinders, and
tilted ones up to some 60 degrees) and the centre (``scipy.optimize.least_squares``, robust soft-L1
loss, then a plain least-squares polish on the inliers). As in the box fit, a second residual keeps
the cylinder out of the free space a few millimetres in front of every point. The start: upright,
the centre of the points' smallest enclosing circle on the table plane (OpenCV's
``minEnclosingCircle``: the top disc seen whole spans the circle) and the top at the highest points.

A cylinder looks the same turned about its axis: its yaw is undefined. The fit keeps the
orientation it is given (``R_prior``: where the graph last had it; the identity otherwise), tilted
by the least rotation that takes its z axis onto the fitted axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from instructo.perception.model import ObjectModel
from instructo.perception.tolerances import ROBUST_SCALE as _ROBUST_SCALE
from instructo.perception.tolerances import NoiseScales

__all__ = ["CylinderFit", "cylinder_distance", "fit_cylinder"]


@dataclass(frozen=True, eq=False)
class CylinderFit:
    """The fitted pose and how well the points agree with it (the same figures as ``BoxFit``)."""

    R_WO: np.ndarray  # 3 x 3: O's z along the axis; its yaw the prior's (undefined for a cylinder)
    p_WO: np.ndarray  # 3, m  # noqa: N815 (monogram notation)
    rms: float  # m: root mean square distance of the inlier points to the cylinder's surface
    inlier_fraction: float  # of the points, within ``inlier_distance`` of the surface
    n_points: int
    top_W: np.ndarray  # 3, m: the top disc's centre  # noqa: N815 (monogram notation)
    axis_W: np.ndarray  # 3: the axis, unit, pointing up (bottom disc to top)  # noqa: N815 (monogram notation)
    noise_rms: float = 0.0  # m: the RMS of the expected depth error of the inliers (0: exact depth)

    @property
    def tilt(self) -> float:
        """rad between the axis and W's z (0: upright)."""
        return math.acos(float(np.clip(self.axis_W[2], -1.0, 1.0)))


def cylinder_distance(q_C: np.ndarray, radius: float, half_height: float) -> np.ndarray:
    """Signed distance (m) of points q_C (N x 3, in the cylinder's centred frame, axis along z) to a
    capped cylinder: positive outside, negative inside, zero on the surface."""
    radial = np.hypot(q_C[:, 0], q_C[:, 1]) - radius
    axial = np.abs(q_C[:, 2]) - half_height
    outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))
    inside = np.minimum(np.maximum(radial, axial), 0.0)
    return np.asarray(outside + inside)


def fit_cylinder(
    points_W: np.ndarray,
    model: ObjectModel,
    camera_W: np.ndarray,
    *,
    inlier_distance: float = 0.003,
    rim_points_W: np.ndarray | None = None,
    R_prior: np.ndarray | None = None,
    point_std: np.ndarray | None = None,
) -> CylinderFit:
    """The pose of ``model``'s cylinder that best explains ``points_W`` (N x 3, seen from ``camera_W``).

    ``rim_points_W``: the points of the image region's outermost pixels, fitted with the others (the
    start comes from ``points_W`` alone). ``R_prior``: the orientation to keep about the axis.
    ``point_std``: the expected RMS depth error (m) of each point, ``points_W``'s then the rim's (None:
    exact depth; ``tolerances.NoiseScales``)."""
    core = np.asarray(points_W, dtype=float)
    if len(core) < 6:
        raise ValueError(f"a cylinder fit needs at least 6 points, got {len(core)}")
    P = core if rim_points_W is None else np.concatenate([core, np.asarray(rim_points_W, dtype=float).reshape(-1, 3)])
    noise = NoiseScales.of(point_std, len(P), inlier_distance)
    rays = P - np.asarray(camera_W, dtype=float)
    P_free_all = P - noise.free_space_step * rays / np.linalg.norm(rays, axis=1, keepdims=True)
    step = max(1, int(np.ceil(len(P) / noise.fit_points)))
    Q, Q_free, q = P[::step], P_free_all[::step], noise.every(step)
    shape = (model.radius, float(model.half_size[2]))
    x = _solve(_start(core, shape[1]), Q, Q_free, shape, "soft_l1", q)
    inliers = np.abs(_distances(x, Q, shape)) < q.tolerance
    if inliers.sum() >= 6:  # polish on the inliers alone, without the robust loss
        x = _solve(x, Q[inliers], Q_free[inliers], shape, "linear", q.subset(inliers))
    distances = np.abs(_distances(x, P, shape))
    inliers = distances < noise.tolerance
    rms = float(np.sqrt(np.mean(distances[inliers] ** 2))) if inliers.any() else float("inf")
    axis, centre = _axis(x), x[2:]
    R_WO = _keep_yaw(np.eye(3) if R_prior is None else np.asarray(R_prior, dtype=float), axis)
    p_WO = centre - R_WO @ model.box_center_O
    top = centre + shape[1] * axis
    return CylinderFit(R_WO, p_WO, rms, float(inliers.mean()), len(P), top, axis, noise.rms_of(inliers))


def _axis(x: np.ndarray) -> np.ndarray:
    a = np.array([x[0], x[1], 1.0])
    return np.asarray(a / np.linalg.norm(a))


def _frame(axis: np.ndarray) -> np.ndarray:
    """A rotation whose z column is ``axis`` (the least rotation from W's z): its yaw does not matter."""
    return _keep_yaw(np.eye(3), axis)


def _keep_yaw(R: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """``R`` turned by the least rotation that takes its z axis onto ``axis``."""
    z = R[:, 2]
    v = np.cross(z, axis)
    s, c = float(np.linalg.norm(v)), float(np.clip(z @ axis, -1.0, 1.0))
    if s < 1e-12:
        return R if c > 0 else np.asarray(Rotation.from_rotvec(np.pi * R[:, 0]).as_matrix() @ R)
    return np.asarray(Rotation.from_rotvec(v / s * math.atan2(s, c)).as_matrix() @ R)


def _distances(x: np.ndarray, P: np.ndarray, shape: tuple[float, float]) -> np.ndarray:
    R = _frame(_axis(x))
    return cylinder_distance((P - x[2:]) @ R, *shape)


def _residuals(
    x: np.ndarray, P: np.ndarray, P_free: np.ndarray, shape: tuple[float, float], scale: np.ndarray | None = None
) -> np.ndarray:
    R = _frame(_axis(x))
    on_surface = cylinder_distance((P - x[2:]) @ R, *shape)
    in_free_space = np.maximum(-cylinder_distance((P_free - x[2:]) @ R, *shape), 0.0)
    if scale is not None:
        return np.concatenate([on_surface / scale, in_free_space / scale])
    return np.concatenate([on_surface, in_free_space])


def _solve(
    x0: np.ndarray, P: np.ndarray, P_free: np.ndarray, shape: tuple[float, float], loss: str, q: NoiseScales
) -> np.ndarray:
    result = least_squares(
        _residuals,
        x0,
        args=(P, P_free, shape, q.scale),
        loss=loss,
        f_scale=_ROBUST_SCALE if q.scale is None else 1.0,
        x_scale=np.array([0.1, 0.1, 0.01, 0.01, 0.01]),
        xtol=1e-8,
        ftol=1e-8,
        max_nfev=200,
    )
    return np.asarray(result.x)


def _start(P: np.ndarray, half_height: float) -> np.ndarray:
    """Upright, centred on the points' smallest enclosing circle, its top at their highest points."""
    (cx, cy), _ = cv2.minEnclosingCircle(P[:, :2].astype(np.float32))
    top = float(np.percentile(P[:, 2], 99))
    return np.array([0.0, 0.0, float(cx), float(cy), top - half_height])
