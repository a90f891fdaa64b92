"""Benchmark of the Drake twin; prints one JSON object.

    real_time_factor       robot seconds per wall second during a 5 s arm move, all bricks resting: the
                           median of three such moves (there, back, there again; one alone varied by 30%
                           from run to run on a quiet machine), each in real_time_factor_moves
    real_time_factor_cpu   robot seconds per CPU second of this process during those moves (steadier than
                           the wall clock on a shared machine: other processes' load hardly moves it)
    camera_frame_seconds   wall seconds per 640 x 480 color frame (after the first), and the first
    tracking_error_m       tool position error at the end of that move
    startup_seconds        DrakeTwin() with an empty model cache (converts the Panda) and cached
    import_seconds         importing instructo.robot.twin (pydrake included)
    peak_memory_mb         the process's peak resident memory
    rest_depth_m           how deep the resting bricks sit in the table (their bottom face below z = 0), worst
    stack_depth_m          how far a brick resting on another sinks into it (red on blue, green on yellow), worst
    stack_creep_m          how far a stacked brick slides on the one below in 1.5 s at rest, worst
    chatter                how many of 12 bricks dropped from 1-10 mm (6 on the table, 6 onto a stack,
                           two rounds) still move faster than 1 mm/s (1 mrad/s) after 1.5 s

``--time-step S`` runs it at another ``TwinConfig.time_step`` (for comparing settings).

Run with ``.venv/bin/python bench/twin.py`` (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import argparse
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


def _rest(twin: DrakeTwin, seconds: float) -> None:
    """Let robot time run ``seconds`` with no goal (on the twin's thread; the bench's own use)."""
    engine = twin._engine

    def run() -> None:
        for _ in range(round(seconds / twin.config.control_period)):
            engine.advance()

    twin._call(run)


def _physics(twin: DrakeTwin) -> dict[str, object]:
    """Rest depth, stacking and chatter: bricks put down by ``resume`` (no arm), then left alone."""
    specs = {b.name: b for b in twin.scene.bricks}
    bottom = {name: (lambda pose, name=name: pose.translation[2] - specs[name].size[2] / 2.0) for name in specs}
    rest = twin.observe()
    rest_depth = max(-bottom[o.name](o.pose) for o in rest.objects)
    stacks = (("red", "blue"), ("green", "yellow"))  # the README's first session: top on bottom
    drops = [0.001 + 0.009 * i / 11 for i in range(12)]  # m, 1-10 mm
    moving, stack_depth, stack_creep = 0, 0.0, 0.0
    for round_ in range(2):
        heights = drops[round_ * 6 : round_ * 6 + 6]
        poses: dict[str, Pose] = {}
        for (top, below), h in zip(stacks, heights[:2], strict=True):
            x, y, _ = specs[below].initial_pose.translation
            z = specs[below].size[2] + specs[top].size[2] / 2.0 + h
            poses[top] = Pose((x, y, z))
            poses[below] = specs[below].initial_pose
        others = [n for n in specs if n not in poses]
        for name, h in zip(others, heights[2:] * 2, strict=False):
            p = specs[name].initial_pose
            poses[name] = Pose((p.translation[0], p.translation[1], p.translation[2] + h), p.orientation)
        twin.resume(poses)
        _rest(twin, 1.5)
        settled = twin.observe()
        _rest(twin, 0.2)
        later = twin.observe()
        for o in settled.objects:
            speed = later.object(o.name).pose.distance_to(o.pose) / 0.2
            angle = later.object(o.name).pose.angle_to(o.pose) / 0.2
            moving += speed > 1e-3 or angle > 1e-3
        _rest(twin, 1.3)
        end = twin.observe()
        for top, below in stacks:
            t, b = settled.object(top).pose, settled.object(below).pose
            gap = t.translation[2] - b.translation[2] - (specs[below].size[2] + specs[top].size[2]) / 2.0
            stack_depth = max(stack_depth, -gap)
            slide = [end.object(top).pose.translation[i] - t.translation[i] for i in range(2)]
            stack_creep = max(stack_creep, (slide[0] ** 2 + slide[1] ** 2) ** 0.5)
    return {
        "rest_depth_m": float(f"{rest_depth:.3g}"),
        "stack_depth_m": float(f"{stack_depth:.3g}"),
        "stack_creep_m": float(f"{stack_creep:.3g}"),
        "chatter": f"{moving}/12",
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-step", type=float, default=TwinConfig.time_step)
    args = parser.parse_args()
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="instructo-bench-") as cache:
        config = TwinConfig(cache_dir=Path(cache), time_step=args.time_step)
        first = DrakeTwin(config)
        first_startup, converted = first.startup_seconds, first.model_converted
        first.close()
        twin = DrakeTwin(config)
    try:
        target = Pose((0.45, 0.25, 0.40))
        start = twin.observe()
        speed = start.tip.distance_to(target) / MOVE_SECONDS
        moves = []  # (wall, robot, cpu) of each move
        for goal in (target, start.tip, target):
            t0, wall0, cpu0 = twin.time(), time.perf_counter(), _cpu_seconds()
            result = twin.cartesian.send_goal(CartesianGoal(goal, speed=speed)).result()
            moves.append((time.perf_counter() - wall0, twin.time() - t0, _cpu_seconds() - cpu0))
            assert result is not None and result.succeeded, result
        wall, robot, cpu = sorted(moves, key=lambda m: m[1] / m[0])[1]  # the median move
        moved = max(twin.observe().object(s.name).pose.distance_to(s.pose) for s in start.objects)
        first_frame = time.perf_counter()
        twin.camera_frame()
        first_frame = time.perf_counter() - first_frame
        frames = 10
        frame_start = time.perf_counter()
        for _ in range(frames):
            twin.camera_frame()
        frame_seconds = (time.perf_counter() - frame_start) / frames
        physics = _physics(twin)
        config = twin.config
        figures = {
            "real_time_factor": round(robot / wall, 2),
            "real_time_factor_moves": [round(r / w, 2) for w, r, _ in moves],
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
            **physics,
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
