"""instructo over ROS 2: the twin's node in another process; prints one JSON object.

goal_roundtrip_ms      a Locate goal sent with Ros2Robot to `instructo ros2-twin` and its result back,
                       back to back (p50, p95; target p50 < 10 ms); accepted_ms: until the node accepted it
inprocess_roundtrip_ms the same goal through the in-process interface (a DrakeTwin in this process)
cpu_per_goal_ms        CPU time per Locate goal of those round trips: in process; over ROS 2 in this
                       (client) process and in the node's (read from /proc): steadier than wall time
                       on a busy machine
stop_ms                stop() during a move until the goal's PREEMPTED result is here
demo                   the AlignBrick demo with Session(robot='ros2:NS'): wall and robot time,
                       real_time_factor (target > 2)

python bench/ros2.py [--goals N] [--no-demo]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from instructo.robot.interface import CartesianGoal, PerceptionGoal


def percentiles(samples: list[float]) -> dict[str, float]:
    ordered = sorted(samples)
    return {
        "p50": round(statistics.median(ordered) * 1000, 2),
        "p95": round(ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))] * 1000, 2),
        "n": len(ordered),
    }


def roundtrips(robot: Any, goals: int) -> tuple[list[float], list[float]]:
    """Back-to-back Locate goals: (send -> result, send -> accepted) in s. The caller waits for the
    result only (no polling for the acceptance: on 2 cores a polling loop takes CPU from the node);
    a ROS handle notes when its acceptance arrived (``accepted_at``), an in-process one is accepted at once."""
    total, accepted = [], []
    for _ in range(goals):
        started = time.monotonic()
        handle = robot.perception.send_goal(PerceptionGoal("red"))
        result = handle.result(10)
        total.append(time.monotonic() - started)
        accepted.append((getattr(handle, "accepted_at", None) or started) - started)
        assert result is not None and result.succeeded, result
    return total, accepted


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def stop_latency(robot: Any, repeats: int = 5) -> list[float]:
    samples = []
    for _ in range(repeats):
        x, y, z = robot.observe().tip.translation
        target = type(robot.observe().tip)((x, y, z + 0.1), robot.observe().tip.orientation)
        handle = robot.cartesian.send_goal(CartesianGoal(target, speed=0.05))
        while handle.feedback is None and not handle.done():
            time.sleep(0.001)
        started = time.perf_counter()
        robot.stop()
        handle.result(5)
        samples.append(time.perf_counter() - started)
        back = robot.cartesian.send_goal(CartesianGoal(type(target)((x, y, z), target.orientation))).result(30)
        assert back is not None and back.succeeded, back
    return samples


def start_node(namespace: str, env: dict[str, str]) -> subprocess.Popen[str]:
    instructo = Path(sys.executable).with_name("instructo")
    node = subprocess.Popen(
        [str(instructo), "ros2-twin", "--namespace", namespace],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    assert node.stdout is not None
    for line in node.stdout:
        if line.startswith("Serving the twin"):
            return node
    raise RuntimeError(f"ros2-twin exited with {node.wait()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--goals", type=int, default=200)
    parser.add_argument("--no-demo", action="store_true")
    args = parser.parse_args()
    from instructo.robot.ros2 import Ros2Robot
    from instructo.robot.ros2.env import clean_shared_memory
    from instructo.robot.twin import DrakeTwin

    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    namespace = f"/bench{os.getpid()}"
    figures: dict[str, Any] = {}
    with DrakeTwin() as twin:
        roundtrips(twin, 20)
        cpu = time.process_time()
        total, _ = roundtrips(twin, args.goals)
        cpu_per_goal = {"in_process": round((time.process_time() - cpu) / args.goals * 1000, 2)}
        figures["inprocess_roundtrip_ms"] = percentiles(total)
    node = start_node(namespace, dict(os.environ))
    try:
        started = time.perf_counter()
        with Ros2Robot(namespace) as robot:
            figures["connect_s"] = round(time.perf_counter() - started, 2)
            roundtrips(robot, 20)
            cpu, node_cpu = time.process_time(), process_cpu_s(node.pid)
            total, accepted = roundtrips(robot, args.goals)
            cpu_per_goal["ros2_client"] = round((time.process_time() - cpu) / args.goals * 1000, 2)
            cpu_per_goal["ros2_node"] = round((process_cpu_s(node.pid) - node_cpu) / args.goals * 1000, 2)
            figures["goal_roundtrip_ms"] = percentiles(total)
            share = figures["goal_roundtrip_ms"]["p50"] - figures["inprocess_roundtrip_ms"]["p50"]
            figures["ros2_share_ms"] = round(share, 2)  # ROS 2's own share of a round trip, p50
            figures["cpu_per_goal_ms"] = cpu_per_goal
            figures["accepted_ms"] = percentiles(accepted)
            figures["stop_ms"] = percentiles(stop_latency(robot))
            start = robot.snapshot()
            if not args.no_demo:
                robot.restore(start)
        if not args.no_demo:
            from instructo import Session
            from instructo.demo import run_align_brick

            with tempfile.TemporaryDirectory(prefix="instructo-bench-") as data_dir:
                with Session(data_dir=data_dir, robot=f"ros2:{namespace}", echo=False) as session:
                    run = run_align_brick(session, progress=lambda line: None)
                figures["demo"] = {
                    "wall_s": round(run.wall_time, 2),
                    "robot_s": round(run.robot_time, 2),
                    "real_time_factor": round(run.real_time_factor, 2),
                    "goals_met": run.ok,
                }
    finally:
        node.send_signal(2)
        node.wait(20)
        if node.stdout is not None:
            node.stdout.close()
        clean_shared_memory()
    figures["load_average"] = [round(v, 2) for v in os.getloadavg()]
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
