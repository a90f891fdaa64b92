"""Camera calibration with the robot: a board on the tool, a few poses, the camera's pose X_WC.

    calibration_poses(camera position) --> tool poses X_WT spread over the workspace, board facing the camera
    for each: robot.cartesian (move) --> robot.observe().tip (X_WT) + robot.camera_frame() (color)
              --perception.calibration.detect_board--> corners
    solve_camera_pose(all views, intrinsics, X_TB) --> CameraCalibration --write--> calibration file

A ``BoardMount`` is the board (``perception.calibration.BoardSpec``) and where it sits on the tool,
``X_TB``. The default, ``DEFAULT_MOUNT``: a 4 x 3 grid of 4 cm ``DICT_4X4_50`` markers (21 x 16 cm with
its margin) 10 cm in front of the suction tip along T's x and 7 cm up, its print facing T's +x tilted
30 degrees up, so that with the tool pointing down and turned towards the camera the camera sees it
whole. The twin mounts it with ``TwinConfig(calibration_board=DEFAULT_MOUNT)``; on a real robot,
print ``board_image`` at its scale and fix it there (or measure where it is and give that ``X_TB``).

The calibration file (YAML, the scene's ``camera: {calibration: FILE}`` names it) holds X_WC
(``translation`` m, ``orientation`` quaternion x, y, z, w; camera frame C: +z out of the lens, +x to
the image's right, +y down), the residuals and what they came from.
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from instructo.errors import RobotError
from instructo.geometry import Pose
from instructo.perception.calibration import BoardSpec, BoardView, board_image, detect_board, solve_camera_pose
from instructo.perception.frame import CameraIntrinsics
from instructo.robot.interface import CartesianGoal, GoalStatus, Robot

__all__ = [
    "DEFAULT_MOUNT",
    "BoardMount",
    "CameraCalibration",
    "calibrate_camera",
    "calibration_poses",
    "pinhole",
    "read_calibration",
    "write_board_image",
]


def _matrix(pose: Pose) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = Rotation.from_quat(pose.orientation).as_matrix()
    X[:3, 3] = pose.translation
    return X


def _pose(X: np.ndarray) -> Pose:
    x, y, z, w = Rotation.from_matrix(X[:3, :3]).as_quat()
    t = X[:3, 3]
    return Pose((float(t[0]), float(t[1]), float(t[2])), (float(x), float(y), float(z), float(w)))


def _default_X_TB(board: BoardSpec) -> Pose:
    """The board's centre 10 cm ahead of the tip along T's x and 7 cm up, its print facing T's +x tilted
    30 degrees up, the print's top edge up (B: y down the print, z into it)."""
    tilt = math.radians(30.0)
    facing = np.array([math.cos(tilt), 0.0, math.sin(tilt)])  # the print's outward normal, -z_B
    z_B = -facing
    y_B = np.array([math.sin(tilt), 0.0, -math.cos(tilt)])  # down the print
    x_B = np.cross(y_B, z_B)
    R = np.column_stack([x_B, y_B, z_B])
    centre_T = np.array([0.10, 0.0, 0.07])
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = centre_T - R @ board.centre_B
    return _pose(X)


@dataclass(frozen=True)
class BoardMount:
    """A calibration board and its pose X_TB on the tool."""

    board: BoardSpec = field(default_factory=BoardSpec)
    X_TB: Pose = field(default_factory=lambda: _default_X_TB(BoardSpec()))


DEFAULT_MOUNT = BoardMount()


@dataclass(frozen=True)
class CameraCalibration:
    """The camera's pose X_WC found from the board, and how well it explains what the camera saw."""

    X_WC: Pose
    residual_px: float  # RMS reprojection error over every corner
    residual_m: float  # that error at each corner's distance from the camera
    points: int
    views: int
    board: BoardSpec = field(default_factory=BoardSpec)
    time: str = ""  # ISO 8601, when it was made

    def summary(self) -> str:
        x, y, z = self.X_WC.translation
        return (
            f"camera at ({x:.4f}, {y:.4f}, {z:.4f}) m; residual {self.residual_px:.3f} px "
            f"({self.residual_m * 1000:.2f} mm at the board) over {self.points} corners in {self.views} views"
        )

    def write(self, path: Path | str) -> Path:
        """Write the calibration file (YAML)."""
        target = Path(path)
        data: dict[str, Any] = {
            "X_WC": self.X_WC.to_dict(),
            "residual_px": round(self.residual_px, 4),
            "residual_mm": round(self.residual_m * 1000, 4),
            "points": self.points,
            "views": self.views,
            "board": asdict(self.board),
            "time": self.time,
        }
        header = (
            "# The workspace camera's pose X_WC, written by `instructo calibrate-camera` (see docs/calibration.md).\n"
            "# translation m, orientation quaternion x, y, z, w; camera frame: +z out of the lens, +x right, +y down.\n"
        )
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(header + yaml.safe_dump(data, sort_keys=False))
        return target


