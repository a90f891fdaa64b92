"""``locate``: one object's pose from one RGB-D frame, or a ``PerceptionError`` that says why not.

    color --hue window--> mask --connected regions--> group by 3-D distance --> which group is it
          --> back-project --> box or cylinder fit (size, mesh) --> checks (points, outline seen,
          residual) --> Estimate

A plain function of the frame (images, intrinsics, camera pose) and the object's model: no
simulator inside, so the same call runs on a RealSense frame. It never guesses:

- ``not_visible``: no region of the object's color, or too few points with depth to fit;
- ``ambiguous``: two regions of its color farther apart than the object is long, or one region
  whose points no single box of its size explains (two objects of that color touching); with
  ``lookalikes`` (other objects of its colour, shape and size) each group of regions goes to the
  object whose last sighting (``last_seen``, from the graph) is nearest (``assignment``), and it is
  ambiguous when those sightings do not tell which is which: the message names the two;
- ``occluded``: the fitted box's outline in the image is covered by its pixels less than
  ``min_visible_fraction`` (something in front hides it);
- ``bad_fit``: the points lie farther from the box's (cylinder's) surface than ``max_rms``, or too
  many of its pixels fall outside the fitted outline.

A cylinder's yaw is undefined (``Estimate.symmetry`` "axial"): its orientation is the one
``last_seen`` gives it, tilted onto the fitted axis, or the identity.

Objects whose pose is known otherwise (the one held by the vacuum) can be passed as ``exclude``:
their outlines are cut out of the mask first.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from instructo.errors import PerceptionError
from instructo.geometry import Pose, Vector3, as_vector3
from instructo.perception.assignment import assign
from instructo.perception.backprojection import back_project, depth_std_at
from instructo.perception.box_fit import BoxFit, fit_box
from instructo.perception.cylinder_fit import CylinderFit, fit_cylinder
from instructo.perception.frame import RgbdFrame
from instructo.perception.model import ObjectModel, key_point, pose_matrix
from instructo.perception.segmentation import ColorWindow, Region, color_mask, regions

__all__ = ["Estimate", "LocateParams", "locate", "outline"]

_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
_PAD = 3  # pixels around the color's pixels in the working window (so the erosion sees their border)


@dataclass(frozen=True)
class LocateParams:
    """The estimator's tolerances (pixels, metres, fractions)."""

    window: ColorWindow = field(default_factory=ColorWindow)
    min_region_area: int = 12  # px: smaller specks of the color are ignored
    min_points: int = 40  # points with depth needed for a fit
    min_visible_fraction: float = 0.6  # of the fitted box's outline covered by its pixels
    inlier_distance: float = 0.003  # m from the box's surface
    min_inlier_fraction: float = 0.85
    max_unexplained_fraction: float = 0.15  # of its pixels, outside the fitted box's outline
    max_rms: float = 0.002  # m, of the inliers
    assignment_margin: float = 0.02  # m: look-alikes' last sightings must tell them apart by this much


@dataclass(frozen=True, eq=False)
class Estimate:
    """Where the camera sees an object, all in the world frame W (m, rad)."""

    name: str
    pose: Pose  # X_WO; the box's symmetric equivalent nearest the identity; a cylinder's last known yaw
    affordances: tuple[Vector3, ...]
    key_point: Vector3  # the affordance farthest from the table
    yaw: float  # rad about W's z of O's x axis (for an upright box: in [-pi/4, pi/4] when square); see symmetry
    tilt: float  # rad between O's z axis and W's z (0: upright)
    residual: float  # m: RMS distance of the inlier points to the box's surface
    inlier_fraction: float
    visible_fraction: float  # of the box's outline in the image, covered by its pixels
    n_points: int
    mask: np.ndarray = field(repr=False)  # H x W bool: the pixels used
    # "box": the orientation up to the box's symmetries; "axial": a cylinder, whose yaw is undefined
    # (turning it about its axis changes nothing seen): ``yaw`` is the one it last had, or 0
    symmetry: str = "box"

    @property
    def confidence(self) -> float:
        """0..1: the visible fraction times the inlier fraction, times exp(-residual / 1 mm)."""
        return float(self.visible_fraction * self.inlier_fraction * math.exp(-self.residual / 0.001))

    def summary(self) -> str:
        yaw = (
            f"yaw undefined (a cylinder; kept {math.degrees(self.yaw):.1f} deg)"
            if self.symmetry == "axial"
            else f"yaw {math.degrees(self.yaw):.1f} deg"
        )
        return (
            f"camera: residual {self.residual * 1000:.2f} mm, {self.visible_fraction:.0%} of its outline seen, "
            f"{self.n_points} points, {yaw}, tilt {math.degrees(self.tilt):.1f} deg"
        )


