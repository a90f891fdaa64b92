"""Marker perception and camera calibration on the twin: accuracy figures as one JSON object.

    python bench/markers.py [--scenes 10] [--seed 1]

Scenes: a grey box (7 cm DICT_4X4_50 marker) and a grey mesh part (the tray cell's carrier at 2.5 x,
6 cm DICT_APRILTAG_16h5) placed and turned at random over the table; each located by its marker.
Then ``calibrate_camera`` from the default mount's eight poses. Figures: position and orientation
error against the twin's truth (p50, p95, max), locates that failed with their kinds, the calibration's
error and residual, and the locate time (render + estimate).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from instructo.geometry import Pose
from instructo.robot.calibration import DEFAULT_MOUNT, calibrate_camera, calibration_poses, pinhole
from instructo.robot.interface import GoalStatus, PerceptionGoal
from instructo.robot.twin import DrakeTwin, TwinConfig
from instructo.robot.twin.camera import X_WC_looking_at

HEX = Path(__file__).resolve().parents[1] / "src" / "instructo" / "robot" / "twin" / "scenes" / "carrier.obj"
MARKED = """
table: {size: [1.2, 1.4, 0.05], center_xy: [0.35, 0.0], rgba: [0.62, 0.52, 0.40, 1]}
camera: {position: [1.45, -0.60, 0.95], target: [0.28, 0.0, 0.24]}
home_tip: {translation: [0.45, 0.0, 0.30]}
objects:
  - {name: grey_box, size: [0.10, 0.10, 0.05], rgba: [0.5, 0.5, 0.52, 1], position_xy: [0.55, 0.15],
     marker: {dictionary: DICT_4X4_50, id: 3, size: 0.07, face: top}}
  - {name: part, shape: mesh, mesh: carrier.obj, scale: 0.0025, rgba: [0.45, 0.45, 0.47, 1], position_xy: [0.45, -0.15],
     marker: {dictionary: DICT_APRILTAG_16h5, id: 5, size: 0.06, face: top}}
  - {name: red, size: [0.04, 0.04, 0.05], rgba: [0.85, 0.10, 0.10, 1], position_xy: [0.35, 0.0]}
"""


def _stats(values: np.ndarray) -> dict[str, float]:
    p50, p95 = (float(np.percentile(values, q)) for q in (50, 95))
    return {"p50": p50, "p95": p95, "max": float(values.max())}


def _yawed(x: float, y: float, z: float, yaw: float) -> Pose:
    return Pose((x, y, z), (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    folder = Path(tempfile.mkdtemp(prefix="bench-markers-"))
    (folder / "carrier.obj").write_bytes(HEX.read_bytes())
    (folder / "marked.yaml").write_text(MARKED)
    errors: list[tuple[float, float]] = []
    failures: dict[str, int] = {}
    times = []
    with DrakeTwin(TwinConfig(scene=folder / "marked.yaml", calibration_board=DEFAULT_MOUNT)) as twin:
        for _ in range(args.scenes):
            box = _yawed(rng.uniform(0.45, 0.60), rng.uniform(0.05, 0.25), 0.025, rng.uniform(-math.pi, math.pi))
            part = _yawed(rng.uniform(0.30, 0.45), rng.uniform(-0.30, -0.12), 0.0, rng.uniform(-math.pi, math.pi))
            twin.resume({"grey_box": box, "part": part})
            truth = {o.name: o.pose for o in twin.observe().objects}
            for name in ("grey_box", "part"):
                start = time.perf_counter()
                result = twin.perception.send_goal(PerceptionGoal(name)).result(30)
                times.append(time.perf_counter() - start)
                if result is None or result.status != GoalStatus.SUCCEEDED or result.value is None:
                    kind = "timeout" if result is None else result.code
                    failures[kind] = failures.get(kind, 0) + 1
                    continue
                errors.append((result.value.pose.distance_to(truth[name]), result.value.pose.angle_to(truth[name])))
        camera = twin.scene.camera
        calibration = calibrate_camera(
            twin, pinhole(camera.width, camera.height, camera.fov_y), calibration_poses(camera.position)
        )
    true_X_WC = Pose.from_rigid_transform(X_WC_looking_at(np.array(camera.position), np.array(camera.target)))
    position = np.array([e[0] for e in errors]) * 1000
    angle = np.degrees(np.array([e[1] for e in errors]))
    print(
        json.dumps(
            {
                "locates": 2 * args.scenes,
                "succeeded": len(errors),
                "failed": failures,
                "position_error_mm": _stats(position),
                "angle_error_deg": _stats(angle),
                "locate_ms_p50": float(np.percentile(times, 50) * 1000),
                "calibration": {
                    "position_error_mm": calibration.X_WC.distance_to(true_X_WC) * 1000,
                    "angle_error_deg": math.degrees(calibration.X_WC.angle_to(true_X_WC)),
                    "residual_px": calibration.residual_px,
                    "residual_mm": calibration.residual_m * 1000,
                    "points": calibration.points,
                    "views": calibration.views,
                },
                "load_average": os.getloadavg()[0],
            },
            indent=1,
        )
    )  # fmt: skip


if __name__ == "__main__":
    main()
