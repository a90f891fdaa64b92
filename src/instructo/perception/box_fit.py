"""Fitting an object's box to the 3-D points seen of it: its pose X_WO, up to the box's symmetries.

The known size does most of the work. Every point seen lies on one of the box's faces that face
the camera, so the fit minimises each point's distance to the box's surface (the box's signed
distance function at the point) over the six pose parameters (``scipy.optimize.least_squares``
with the exact Jacobian, robust soft-L1 loss, then a plain least-squares polish on the inliers). A second residual keeps
the box out of the free space in front of every point: a point a few millimetres towards the
camera from a seen point must lie outside the box, or the box could sit with its back faces on
the points. Each fit starts from the footprint: which box axis is up (each distinct extent in
turn), the yaw and centre of the points' minimum-area rectangle on the table plane (OpenCV's
``minAreaRect``) and the top from the highest points; the best-scoring start wins (the others
are skipped only after a near-perfect fit: the points seen may fit a wrong box too, less well).

A box looks the same under its symmetries (a 4 x 4 cm brick under quarter turns about its axis);
the reported orientation is the equivalent one nearest the identity, so an upright square brick's
yaw is in [-45, 45] degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from instructo.perception.model import ObjectModel
from instructo.perception.tolerances import FIT_POINTS as _FIT_POINTS
from instructo.perception.tolerances import ROBUST_SCALE as _ROBUST_SCALE
from instructo.perception.tolerances import NoiseScales

__all__ = ["BoxFit", "box_distance", "box_distance_gradient", "fit_box"]


@dataclass(frozen=True, eq=False)
class BoxFit:
    """The fitted pose and how well the points agree with it."""

    R_WO: np.ndarray  # 3 x 3
    p_WO: np.ndarray  # 3, m  # noqa: N815 (monogram notation)
    rms: float  # m: root mean square distance of the inlier points to the box's surface
    inlier_fraction: float  # of the points, within ``inlier_distance`` of the surface
    n_points: int
    noise_rms: float = 0.0  # m: the RMS of the expected depth error of the inliers (0: exact depth)


def box_distance(q_B: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance (m) of points q_B (N x 3, in the box's centred frame B) to a box of half extents
    ``half``: positive outside, negative inside, zero on the surface."""
    d = np.abs(q_B) - half
    positive = np.maximum(d, 0.0)
    outside = np.sqrt(np.einsum("ij,ij->i", positive, positive))
    inside = np.minimum(np.maximum(np.maximum(d[:, 0], d[:, 1]), d[:, 2]), 0.0)
    return np.asarray(outside + inside)


def fit_box(
    points_W: np.ndarray,
    model: ObjectModel,
    camera_W: np.ndarray,
    *,
    inlier_distance: float = 0.003,
    rim_points_W: np.ndarray | None = None,
    point_std: np.ndarray | None = None,
) -> BoxFit:
    """The pose of ``model``'s box that best explains ``points_W`` (N x 3, seen from ``camera_W``).

    ``rim_points_W``: the points of the image region's outermost pixels (their depth may be the
    background's): fitted with the others, but the starts come from ``points_W`` alone.
    ``point_std``: the expected RMS error (m) of each point's depth, for ``points_W`` then the rim points
    (None: exact depth); see ``NoiseScales`` for what it changes."""
    core = np.asarray(points_W, dtype=float)
    if len(core) < 6:
        raise ValueError(f"a box fit needs at least 6 points, got {len(core)}")
    P = core if rim_points_W is None else np.concatenate([core, np.asarray(rim_points_W, dtype=float).reshape(-1, 3)])
    noise = NoiseScales.of(point_std, len(P), inlier_distance)
    rays = P - np.asarray(camera_W, dtype=float)
    P_free_all = P - noise.free_space_step * rays / np.linalg.norm(rays, axis=1, keepdims=True)
    step = max(1, int(np.ceil(len(P) / noise.fit_points)))
    Q, Q_free, q = P[::step], P_free_all[::step], noise.every(step)
    Q_core = core[:: max(1, int(np.ceil(len(core) / _FIT_POINTS)))]
    half = model.half_size
    best: tuple[float, np.ndarray] | None = None
    for x0 in _starts(core, half):
        x = _solve(x0, Q, Q_free, half, "soft_l1", q)
        score = _score(x, Q, Q_free, half, q)
        if best is None or score < best[0]:
            best = (score, x)
        if noise.exact and _good_enough(x, Q_core, half, inlier_distance):
            break
    assert best is not None
    x = best[1]
    inliers = np.abs(_distances(x, Q, half)) < q.tolerance
    if 6 <= inliers.sum() < 0.95 * len(Q):  # stray points may have misled the start: start again without them
        for x0 in _starts(Q[inliers], half)[:1]:
            x_again = _solve(x0, Q, Q_free, half, "soft_l1", q)
            if _score(x_again, Q, Q_free, half, q) < best[0]:
                x = x_again
                inliers = np.abs(_distances(x, Q, half)) < q.tolerance
    if inliers.sum() >= 6:  # polish on the inliers alone, without the robust loss
        x = _solve(x, Q[inliers], Q_free[inliers], half, "linear", q.subset(inliers))
    x = _centre_unseen_axes(x, P, half, noise.tolerance)
    distances = np.abs(_distances(x, P, half))
    inliers = distances < noise.tolerance
    rms = float(np.sqrt(np.mean(distances[inliers] ** 2))) if inliers.any() else float("inf")
    R_WB, p_WB = _pose(x)
    R_WO = _canonical(R_WB, model)
    p_WO = p_WB - R_WO @ model.box_center_O
    return BoxFit(R_WO, p_WO, rms, float(inliers.mean()), len(P), noise.rms_of(inliers))


