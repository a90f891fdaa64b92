"""Fiducial markers: an object's pose from an ArUco / AprilTag marker on one of its faces.

    color --gray--> ArucoDetector (subpixel corners) --> the marker with this id, once
          --> solvePnP (IPPE_SQUARE): is it facing the camera enough?
          --> the face's depth inside the marker --> plane (SVD) --> the corners' rays cut that plane
          --> the square fitted to those four points (Kabsch) = X_CM --> X_WO = X_WC X_CM X_MO

A ``MarkerSpec`` says which marker (``dictionary``: one of OpenCV's predefined ones, ``id``), its
side ``size`` (m, the black square, without the white margin) and the face of the object's bounding
box it sits on, centred: ``top`` (+z of O), ``bottom`` (-z), ``front`` (+x), ``back`` (-x), ``left``
(+y), ``right`` (-y). The marker's frame M: origin at its centre on the face, z out of the face,
y towards the marker image's top edge, x to its right. On a side face the image's top points up
(O's +z); on ``top`` and ``bottom`` it points along O's +x (seen from the robot's base, the image
is upright). A printed marker needs a white margin of one module (one of its squares) around it:
``plate_size`` is the side with that margin, and it must fit on the face.

``locate_marker`` fails with a ``PerceptionError`` like the colour estimator: ``not_visible`` (the
marker is not in the image), ``ambiguous`` (it is there twice), ``oblique`` (its face turns more than
``max_obliquity`` away from the camera: its corners would say little), ``bad_fit`` (its corners and
the face's depth disagree). The pose it gives is unique: a marker has no symmetry
(``Estimate.symmetry`` "marker"). A leaf like the rest of ``instructo.perception`` (OpenCV, NumPy).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from instructo.errors import PerceptionError
from instructo.geometry import Pose, as_vector3
from instructo.perception.backprojection import valid_depth
from instructo.perception.frame import RgbdFrame
from instructo.perception.locate import Estimate
from instructo.perception.model import ObjectModel, key_point

__all__ = [
    "FACES",
    "MARKER_DICTIONARIES",
    "MarkerParams",
    "MarkerSpec",
    "detect_markers",
    "dictionary",
    "locate_marker",
    "marker_image",
    "marker_summary",
    "refine_corners",
]


def _dictionary_names() -> tuple[str, ...]:
    """OpenCV's predefined dictionaries, each once (``DICT_APRILTAG_36h11``, not also its alias ``..36H11``)."""
    names = {n for n in dir(cv2.aruco) if n.startswith("DICT_")}
    return tuple(sorted(n for n in names if n.replace("H", "h") == n or n.replace("H", "h") not in names))


#: The dictionaries a marker may come from (``cv2.aruco``'s predefined ones).
MARKER_DICTIONARIES: tuple[str, ...] = _dictionary_names()

#: face -> (the face's outward normal z_M in O, the marker image's up direction y_M in O).
FACES: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "top": ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0)),
    "bottom": ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0)),
    "front": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "back": ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "left": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "right": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
}
_STANDOFF = 1e-4  # m: the twin draws the marker this far out of its face (no z-fighting)


@functools.lru_cache(maxsize=32)
def dictionary(name: str) -> cv2.aruco.Dictionary:
    """OpenCV's predefined dictionary of that name; ValueError lists the known ones."""
    if name not in MARKER_DICTIONARIES and name.replace("H", "h") not in MARKER_DICTIONARIES:
        raise ValueError(f"unknown marker dictionary {name!r}; known: {', '.join(MARKER_DICTIONARIES)}")
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


