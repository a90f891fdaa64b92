"""Task-controller benchmark on the real twin and graph; prints one JSON object.

first_tick_latency_ms   from a Tasked event written to the graph to the tree's first tick on it
                        (p50/p95 over small moves issued one at a time; target < 100 ms)
idle_cycle_ms           one control cycle with nothing to do (poll the graph, no tick)
tick_ms                 one tree tick while a base skill runs (observation + tree, no robot work)
pick_and_place_s        wall time of pickup_brick + move_by_object + drop_brick on the twin
pick_and_place_robot_s  the same in robot (simulated) time

python bench/controller.py [--samples 30]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time

from instructo import Session


def percentiles(ms: list[float]) -> dict[str, float]:
    ordered = sorted(ms)
    return {"p50": round(statistics.median(ordered), 2), "p95": round(ordered[int(0.95 * (len(ordered) - 1))], 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=30)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="instructo-bench-") as data_dir, Session(data_dir=data_dir) as session:
        controller, twin = session.local.controller, session.local.robot
        print("first-tick latency ...", file=sys.stderr)
        latencies = []
        for i in range(args.samples):
            result = session.move_hand(translation=[0, 0, 0.5 if i % 2 else -0.5])
            latencies.append(1000 * session.local.store.task(result.element_id).result["first_tick_latency_s"])
        print("idle cycles ...", file=sys.stderr)
        idle = []
        for _ in range(200):
            start = time.perf_counter()
            controller.cycle()
            idle.append(1000 * (time.perf_counter() - start))
        print("pick and place ...", file=sys.stderr)
        robot_start, wall_start = twin.time(), time.perf_counter()
        steps = [
            session.pickup_brick("red", offset=3),
            session.move_by_object("blue", translation=[0, 0, 8]),
            session.drop_brick(offset=3),
        ]
        wall, robot = time.perf_counter() - wall_start, twin.time() - robot_start
        assert all(s.ok for s in steps), steps
        ticks = [r.duration_ms for r in controller.tick_log]
        figures = {
            "first_tick_latency_ms": percentiles(latencies),
            "idle_cycle_ms": percentiles(idle),
            "tick_ms": percentiles(ticks),
            "ticks_measured": len(ticks),
            "control_rate_hz": round(1 / controller.period, 1),
            "pick_and_place_s": round(wall, 2),
            "pick_and_place_robot_s": round(robot, 2),
            "per_instruction_s": [round(s.duration or 0.0, 2) for s in steps],
        }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