def locate(
    frame: RgbdFrame,
    model: ObjectModel,
    *,
    exclude: Sequence[tuple[ObjectModel, Pose]] = (),
    params: LocateParams | None = None,
    lookalikes: Sequence[ObjectModel] = (),
    last_seen: Mapping[str, Pose] | None = None,
) -> Estimate:
    """Locate ``model`` in ``frame``; raises PerceptionError (with ``kind``) when it cannot say for sure.

    ``lookalikes``: other objects that may be in view (those of the same colour, shape and size are
    told apart from it by ``last_seen``: where the graph last saw each object, by name)."""
    p = params if params is not None else LocateParams()
    name = model.name
    seen_before = {} if last_seen is None else last_seen
    alike = [o.name for o in lookalikes if o.name != name and model.looks_like(o, p.window.same_hue)]
    mask = color_mask(frame.color, model.color, p.window)
    for other, X_WO in exclude:
        mask &= ~outline(frame, other, X_WO)
    # Everything up to the fit works in the window around the pixels of its color (cheaper than the
    # whole image); the checks against the fitted box's outline look at the whole image again.
    left, top, width, height = cv2.boundingRect(mask.astype(np.uint8))
    H, W = mask.shape
    left, top = max(left - _PAD, 0), max(top - _PAD, 0)
    right, bottom = min(left + width + 2 * _PAD, W), min(top + height + 2 * _PAD, H)
    window = frame.crop(left, top, right - left, bottom - top)
    found = regions(np.ascontiguousarray(mask[top:bottom, left:right]), p.min_region_area) if width else []
    if not found:
        raise PerceptionError(
            f"{name!r} is not visible: no region of its color in the camera image "
            f"({int(mask.sum())} pixels of it, regions need {p.min_region_area})",
            kind="not_visible",
        )
    groups = _group(window, found, model.diagonal)
    if alike:
        last = {n: (seen_before[n].translation if n in seen_before else None) for n in (name, *alike)}
        groups = [groups[assign(name, [c for _, _, c in groups], last, p.assignment_margin)]]
    elif len(groups) > 1:
        where = "; ".join(f"({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f})" for _, _, c in groups[:4])
        raise PerceptionError(
            f"{name!r} is ambiguous: {len(groups)} separate regions of its color, around {where} m; "
            "more than one object looks like it",
            kind="ambiguous",
        )
    window_mask = groups[0][0]
    # The outermost ring of pixels mixes the object's color with what lies behind it, while their depth is
    # either's: fit the points inside it (the ring still counts for how much of the outline is seen).
    inner = cv2.erode(window_mask.astype(np.uint8), _CROSS).astype(bool)
    points, rim = back_project(window, inner), back_project(window, window_mask & ~inner)
    std_points, std_rim = depth_std_at(window, inner), depth_std_at(window, window_mask & ~inner)
    group_mask = np.zeros_like(mask)
    group_mask[top:bottom, left:right] = window_mask
    if len(points) < p.min_points:
        if std_points is None:
            points, rim = groups[0][1], rim[:0]
        else:  # the same points as the group's, in the order their standard deviations come in
            points, rim = back_project(window, window_mask), rim[:0]
            std_points, std_rim = depth_std_at(window, window_mask), np.zeros(0)
    point_std = None if std_points is None or std_rim is None else np.concatenate([std_points, std_rim])
    if len(points) < p.min_points:
        raise PerceptionError(
            f"{name!r} is not visible enough: {len(points)} points with depth, a fit needs {p.min_points}",
            kind="not_visible",
        )
    fit: BoxFit | CylinderFit
    if model.shape == "cylinder":
        prior = pose_matrix(seen_before[name])[0] if name in seen_before else None
        fit = fit_cylinder(
            points,
            model,
            frame.camera_position_W,
            inlier_distance=p.inlier_distance,
            rim_points_W=rim,
            R_prior=prior,
            point_std=point_std,
        )
    else:
        fit = fit_box(
            points,
            model,
            frame.camera_position_W,
            inlier_distance=p.inlier_distance,
            rim_points_W=rim,
            point_std=point_std,
        )
    X_WO = _pose(fit)
    seen = outline(frame, model, X_WO)
    visible = float((group_mask & seen).sum() / max(int(seen.sum()), 1))
    unexplained = float((group_mask & ~seen).sum() / max(int(group_mask.sum()), 1))
    if fit.inlier_fraction < p.min_inlier_fraction or unexplained > p.max_unexplained_fraction:
        low, high = np.percentile(points, [1.0, 99.0], axis=0)
        extent = float(np.linalg.norm(high - low))
        if extent > 1.15 * model.diagonal:
            raise PerceptionError(
                f"{name!r} is ambiguous: its color covers {extent * 100:.1f} cm, more than one object of its size "
                f"({model.diagonal * 100:.1f} cm across); two objects of that color touching?",
                kind="ambiguous",
            )
        if visible < p.min_visible_fraction:
            raise _occluded(name, visible, p)
        within = f"{p.inlier_distance * 1000:.0f} mm" + (
            f" and 3 x its RMS depth error ({fit.noise_rms * 1000:.1f} mm)" if fit.noise_rms else ""
        )
        raise PerceptionError(
            f"{name!r} does not fit its {model.shape}: {fit.inlier_fraction:.0%} of its {fit.n_points} points lie "
            f"within {within} of it (needs {p.min_inlier_fraction:.0%}) and "
            f"{unexplained:.0%} of its pixels outside it (tolerated: {p.max_unexplained_fraction:.0%})",
            kind="bad_fit",
        )
    if visible < p.min_visible_fraction:
        raise _occluded(name, visible, p)
    max_rms = math.hypot(p.max_rms, fit.noise_rms)  # the depth's own noise on top of a fit's
    if fit.rms > max_rms:
        noisy = f", with an RMS depth error of {fit.noise_rms * 1000:.1f} mm" if fit.noise_rms else ""
        raise PerceptionError(
            f"{name!r} does not fit its {model.shape}: residual {fit.rms * 1000:.1f} mm "
            f"(tolerated: {max_rms * 1000:.1f} mm{noisy})",
            kind="bad_fit",
        )
    affordances_W = np.asarray(model.affordances, dtype=float) @ fit.R_WO.T + fit.p_WO
    affordances = tuple(as_vector3(a) for a in affordances_W)
    R = fit.R_WO
    return Estimate(
        name=name,
        pose=X_WO,
        affordances=affordances,
        key_point=key_point(affordances),
        yaw=float(math.atan2(R[1, 0], R[0, 0])),
        tilt=float(math.acos(float(np.clip(R[2, 2], -1.0, 1.0)))),
        residual=fit.rms,
        inlier_fraction=fit.inlier_fraction,
        visible_fraction=visible,
        n_points=fit.n_points,
        mask=group_mask & seen,
        symmetry="axial" if model.shape == "cylinder" else "box",
    )