@dataclass(frozen=True)
class MarkerSpec:
    """A marker on a face of an object's bounding box (see the module's frames); ``size`` in m."""

    dictionary: str
    id: int
    size: float
    face: str = "top"

    def __post_init__(self) -> None:
        found = dictionary(self.dictionary)
        count = int(found.bytesList.shape[0])
        if isinstance(self.id, bool) or not isinstance(self.id, int) or not 0 <= self.id < count:
            raise ValueError(
                f"marker id must be a whole number from 0 to {count - 1} for {self.dictionary}, got {self.id!r}"
            )
        if not (isinstance(self.size, int | float) and math.isfinite(self.size) and self.size > 0):
            raise ValueError(f"marker size must be a positive number of metres, got {self.size!r}")
        if self.face not in FACES:
            raise ValueError(f"unknown face {self.face!r}; allowed: {', '.join(FACES)}")

    @property
    def modules(self) -> int:
        """Squares along the marker's side: its bits plus the black border."""
        return int(dictionary(self.dictionary).markerSize) + 2

    @property
    def plate_size(self) -> float:
        """The side with the white margin of one module around the marker (m): what must fit on the face."""
        return self.size * (self.modules + 2) / self.modules

    def face_extents(self, size: tuple[float, float, float]) -> tuple[float, float]:
        """The face's two extents (m) for a bounding box of ``size``."""
        normal = np.abs(np.asarray(FACES[self.face][0]))
        sides = [float(s) for s, n in zip(size, normal, strict=True) if n < 0.5]
        return (sides[0], sides[1])

    def X_OM(self, size: tuple[float, float, float], centre: tuple[float, float, float]) -> np.ndarray:
        """The marker's pose in O (4 x 4) on a bounding box of ``size`` centred at ``centre`` (in O)."""
        z, y = (np.asarray(v) for v in FACES[self.face])
        x = np.cross(y, z)
        X = np.eye(4)
        X[:3, :3] = np.column_stack([x, y, z])
        X[:3, 3] = np.asarray(centre) + z * (abs(float(z @ np.asarray(size))) / 2.0 + _STANDOFF)
        return X

    @property
    def corners_M(self) -> np.ndarray:
        """The marker's corners in M (4 x 3), in OpenCV's order: top-left, top-right, bottom-right, bottom-left."""
        h = self.size / 2.0
        return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def marker_image(name: str, marker_id: int, pixels_per_module: int = 32) -> np.ndarray:
    """The marker as a gray image (uint8) with its white margin of one module: what the twin draws."""
    found = dictionary(name)
    modules = int(found.markerSize) + 2
    image = cv2.aruco.generateImageMarker(found, marker_id, modules * pixels_per_module, borderBits=1)
    m = pixels_per_module
    return np.asarray(cv2.copyMakeBorder(image, m, m, m, m, cv2.BORDER_CONSTANT, value=255))


@dataclass(frozen=True)
class MarkerParams:
    """The marker path's tolerances."""

    max_obliquity: float = math.radians(60.0)  # rad between the face's normal and the line to the camera
    shrink: float = 0.8  # the depth is read inside the marker scaled by this about its centre
    min_depth_points: int = 20  # fewer: the pose from the corners alone (solvePnP)
    inlier_distance: float = 0.003  # m from the face's plane
    max_rms: float = 0.003  # m: of the depth points to the plane, and of the corners to the square
    max_disagreement: float = math.radians(15.0)  # rad between the corners' plane (PnP) and the depth's


@functools.lru_cache(maxsize=32)
def _detector(name: str) -> cv2.aruco.ArucoDetector:
    params = cv2.aruco.DetectorParameters()
    # AprilTag's quad fit finds small markers (15-20 px across) the default contour pass misses
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
    return cv2.aruco.ArucoDetector(dictionary(name), params)


_ECC_PIXELS_PER_MODULE = 4
_ECC_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-6)


def refine_corners(gray: np.ndarray, corners: np.ndarray, marker: MarkerSpec) -> tuple[np.ndarray, float]:
    """The marker's corners (4 x 2) refined by aligning its known image with the camera's (ECC over a
    homography: every edge of its pattern counts, not only its four corners), and the alignment's
    correlation (0..1); the corners as given and 0 when the alignment does not converge.

    Measured on the twin's 15-20 px markers: corner errors 0.55 px (AprilTag's quad fit) -> 0.1-0.3 px."""
    template = marker_image(marker.dictionary, marker.id, _ECC_PIXELS_PER_MODULE).astype(np.float32)
    a, b = _ECC_PIXELS_PER_MODULE - 0.5, template.shape[0] - _ECC_PIXELS_PER_MODULE - 0.5  # pixel centres at integers
    square = np.array([[a, a], [b, a], [b, b], [a, b]], dtype=np.float32)
    H = cv2.getPerspectiveTransform(square, corners.astype(np.float32)).astype(np.float32)
    try:
        correlation, H = cv2.findTransformECC(  # type: ignore[call-overload]
            template, gray.astype(np.float32), H, cv2.MOTION_HOMOGRAPHY, _ECC_CRITERIA, None, 1
        )
    except cv2.error:
        return corners, 0.0
    refined = cv2.perspectiveTransform(square.reshape(-1, 1, 2), H).reshape(4, 2).astype(float)
    if np.max(np.linalg.norm(refined - corners, axis=1)) > 2.0:  # wandered off: keep the detector's
        return corners, 0.0
    return refined, float(correlation)


