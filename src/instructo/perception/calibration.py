"""The camera's pose X_WC from a marker board seen at known poses: the maths of camera calibration.

    each view: color --ArucoDetector--> board markers' corners (pixels) + their points p_B on the board
               X_WT (the tool's pose, from the robot) X_TB (the board's mount) p_B --> p_W
    all views --solvePnP (SQPnP, then Levenberg-Marquardt) over every (p_W, pixel) pair--> X_CW --> X_WC

The board is an OpenCV ``GridBoard`` (``BoardSpec``): ``columns`` x ``rows`` markers of side ``marker``
(m) with ``separation`` (m) between them, from ``dictionary``, ids 0, 1, ... Its frame B (OpenCV's): the
origin at the top-left marker's top-left corner, x to the right of the printed board, y down it, z into
it (the printed face looks along -z). ``X_TB`` is where it is mounted on the tool. A board lying at a
known pose in W is the same with X_WT the identity.

Points from several tool poses, spread over the workspace, pin the camera down better than one
board's: the result's ``residual_px`` is the RMS reprojection error over all corners, ``residual_m``
the same at each corner's distance (what a pixel of error is there). A leaf: OpenCV and NumPy only.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from instructo.errors import PerceptionError
from instructo.perception.frame import CameraIntrinsics
from instructo.perception.markers import MarkerSpec, detect_markers, dictionary, refine_corners

__all__ = ["BoardSpec", "BoardView", "CameraSolution", "board_image", "detect_board", "solve_camera_pose"]


@dataclass(frozen=True)
class BoardSpec:
    """A grid of markers (OpenCV ``GridBoard``), sizes in m; ``margin``: the white border around it."""

    dictionary: str = "DICT_4X4_50"
    columns: int = 4
    rows: int = 3
    marker: float = 0.04
    separation: float = 0.01
    margin: float = 0.01
    first_id: int = 38  # its markers are ids first_id, first_id + 1, ...: 38-49, clear of the parts' usual low ids

    def __post_init__(self) -> None:
        count = int(dictionary(self.dictionary).bytesList.shape[0])
        if self.columns < 1 or self.rows < 1 or self.first_id < 0 or self.first_id + self.columns * self.rows > count:
            raise ValueError(
                f"a board of {self.columns} x {self.rows} markers from id {self.first_id} needs ids up to "
                f"{self.first_id + self.columns * self.rows - 1}; {self.dictionary} has 0 to {count - 1}"
            )
        if not (self.marker > 0 and self.separation >= 0 and self.margin >= 0):
            raise ValueError("board sizes must be positive (marker) or at least 0 (separation, margin)")

    @property
    def extent(self) -> tuple[float, float]:
        """The markers' area (width along B's x, height along B's y), m, without the margin."""
        return (
            self.columns * self.marker + (self.columns - 1) * self.separation,
            self.rows * self.marker + (self.rows - 1) * self.separation,
        )

    @property
    def centre_B(self) -> np.ndarray:
        w, h = self.extent
        return np.array([w / 2.0, h / 2.0, 0.0])

    @property
    def board(self) -> cv2.aruco.GridBoard:
        return _grid_board(self)


@functools.lru_cache(maxsize=8)
def _grid_board(spec: BoardSpec) -> cv2.aruco.GridBoard:
    ids = np.arange(spec.first_id, spec.first_id + spec.columns * spec.rows, dtype=np.int32)
    return cv2.aruco.GridBoard(
        (spec.columns, spec.rows), spec.marker, spec.separation, dictionary(spec.dictionary), ids
    )


def board_image(spec: BoardSpec, pixels_per_metre: float = 4000.0) -> np.ndarray:
    """The board as a gray image (uint8), its margin included: pixel (u, v) shows B's point
    ((u + 0.5) / ppm - margin, (v + 0.5) / ppm - margin) (print it at that scale)."""
    w, h = spec.extent
    inner = (round(w * pixels_per_metre), round(h * pixels_per_metre))
    image = spec.board.generateImage(inner, marginSize=0, borderBits=1)
    m = round(spec.margin * pixels_per_metre)
    return np.asarray(cv2.copyMakeBorder(image, m, m, m, m, cv2.BORDER_CONSTANT, value=255))


@dataclass(frozen=True, eq=False)
class BoardView:
    """One look at the board: the tool's pose X_WT (4 x 4) then, the corners seen (N x 2, pixels) and
    their points on the board p_B (N x 3, m)."""

    X_WT: np.ndarray
    pixels: np.ndarray
    points_B: np.ndarray  # noqa: N815 (the frame B in its name)