def read_calibration(path: Path | str) -> CameraCalibration:
    """A calibration file; RobotError saying what is wrong with it."""
    source = Path(path)
    try:
        data = yaml.safe_load(source.read_text())
        pose = data["X_WC"]
        board = BoardSpec(**data.get("board", {}))
        return CameraCalibration(
            X_WC=Pose(tuple(pose["translation"]), tuple(pose["orientation"])),
            residual_px=float(data.get("residual_px", math.nan)),
            residual_m=float(data.get("residual_mm", math.nan)) / 1000.0,
            points=int(data.get("points", 0)),
            views=int(data.get("views", 0)),
            board=board,
            time=str(data.get("time", "")),
        )
    except (OSError, yaml.YAMLError) as exc:
        raise RobotError(f"cannot read camera calibration {source}: {exc}") from exc
    except (KeyError, TypeError, ValueError) as exc:
        raise RobotError(
            f"camera calibration {source} is malformed ({exc!r}); it needs X_WC: {{translation: [x, y, z], "
            "orientation: [qx, qy, qz, qw]}} (run instructo calibrate-camera to write one)"
        ) from exc


def pinhole(width: int, height: int, fov_y: float) -> CameraIntrinsics:
    """The intrinsics of a scene's camera entry (square pixels, the principal point at the centre)."""
    return CameraIntrinsics.from_fov_y(width, height, fov_y)


def write_board_image(path: Path | str, mount: BoardMount = DEFAULT_MOUNT) -> Path:
    """The board to print, as a PNG at 4000 px per metre (with its white margin)."""
    import cv2

    target = Path(path)
    if not cv2.imwrite(str(target), board_image(mount.board)):
        raise RobotError(f"could not write the board image to {target}")
    return target


def calibration_poses(camera_position: Sequence[float], count: int = 8) -> tuple[Pose, ...]:
    """``count`` tool poses (2 to 12) over the table in front of the robot, the tool pointing down and turned
    about the vertical so that the default mount's board faces the camera (alternately 12 degrees either
    side, so the views differ in angle as well as place)."""
    if not 2 <= count <= 12:
        raise RobotError(f"calibration takes 2 to 12 poses, got {count}")
    spots = [
        (x, y, z) for z in (0.28, 0.42) for x in (0.40, 0.55) for y in (-0.15, 0.15, 0.0)
    ]  # fmt: skip
    poses = []
    cx, cy = float(camera_position[0]), float(camera_position[1])
    for k, (x, y, z) in enumerate(spots[:count]):
        yaw = math.atan2(cy - y, cx - x) + math.radians(12.0 if k % 2 else -12.0)
        poses.append(Pose((x, y, z), (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))))
    return tuple(poses)


def calibrate_camera(
    robot: Robot,
    intrinsics: CameraIntrinsics,
    poses: Sequence[Pose],
    mount: BoardMount = DEFAULT_MOUNT,
    *,
    speed: float = 0.15,
    timeout: float = 120.0,
) -> CameraCalibration:
    """Visit ``poses`` with the board on the tool, look at it from the fixed camera at each, and solve for
    X_WC. Raises RobotError when a move fails and PerceptionError when the board is not seen enough."""
    views = []
    for target in poses:
        handle = robot.cartesian.send_goal(CartesianGoal(target=target, speed=speed))
        result = handle.result(timeout)
        if result is None or result.status != GoalStatus.SUCCEEDED:
            why = "no result in time" if result is None else f"{result.status}: {result.reason}"
            raise RobotError(f"calibration: the move to {target.translation} failed ({why})")
        tip = robot.observe().tip
        pixels, points = detect_board(robot.camera_frame().image, mount.board)
        views.append(BoardView(_matrix(tip), pixels, points))
    solution = solve_camera_pose(views, intrinsics, _matrix(mount.X_TB))
    return CameraCalibration(
        X_WC=_pose(solution.X_WC),
        residual_px=solution.residual_px,
        residual_m=solution.residual_m,
        points=solution.points,
        views=solution.views,
        board=mount.board,
        time=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    )