def outline(frame: RgbdFrame, model: ObjectModel, X_WO: Pose) -> np.ndarray:
    """H x W bool: the image of ``model`` at X_WO (the convex hull of its projected outline points: a box's
    corners, a cylinder's rims)."""
    k = frame.intrinsics
    result = np.zeros((k.height, k.width), dtype=np.uint8)
    R_WO, p_WO = pose_matrix(X_WO)
    corners_W = model.outline_points_O @ R_WO.T + p_WO
    R_WC, p_WC = frame.X_WC[:3, :3], frame.X_WC[:3, 3]
    corners_C = (corners_W - p_WC) @ R_WC
    if np.any(corners_C[:, 2] <= 1e-3):
        return result.astype(bool)  # behind or at the lens: no sensible outline
    uv = np.round(k.project(corners_C) * 16.0).astype(np.int32)  # 4 bits of sub-pixel position
    hull = cv2.convexHull(uv.reshape(-1, 1, 2))
    cv2.fillConvexPoly(result, hull, 1, lineType=cv2.LINE_8, shift=4)
    return result.astype(bool)


def _group(frame: RgbdFrame, found: list[Region], reach: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Regions whose 3-D centres lie within ``reach`` of each other are one object (split in the image by
    something in front); returns each group's mask, points and centre, the most points first."""
    parts = []
    for region in found:
        points = back_project(frame, region.mask)
        if len(points):
            parts.append((region.mask, points, np.median(points, axis=0)))
    groups: list[list[int]] = []
    for i, (_, _, centre) in enumerate(parts):
        near = [g for g in groups if any(np.linalg.norm(parts[j][2] - centre) < reach for j in g)]
        merged = [i] + [j for g in near for j in g]
        groups = [g for g in groups if g not in near] + [merged]
    result = []
    for g in groups:
        mask = np.logical_or.reduce([parts[j][0] for j in g])
        points = np.concatenate([parts[j][1] for j in g])
        result.append((mask, points, np.median(points, axis=0)))
    return sorted(result, key=lambda r: -len(r[1]))


def _pose(fit: BoxFit | CylinderFit) -> Pose:
    q = _quaternion(fit.R_WO)
    return Pose(as_vector3([float(v) for v in fit.p_WO]), q)


def _quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return (float(x), float(y), float(z), float(w))


def _occluded(name: str, visible: float, p: LocateParams) -> PerceptionError:
    return PerceptionError(
        f"{name!r} is partly hidden: {visible:.0%} of its outline is visible, the fit needs "
        f"{p.min_visible_fraction:.0%} (something in front of it?)",
        kind="occluded",
    )
