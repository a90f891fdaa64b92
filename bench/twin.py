"""Benchmark of the Drake twin; prints one JSON object.

    real_time_factor       robot seconds per wall second during a 5 s arm move, all bricks resting
    real_time_factor_cpu   robot seconds per CPU second of this process during that move (steadier than
                           the wall clock on a shared machine: other processes' load hardly moves it)
    camera_frame_seconds   wall seconds per 640 x 480 color frame (after the first), and the first
    tracking_error_m       tool position error at the end of that move
    startup_seconds        DrakeTwin() with an empty model cache (converts the Panda) and cached
    import_seconds         importing instructo.robot.twin (pydrake included)
    peak_memory_mb         the process's peak resident memory

Run with ``.venv/bin/python bench/twin.py`` (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import json
import os
import platform
import resource
import tempfile
import time
from pathlib import Path

started = time.perf_counter()
from instructo.geometry import Pose  # noqa: E402
from instructo.robot.interface import CartesianGoal  # noqa: E402
from instructo.robot.twin import DrakeTwin, TwinConfig  # noqa: E402

IMPORT_SECONDS = time.perf_counter() - started
MOVE_SECONDS = 5.0


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="instructo-bench-") as cache:
        config = TwinConfig(cache_dir=Path(cache))
        first = DrakeTwin(config)
        first_startup, converted = first.startup_seconds, first.model_converted
        first.close()
        twin = DrakeTwin(config)
    try:
        target = Pose((0.45, 0.25, 0.40))
        start = twin.observe()
        speed = start.tip.distance_to(target) / MOVE_SECONDS
        t0, wall0, cpu0 = twin.time(), time.perf_counter(), _cpu_seconds()
        result = twin.cartesian.send_goal(CartesianGoal(target, speed=speed)).result()
        wall, robot, cpu = time.perf_counter() - wall0, twin.time() - t0, _cpu_seconds() - cpu0
        assert result is not None and result.succeeded, result
        moved = max(twin.observe().object(s.name).pose.distance_to(s.pose) for s in start.objects)
        first_frame = time.perf_counter()
        twin.camera_frame()
        first_frame = time.perf_counter() - first_frame
        frames = 10
        frame_start = time.perf_counter()
        for _ in range(frames):
            twin.camera_frame()
        frame_seconds = (time.perf_counter() - frame_start) / frames
        config = twin.config
        figures = {
            "real_time_factor": round(robot / wall, 2),
            "real_time_factor_cpu": round(robot / cpu, 2),
            "move_robot_seconds": round(robot, 3),
            "move_wall_seconds": round(wall, 3),
            "tracking_error_m": float(f"{result.value.distance_to(target):.3g}"),
            "bricks_moved_m": float(f"{moved:.3g}"),
            "camera_frame_seconds": round(frame_seconds, 4),
            "first_camera_frame_seconds": round(first_frame, 3),
            "startup_seconds_empty_cache": round(first_startup, 2),
            "startup_seconds_cached": round(twin.startup_seconds, 2),
            "model_converted_on_first_start": converted,
            "import_seconds": round(IMPORT_SECONDS, 2),
            "peak_memory_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024),
            "time_step": config.time_step,
            "control_period": config.control_period,
            "contact": f"{config.contact_model}/{config.contact_approximation}",
            "cpus": os.cpu_count(),
            "load_average_before": round(load_before, 2),
            "python": platform.python_version(),
        }
    finally:
        twin.close()
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