def _centre_unseen_axes(
    x: np.ndarray, P: np.ndarray, half: np.ndarray, inlier_distance: np.ndarray | float
) -> np.ndarray:
    """Along a box axis neither of whose faces is seen (edge-on to the camera), the surface distance does
    not pin the box: it may slide while the points stay on the faces seen. Centre it there on the
    points' extent along that axis (the faces seen span the box's whole length along it)."""
    R, t = _pose(x)
    inliers = np.abs(_distances(x, P, half)) < inlier_distance
    q = (P[inliers] - t) @ R
    if len(q) < 6:
        return x
    ratio = np.abs(q) / half
    face = np.argmax(ratio, axis=1)  # which axis's face each point lies on
    shift = np.zeros(3)
    for axis in range(3):
        if np.count_nonzero(face == axis) < max(10, len(q) // 50):
            shift[axis] = (q[:, axis].max() + q[:, axis].min()) / 2.0
    if not shift.any():
        return x
    return np.concatenate([x[:3], t + R @ shift])


def _pose(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R (Rodrigues' formula for the rotation vector x[:3]) and t = x[3:]."""
    w = x[:3]
    theta = float(np.sqrt(w @ w))
    W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-8:
        return np.eye(3) + W, x[3:]
    return np.eye(3) + np.sin(theta) / theta * W + (1 - np.cos(theta)) / theta**2 * (W @ W), x[3:]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b of two N x 3 arrays (np.cross is slow for small arrays)."""
    return np.column_stack(
        [
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ]
    )


def _distances(x: np.ndarray, P: np.ndarray, half: np.ndarray) -> np.ndarray:
    R, t = _pose(x)
    return box_distance((P - t) @ R, half)


def _residuals(
    x: np.ndarray, P: np.ndarray, P_free: np.ndarray, half: np.ndarray, scale: np.ndarray | None = None
) -> np.ndarray:
    R, t = _pose(x)
    on_surface = box_distance((P - t) @ R, half)
    in_free_space = np.maximum(-box_distance((P_free - t) @ R, half), 0.0)
    if scale is not None:
        return np.concatenate([on_surface / scale, in_free_space / scale])
    return np.concatenate([on_surface, in_free_space])


def box_distance_gradient(q_B: np.ndarray, half: np.ndarray) -> np.ndarray:
    """The gradient (N x 3) of ``box_distance`` at q_B: the outward normal of the nearest face (inside)
    or the unit vector from the nearest surface point (outside)."""
    d = np.abs(q_B) - half
    sign = np.where(q_B < 0, -1.0, 1.0)
    positive = np.maximum(d, 0.0)
    norm = np.sqrt(np.einsum("ij,ij->i", positive, positive))
    outside = norm > 0
    gradient = np.zeros_like(q_B)
    gradient[outside] = sign[outside] * positive[outside] / norm[outside, None]
    inside = ~outside
    nearest = np.argmax(d[inside], axis=1)
    gradient[np.flatnonzero(inside), nearest] = sign[inside, nearest]
    return gradient


def _jacobian(
    x: np.ndarray, P: np.ndarray, P_free: np.ndarray, half: np.ndarray, scale: np.ndarray | None = None
) -> np.ndarray:
    """d residuals / d x, exactly: with q = R(w)^T (p - t), dq/dw = [q]x J_r(w) (SO(3)'s right Jacobian)
    and dq/dt = -R^T."""
    R, t = _pose(x)
    J_r = _right_jacobian(x[:3])
    blocks = []
    for points, free in ((P, False), (P_free, True)):
        q = (points - t) @ R
        g = box_distance_gradient(q, half)
        rows = np.hstack([_cross(g, q) @ J_r, -(g @ R.T)])
        if free:  # the residual is max(0, -distance)
            active = box_distance(q, half) < 0
            rows = np.where(active[:, None], -rows, 0.0)
        blocks.append(rows if scale is None else rows / scale[:, None])
    return np.vstack(blocks)


def _right_jacobian(w: np.ndarray) -> np.ndarray:
    theta = float(np.linalg.norm(w))
    W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-8:
        return np.asarray(np.eye(3) - 0.5 * W)
    return np.asarray(np.eye(3) - (1 - np.cos(theta)) / theta**2 * W + (theta - np.sin(theta)) / theta**3 * (W @ W))


def _solve(
    x0: np.ndarray, P: np.ndarray, P_free: np.ndarray, half: np.ndarray, loss: str, q: NoiseScales
) -> np.ndarray:
    result = least_squares(
        _residuals,
        x0,
        jac=_jacobian,
        args=(P, P_free, half, q.scale),
        loss=loss,
        f_scale=_ROBUST_SCALE if q.scale is None else 1.0,
        x_scale=np.array([0.1, 0.1, 0.1, 0.01, 0.01, 0.01]),
        xtol=1e-8,
        ftol=1e-8,
        max_nfev=100,
    )
    return np.asarray(result.x)


def _score(x: np.ndarray, P: np.ndarray, P_free: np.ndarray, half: np.ndarray, q: NoiseScales) -> float:
    """The mean squared residual in units of each point's tolerance, capped at 1 (an outlier costs 1)."""
    tolerance = q.tolerance if q.std is None else np.concatenate([q.tolerance, q.tolerance])
    r = np.minimum(np.abs(_residuals(x, P, P_free, half)) / tolerance, 1.0)
    return float(np.mean(r**2))


def _good_enough(x: np.ndarray, P: np.ndarray, half: np.ndarray, inlier_distance: float) -> bool:
    d = np.abs(_distances(x, P, half))
    return bool(np.mean(d < inlier_distance) > 0.99 and np.sqrt(np.mean(np.minimum(d, inlier_distance) ** 2)) < 1e-4)


def _starts(P: np.ndarray, half: np.ndarray) -> list[np.ndarray]:
    """Initial poses (rotation vector, centre) of B: each distinct extent up in turn, the most plausible
    first (the one whose height best matches the highest point above the lowest)."""
    (cx, cy), (w, h), angle = cv2.minAreaRect(P[:, :2].astype(np.float32))
    top = float(np.percentile(P[:, 2], 99))
    height_seen = top - float(np.percentile(P[:, 2], 1))
    starts: list[tuple[float, np.ndarray]] = []
    seen: set[tuple[float, ...]] = set()
    for up in (2, 0, 1):
        a, b = (i for i in range(3) if i != up)
        key = (round(half[up], 6), *sorted((round(half[a], 6), round(half[b], 6))))
        if key in seen:
            continue
        seen.add(key)
        yaw = np.radians(angle)
        if (half[a] >= half[b]) != (w >= h):  # the longer horizontal extent along the longer side
            yaw += np.pi / 2
        R = np.zeros((3, 3))
        R[:, up] = (0.0, 0.0, 1.0)
        R[:, a] = (np.cos(yaw), np.sin(yaw), 0.0)
        R[:, b] = np.cross(R[:, up], R[:, a])
        if np.linalg.det(R) < 0:
            R[:, b] *= -1.0
        x0 = np.concatenate([Rotation.from_matrix(R).as_rotvec(), [cx, cy, top - half[up]]])
        starts.append((abs(2 * half[up] - height_seen), x0))
    return [x0 for _, x0 in sorted(starts, key=lambda s: s[0])]


def _canonical(R_WB: np.ndarray, model: ObjectModel) -> np.ndarray:
    """The symmetric equivalent of R_WB nearest the identity (largest trace)."""
    candidates: list[np.ndarray] = [R_WB @ S for S in model.symmetries()]
    return max(candidates, key=lambda R: float(np.trace(R)))