def detect_board(color: np.ndarray, spec: BoardSpec) -> tuple[np.ndarray, np.ndarray]:
    """The board's marker corners in an RGB image: (pixels N x 2, points on the board N x 3); empty when
    none is seen."""
    found = detect_markers(color, spec.dictionary)
    ids = {int(i) for i in np.asarray(spec.board.getIds()).ravel()}
    found = [(i, c) for i, c in found if i in ids]
    if not found:
        return np.zeros((0, 2)), np.zeros((0, 3))
    gray = cv2.cvtColor(color, cv2.COLOR_RGB2GRAY)
    corners = [
        refine_corners(gray, c, MarkerSpec(spec.dictionary, i, spec.marker))[0].reshape(1, 4, 2).astype(np.float32)
        for i, c in found
    ]
    marker_ids = np.array([[i] for i, _ in found], dtype=np.int32)
    points, pixels = spec.board.matchImagePoints(corners, marker_ids)
    return np.asarray(pixels, dtype=float).reshape(-1, 2), np.asarray(points, dtype=float).reshape(-1, 3)


@dataclass(frozen=True, eq=False)
class CameraSolution:
    """X_WC (4 x 4) and how well it explains the corners: RMS reprojection error (pixels) and that error at
    the corners' distance (m), over the ``points`` corners that agree (``outliers`` did not) in ``views``
    views."""

    X_WC: np.ndarray
    residual_px: float
    residual_m: float
    points: int
    views: int
    outliers: int = 0


def solve_camera_pose(
    views: Sequence[BoardView],
    intrinsics: CameraIntrinsics,
    X_TB: np.ndarray,
    *,
    min_points: int = 12,
    outlier_px: float = 3.0,
) -> CameraSolution:
    """The camera pose that best reprojects every view's board corners (the board mounted at ``X_TB`` on the
    tool); PerceptionError (``not_visible``) when too few corners were seen. Corners farther than ``outlier_px``
    from the consensus pose (RANSAC) are left out."""
    used = [v for v in views if len(v.pixels)]
    total = sum(len(v.pixels) for v in used)
    if total < min_points:
        raise PerceptionError(
            f"the camera saw {total} board corners in {len(used)} of {len(views)} views; calibration needs "
            f"{min_points} (is the board in view, facing the camera?)",
            kind="not_visible",
        )
    points_W = np.concatenate(
        [(v.X_WT @ X_TB)[:3, :3] @ v.points_B.T + (v.X_WT @ X_TB)[:3, 3:4] for v in used], axis=1
    ).T
    pixels = np.concatenate([v.pixels for v in used])
    K = intrinsics.K
    # RANSAC first: a corner matched to the wrong board point (a part's marker with a board id, a
    # reflection) must not pull the camera; then Levenberg-Marquardt on the corners that agree.
    ok, rvec, tvec, inliers = cv2.solvePnPRansac(
        points_W, pixels, K, None, reprojectionError=outlier_px, iterationsCount=200, flags=cv2.SOLVEPNP_SQPNP
    )
    if not ok or inliers is None or len(inliers) < min_points:
        raise PerceptionError("solvePnP found no camera pose that the board's corners agree on", kind="bad_fit")
    keep = np.asarray(inliers, dtype=np.intp).ravel()
    points_W, pixels = points_W[keep], pixels[keep]
    rvec, tvec = cv2.solvePnPRefineLM(points_W, pixels, K, None, rvec, tvec)
    R_CW = cv2.Rodrigues(rvec)[0]
    p_CW = np.asarray(tvec, dtype=float).ravel()
    projected = cv2.projectPoints(points_W, rvec, tvec, K, None)[0].reshape(-1, 2)
    gaps = np.linalg.norm(projected - pixels, axis=1)
    depth = (points_W @ R_CW.T + p_CW)[:, 2]
    X_WC = np.eye(4)
    X_WC[:3, :3] = R_CW.T
    X_WC[:3, 3] = -R_CW.T @ p_CW
    focal = math.sqrt(intrinsics.fx * intrinsics.fy)
    return CameraSolution(
        X_WC=X_WC,
        residual_px=float(np.sqrt(np.mean(gaps**2))),
        residual_m=float(np.sqrt(np.mean((gaps * depth / focal) ** 2))),
        points=len(pixels),
        views=len(used),
        outliers=total - len(pixels),
    )
