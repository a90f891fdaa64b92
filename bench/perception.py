"""Benchmark of camera perception on the Drake twin; prints one JSON object.

Each of ``--scenes`` seeded random scenes moves and turns the six bricks of the default scene and
adds two upright cylinders (a cyan puck, r 2 cm, 3 cm high, and a magenta post, r 2.5 cm, 6 cm high;
each object anywhere on a patch of the table in front of the robot, yaw uniform in [-180, 180)
degrees, at least 9 cm apart), builds a twin on it and locates every object from the workspace
camera's color and depth images (``perception="camera"``), against the simulator's ground truth.
The bricks' figures:

    position_error_mm   distance of the estimated brick centre from the true one, p50 / p95 / max
    yaw_error_deg       rotation from the true orientation to the estimate, modulo the brick's
                        symmetry (quarter turns about its axis): its yaw error, bricks being upright
    key_point_error_mm  distance of the estimated key point (top-face centre) from the true one
    locate_ms           wall time of a perception goal as a survey makes them: every object in turn,
                        the twin restored to the scene's start before each (its context changes,
                        the scene does not), so the frame rendered once for the scene is reused
                        (each figure gives min, p50, p95, max; on a busy machine the min is the
                        nearest to a quiet one)
    locate_cpu_ms       CPU time the process spent on it (all threads: less sensitive to a busy machine)
    locate_rendered_ms  a perception goal right after something moved (a brick the goal does not look
                        for, by 1 um): it renders color and depth first
    locate_after_frame_ms  the same after a camera frame of the moved scene was taken (the controller
                        takes one as each task ends): the color is reused, only the depth is rendered
    renders_per_locate  color and depth images rendered per locate, in locate_ms's loop
    estimate_ms         the estimator alone on an already rendered frame
    render_ms           rendering one 640 x 480 color + depth frame
    failures            locates that ended with a reason instead of a pose, by kind

and the cylinders' (``cylinders``): ``position_error_mm`` (of the centre), ``tilt_error_deg`` (the
fitted axis against the true one; their yaw is undefined), ``key_point_error_mm`` (the top disc's
centre), ``locate_ms``, ``estimate_ms`` and ``failures``.

``--camera-noise none,d415`` (the default) runs every scene once per camera model (``none``: the twin's
exact frames; ``d415``, ``d435``: degraded as such a camera would take them, ``robot/twin/camera_noise.py``,
each scene's frames seeded by its seed) and prints each run's figures under ``runs``, with
``locate_frames`` (how many frames a locate averaged) and ``located_fraction`` (of the bricks' locates).
Targets: on every model position p95 < 3 mm and yaw p95 < 2 deg; on a noisy one at least 98 % located.

``--picture PATH`` also writes the segmentation over a camera frame of the first model's first scene
(docs/images/segmentation.png).
Run with ``.venv/bin/python bench/perception.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import random
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from instructo.errors import PerceptionError
from instructo.geometry import Pose
from instructo.perception import ObjectModel, average_frames, locate
from instructo.perception.overlay import draw_segmentation
from instructo.robot.interface import PerceptionGoal
from instructo.robot.twin import DrakeTwin, TwinConfig, default_scene_path
from instructo.robot.twin.camera_noise import NOISE_MODELS

X_RANGE = (0.30, 0.66)  # m: where bricks may be placed (reachable, seen by the camera)
Y_RANGE = (-0.32, 0.32)
MIN_SPACING = 0.09  # m between object centres
CYLINDERS = (
    {"name": "puck", "shape": "cylinder", "radius": 0.02, "height": 0.03, "rgba": [0.10, 0.80, 0.85, 1.0]},
    {"name": "post", "shape": "cylinder", "radius": 0.025, "height": 0.06, "rgba": [0.90, 0.10, 0.70, 1.0]},
)


def random_scene(seed: int) -> dict[str, Any]:
    """The default scene with its bricks moved and turned and two cylinders added (a scene file's contents)."""
    rng = random.Random(seed)
    scene = yaml.safe_load(default_scene_path().read_text())
    scene["objects"] = [dict(c) for c in CYLINDERS]
    placed: list[tuple[float, float]] = []
    for brick in scene["bricks"] + scene["objects"]:
        while True:
            xy = (rng.uniform(*X_RANGE), rng.uniform(*Y_RANGE))
            if all(math.dist(xy, other) >= MIN_SPACING for other in placed):
                break
        placed.append(xy)
        brick["position_xy"] = [round(xy[0], 4), round(xy[1], 4)]
        brick["yaw_deg"] = round(rng.uniform(-180.0, 180.0), 2)
    scene["name"] = f"random-{seed}"
    scene.pop("targets", None)
    return scene


def tilt_error_deg(q_true: tuple[float, ...], q_est: tuple[float, ...]) -> float:
    z_true, z_est = (Rotation.from_quat(q).as_matrix()[:, 2] for q in (q_true, q_est))
    return math.degrees(math.acos(float(np.clip(z_true @ z_est, -1.0, 1.0))))


def rotation_error_deg(q_true: tuple[float, ...], q_est: tuple[float, ...], model: ObjectModel) -> float:
    R_true, R_est = Rotation.from_quat(q_true).as_matrix(), Rotation.from_quat(q_est).as_matrix()
    return min(math.degrees(Rotation.from_matrix(R_true.T @ R_est @ S).magnitude()) for S in model.symmetries())


def percentiles(values: list[float], digits: int = 2) -> dict[str, float | None]:
    if not values:
        return {"min": None, "p50": None, "p95": None, "max": None}
    a = np.asarray(values)
    return {
        "min": round(float(a.min()), digits),
        "p50": round(float(np.percentile(a, 50)), digits),
        "p95": round(float(np.percentile(a, 95)), digits),
        "max": round(float(a.max()), digits),
    }


def run(scenes: int, seed: int, noise: str, picture: Path | None) -> dict[str, Any]:
    """The figures of ``scenes`` random scenes with camera model ``noise`` (its frames seeded per scene)."""
    position, yaw, key, locate_ms, locate_cpu_ms, estimate_ms, render_ms = [], [], [], [], [], [], []
    rendered_ms: list[float] = []
    after_frame_ms: list[float] = []
    renders = {"color": 0, "depth": 0}
    failures: Counter[str] = Counter()
    examples: list[str] = []
    cylinder: dict[str, list[float]] = {"position": [], "tilt": [], "key": [], "locate_ms": [], "estimate_ms": []}
    cylinder_failures: Counter[str] = Counter()
    frames = 1
    with tempfile.TemporaryDirectory(prefix="instructo-perception-") as folder:
        for i in range(scenes):
            path = Path(folder) / f"scene-{i}.yaml"
            path.write_text(yaml.safe_dump(random_scene(seed + i)))
            config = TwinConfig(scene=path, perception="camera", camera_noise=noise, camera_seed=seed + i)
            with DrakeTwin(config) as twin:
                frames = twin.locate_frames
                truth = {state.name: state.pose for state in twin.observe().objects}
                models = {spec.name: ObjectModel.from_attributes(spec) for spec in twin.objects()}
                start = twin.snapshot()
                twin.rgbd_frame()  # a twin's first frame is slow (the renderer warms up), as in bench/twin.py
                counted = twin.camera_renders()
                for name, model in models.items():
                    twin.restore(start)  # the context changes, the scene does not: its frame is reused
                    t0, cpu0 = time.perf_counter(), time.process_time()
                    result = twin.perception.send_goal(PerceptionGoal(name)).result()
                    elapsed_ms = (time.perf_counter() - t0) * 1000
                    true_key = max((truth[name].transform_point(a) for a in model.affordances), key=lambda p: p[2])
                    if model.shape == "cylinder":
                        cylinder["locate_ms"].append(elapsed_ms)
                        if not result.succeeded or result.value is None:
                            cylinder_failures[result.reason.split(":")[0].split(" is ")[-1]] += 1
                            examples.append(f"scene {i} {name}: {result.reason}")
                            continue
                        seen, true = result.value, truth[name]
                        cylinder["position"].append(1000 * math.dist(seen.pose.translation, true.translation))
                        cylinder["tilt"].append(tilt_error_deg(true.orientation, seen.pose.orientation))
                        cylinder["key"].append(1000 * math.dist(result.value.key_point, true_key))
                        continue
                    locate_ms.append(elapsed_ms)
                    locate_cpu_ms.append((time.process_time() - cpu0) * 1000)
                    if not result.succeeded or result.value is None:
                        failures[result.reason.split(":")[0].split(" is ")[-1]] += 1
                        examples.append(f"scene {i} {name}: {result.reason}")
                        continue
                    seen, true = result.value, truth[name]
                    position.append(1000 * math.dist(seen.pose.translation, true.translation))
                    yaw.append(rotation_error_deg(true.orientation, seen.pose.orientation, model))
                    key.append(1000 * math.dist(seen.key_point, true_key))
                renders = {k: n + twin.camera_renders()[k] - counted[k] for k, n in renders.items()}
                names = list(models)
                for j, name in enumerate(names):  # the same goals, each after something else moved
                    other = names[(j + 1) % len(names)]
                    for after_frame, samples in ((False, rendered_ms), (True, after_frame_ms)):
                        twin.restore(start)
                        x, y, z = truth[other].translation
                        step = 1e-6 * (2 if after_frame else 1)
                        twin.resume({other: Pose((x + step, y, z), truth[other].orientation)})
                        if after_frame:
                            twin.camera_frame()
                        t0 = time.perf_counter()
                        twin.perception.send_goal(PerceptionGoal(name)).result()
                        samples.append((time.perf_counter() - t0) * 1000)
                twin.restore(start)
                x, y, z = truth[names[0]].translation
                twin.resume({names[0]: Pose((x + 3e-6, y, z), truth[names[0]].orientation)})  # a frame to render
                t0 = time.perf_counter()
                frame = twin.rgbd_frame()
                render_ms.append((time.perf_counter() - t0) * 1000)
                if frames > 1:  # the estimator sees what a locate sees: the average of the frames it takes
                    frame = average_frames([frame] + [twin.rgbd_frame() for _ in range(frames - 1)])
                for model in models.values():
                    t0 = time.perf_counter()
                    with contextlib.suppress(PerceptionError):
                        locate(frame, model)
                    (cylinder["estimate_ms"] if model.shape == "cylinder" else estimate_ms).append(
                        (time.perf_counter() - t0) * 1000
                    )
                if picture is not None and i == 0:
                    draw_segmentation(frame, list(models.values()), picture)
    return {
        "camera_noise": noise,
        "locate_frames": frames,
        "scenes": scenes,
        "locates": len(locate_ms),
        "located_fraction": round(len(position) / len(locate_ms), 4) if locate_ms else None,
        "position_error_mm": percentiles(position),
        "yaw_error_deg": percentiles(yaw),
        "key_point_error_mm": percentiles(key),
        "locate_ms": percentiles(locate_ms, 1),
        "locate_cpu_ms": percentiles(locate_cpu_ms, 1),
        "locate_rendered_ms": percentiles(rendered_ms, 1),
        "locate_after_frame_ms": percentiles(after_frame_ms, 1),
        "renders_per_locate": {k: round(n / max(1, len(locate_ms) + len(cylinder["locate_ms"])), 3) for k, n in renders.items()},  # noqa: E501
        "estimate_ms": percentiles(estimate_ms, 1),
        "render_ms": percentiles(render_ms, 1),
        "failures": dict(failures),
        "failure_examples": examples[:5],
        "cylinders": {
            "locates": len(cylinder["locate_ms"]),
            "position_error_mm": percentiles(cylinder["position"]),
            "tilt_error_deg": percentiles(cylinder["tilt"]),
            "key_point_error_mm": percentiles(cylinder["key"]),
            "locate_ms": percentiles(cylinder["locate_ms"], 1),
            "estimate_ms": percentiles(cylinder["estimate_ms"], 1),
            "failures": dict(cylinder_failures),
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--camera-noise",
        default="none,d415",
        metavar="MODELS",
        help=f"camera models to run, comma-separated, of {', '.join(NOISE_MODELS)} (default none,d415)",
    )
    parser.add_argument("--picture", type=Path, help="write the segmentation over a camera frame here (PNG)")
    args = parser.parse_args()
    models = [m.strip() for m in args.camera_noise.split(",") if m.strip()]
    unknown = [m for m in models if m not in NOISE_MODELS]
    if unknown or not models:
        parser.error(f"--camera-noise: unknown camera model(s) {unknown}; allowed: {', '.join(NOISE_MODELS)}")
    load_before = os.getloadavg()[0]
    runs = {noise: run(args.scenes, args.seed, noise, args.picture if noise == models[0] else None) for noise in models}
    figures = {
        "runs": runs,
        "targets": {
            "position_p95_mm": 3.0,
            "yaw_p95_deg": 2.0,
            "locate_p50_ms": 60.0,
            "located_fraction_noisy": 0.98,
        },
        "machine": {
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
            "load_before": round(load_before, 2),
            "load_after": round(os.getloadavg()[0], 2),
        },
    }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