def detect_markers(color: np.ndarray, name: str) -> list[tuple[int, np.ndarray]]:
    """Every marker of dictionary ``name`` in an RGB image: (id, its 4 x 2 corners in pixels, OpenCV's order)."""
    gray = cv2.cvtColor(color, cv2.COLOR_RGB2GRAY)
    corners, ids, _ = _detector(name).detectMarkers(gray)
    if ids is None:
        return []
    return [(int(i), np.asarray(c, dtype=float).reshape(4, 2)) for i, c in zip(ids.ravel(), corners, strict=True)]


def locate_marker(
    frame: RgbdFrame, model: ObjectModel, marker: MarkerSpec, params: MarkerParams | None = None
) -> Estimate:
    """Locate ``model`` by ``marker`` in ``frame``; raises PerceptionError (with ``kind``) when it cannot
    say for sure (see the module)."""
    p = params if params is not None else MarkerParams()
    name = model.name
    what = f"marker {marker.id} ({marker.dictionary})"
    seen = detect_markers(frame.color, marker.dictionary)
    mine = [c for i, c in seen if i == marker.id]
    if not mine:
        others = sorted({i for i, _ in seen})
        also = f"; it sees {marker.dictionary} ids {', '.join(map(str, others))}" if others else ""
        raise PerceptionError(f"{name!r} is not visible: no {what} in the camera image{also}", kind="not_visible")
    if len(mine) > 1:
        where = "; ".join(f"({c[:, 0].mean():.0f}, {c[:, 1].mean():.0f})" for c in mine)
        raise PerceptionError(
            f"{name!r} is ambiguous: {what} is in the image {len(mine)} times, at pixels {where}; "
            "give each object a marker of its own",
            kind="ambiguous",
        )
    uv, _ = refine_corners(cv2.cvtColor(frame.color, cv2.COLOR_RGB2GRAY), mine[0], marker)
    K = frame.intrinsics.K
    # The corners alone (IPPE for a square): the face's normal in C, and its obliquity to the camera.
    ok, rvecs, tvecs, errors = cv2.solvePnPGeneric(marker.corners_M, uv, K, None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        raise PerceptionError(f"{name!r}: solvePnP found no pose for {what}", kind="bad_fit")
    best = int(np.argmin(np.asarray(errors).ravel()))
    R_pnp = cv2.Rodrigues(rvecs[best])[0]
    p_pnp = np.asarray(tvecs[best], dtype=float).ravel()
    obliquity = _obliquity(R_pnp[:, 2], p_pnp)
    if obliquity > p.max_obliquity:
        raise PerceptionError(
            f"{name!r}: {what} is too oblique: its face turns {math.degrees(obliquity):.0f} deg away from the "
            f"camera (tolerated: {math.degrees(p.max_obliquity):.0f} deg), so its corners say little of its pose",
            kind="oblique",
        )
    # The face's depth inside the marker: a plane; the corners' rays cut it where the corners are.
    quad = np.zeros(frame.depth.shape, dtype=np.uint8)
    centre = uv.mean(axis=0)
    inner = centre + p.shrink * (uv - centre)
    cv2.fillConvexPoly(quad, np.round(inner * 16).astype(np.int32).reshape(-1, 1, 2), 1, lineType=cv2.LINE_8, shift=4)
    mask = quad.astype(bool) & valid_depth(frame.depth)
    points_C = _back_project_C(frame, mask)
    rays = np.column_stack([uv, np.ones(4)]) @ np.linalg.inv(K).T
    if len(points_C) >= p.min_depth_points:
        mid = np.median(points_C, axis=0)
        normal = np.linalg.svd(points_C - mid)[2][2]
        if normal @ mid > 0:
            normal = -normal  # towards the camera
        distances = (points_C - mid) @ normal
        inliers = np.abs(distances) <= p.inlier_distance
        if inliers.sum() >= p.min_depth_points:  # refit on the inliers (a corner of the face's edge, a speck)
            mid = points_C[inliers].mean(axis=0)
            normal = np.linalg.svd(points_C[inliers] - mid)[2][2]
            normal = -normal if normal @ mid > 0 else normal
            distances = (points_C - mid) @ normal
        plane_rms = float(np.sqrt(np.mean(distances[np.abs(distances) <= p.inlier_distance] ** 2)))
        inlier_fraction = float(np.mean(np.abs(distances) <= p.inlier_distance))
        disagreement = math.acos(float(np.clip(normal @ R_pnp[:, 2], -1.0, 1.0)))
        if disagreement > p.max_disagreement:
            raise PerceptionError(
                f"{name!r} does not fit {what}: its corners put its face {math.degrees(disagreement):.0f} deg "
                f"from the plane of the depth inside it (tolerated: {math.degrees(p.max_disagreement):.0f} deg)",
                kind="bad_fit",
            )
        corners_C = rays * ((mid @ normal) / (rays @ normal))[:, None]
        R_CM, p_CM, corner_rms = _fit_square(marker.corners_M, corners_C)
        n_points = len(points_C)
    else:  # a camera without depth on the marker (black print on some sensors): the corners alone
        R_CM, p_CM, plane_rms, corner_rms = R_pnp, p_pnp, 0.0, 0.0
        inlier_fraction, n_points = 1.0, 0
    residual = max(plane_rms, corner_rms)
    if residual > p.max_rms:
        raise PerceptionError(
            f"{name!r} does not fit {what}: residual {residual * 1000:.1f} mm (the face's depth to its plane "
            f"{plane_rms * 1000:.1f} mm, the corners to the square {corner_rms * 1000:.1f} mm; tolerated: "
            f"{p.max_rms * 1000:.1f} mm)",
            kind="bad_fit",
        )
    X_CM = np.eye(4)
    X_CM[:3, :3], X_CM[:3, 3] = R_CM, p_CM
    X_OM = marker.X_OM(model.size, as_vector3(model.box_center_O.tolist()))
    X_WO = frame.X_WC @ X_CM @ np.linalg.inv(X_OM)
    R, t = X_WO[:3, :3], X_WO[:3, 3]
    pose = _pose(R, t)
    affordances_W = np.asarray(model.affordances, dtype=float) @ R.T + t
    affordances = tuple(as_vector3(a) for a in affordances_W)
    used = np.zeros(frame.depth.shape, dtype=np.uint8)
    cv2.fillConvexPoly(used, np.round(uv * 16).astype(np.int32).reshape(-1, 1, 2), 1, lineType=cv2.LINE_8, shift=4)
    return Estimate(
        name=name,
        pose=pose,
        affordances=affordances,
        key_point=key_point(affordances),
        yaw=float(math.atan2(R[1, 0], R[0, 0])),
        tilt=float(math.acos(float(np.clip(R[2, 2], -1.0, 1.0)))),
        residual=residual,
        inlier_fraction=inlier_fraction,
        visible_fraction=1.0,  # all four corners were found
        n_points=n_points,
        mask=used.astype(bool),
        symmetry="marker",
    )


def marker_summary(estimate: Estimate, marker: MarkerSpec) -> str:
    """What the marker path saw, in words (the reason of a succeeded locate)."""
    return (
        f"camera, marker {marker.id} ({marker.dictionary}) on its {marker.face}: residual "
        f"{estimate.residual * 1000:.2f} mm, {estimate.n_points} depth points on the face, "
        f"yaw {math.degrees(estimate.yaw):.1f} deg, tilt {math.degrees(estimate.tilt):.1f} deg"
    )


def _obliquity(normal_C: np.ndarray, p_CM: np.ndarray) -> float:
    """rad between a face's outward normal and the line from the face to the camera (0: facing it)."""
    to_camera = -p_CM / np.linalg.norm(p_CM)
    return math.acos(float(np.clip(normal_C @ to_camera, -1.0, 1.0)))


def _back_project_C(frame: RgbdFrame, mask: np.ndarray) -> np.ndarray:
    """Points (N x 3) in C at the pixels of ``mask``."""
    v, u = np.nonzero(mask)
    z = frame.depth[v, u].astype(float)
    k = frame.intrinsics
    return np.column_stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z])


def _fit_square(model_M: np.ndarray, measured_C: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """R_CM, p_CM of the rigid motion taking ``model_M`` nearest to ``measured_C`` (Kabsch), and the RMS gap (m)."""
    a, b = model_M.mean(axis=0), measured_C.mean(axis=0)
    U, _, Vt = np.linalg.svd((model_M - a).T @ (measured_C - b))
    D = np.diag([1.0, 1.0, float(np.sign(np.linalg.det(Vt.T @ U.T)))])
    R = Vt.T @ D @ U.T
    p = b - R @ a
    gap = measured_C - (model_M @ R.T + p)
    return R, p, float(np.sqrt(np.mean(np.sum(gap**2, axis=1))))


def _pose(R: np.ndarray, t: np.ndarray) -> Pose:
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return Pose(as_vector3([float(v) for v in t]), (float(x), float(y), float(z), float(w)))
