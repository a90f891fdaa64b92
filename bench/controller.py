"""Task-controller benchmark on the real twin and graph; prints one JSON object.

first_tick_latency_ms   from a Tasked event written to the graph to the end of the tree's first tick
                        on it (p50/p95 over small moves issued one at a time; target p50 < 10 ms):
                        the controller wakes on the graph's announcement, polls, sets the task up
                        (its context, the undo snapshot, one reading of the robot) and ticks, the
                        tick checking the move's path (clearance_check_ms) before sending its goal
first_tick_start_ms     the same to the start of that tick: wake-up and set-up without the skill's work
idle_cycle_ms           one control cycle with nothing to do (poll the graph, no tick)
tick_ms                 one tree tick while a base skill runs (observation + tree, no robot work)
recording               what recording the tree's status changes costs (controller/recording.py): finding
                        the changes after each tick (p50/p95 ms, on the loop's thread, within tick_ms;
                        loop_per_tick_ms its mean), the batch writes to the graph (p50/p95 ms, one every
                        half second and one at each task's end, on the frame recorder's thread;
                        graph_per_tick_ms their sum over every tick), and events per tick and per task
pick_and_place_s        wall time of pickup_brick + move_by_object + drop_brick on the twin
pick_and_place_robot_s  the same in robot (simulated) time
clearance_check_ms      the path check before each Cartesian goal (sweep of tool and held brick
                        against the scene from the graph), p50/p95/max over every goal sent here
clear_travel            after the demo's teaching step (yellow beside red), the README example's
                        move_by_object('blue', [0, 0, 8]) must rise over yellow: its path length
                        against the direct path's, the extra robot time that costs, and the
                        move's robot time

python bench/controller.py [--samples 30]
"""

from __future__ import annotations

import argparse
import json
import os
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
        latencies, starts = [], []
        for i in range(args.samples):
            result = session.move_hand(translation=[0, 0, 0.5 if i % 2 else -0.5])
            recorded = session.local.store.task(result.element_id).result
            latencies.append(1000 * recorded["first_tick_latency_s"])
            starts.append(1000 * recorded["first_tick_start_s"])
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
        recording_ms = [r.recording_ms for r in controller.tick_log]
        writes_ms = list(controller.recording_writes_ms)
        events = [len(session.local.store.recordings.events(s.element_id)) for s in steps]
        print("clear travel ...", file=sys.stderr)
        for undo in range(3):
            assert session.undo().ok, undo
        for taught in (
            session.pickup_brick("yellow", offset=3),
            session.move_by_object("red", translation=[0, -10, 8]),
            session.drop_brick(offset=3),
            session.pickup_brick("red", offset=3),
        ):
            assert taught.ok, taught
        robot_start = twin.time()
        move = session.move_by_object("blue", translation=[0, 0, 8])
        move_robot = twin.time() - robot_start
        assert move.ok and not move.warnings, move
        drop = session.drop_brick(offset=3)
        assert drop.ok and not drop.warnings, drop
        cleared = move.steps[-1]["clearance"]
        checks = [
            step["clearance"]
            for task in session.local.store.last_tasks(1000, include_meta=False)
            for step in task.result.get("steps", ())
            if "clearance" in step
        ]
        check_ms = [c["check_ms"] for c in checks]
        figures = {
            "first_tick_latency_ms": percentiles(latencies),
            "first_tick_start_ms": percentiles(starts),
            "load_average": [round(v, 2) for v in os.getloadavg()],
            "idle_cycle_ms": percentiles(idle),
            "tick_ms": percentiles(ticks),
            "ticks_measured": len(ticks),
            "recording": {
                "find_changes_ms": percentiles(recording_ms),
                "write_batch_ms": percentiles(writes_ms),
                "batches_written": len(writes_ms),
                "loop_per_tick_ms": round(sum(recording_ms) / len(recording_ms), 3),
                "graph_per_tick_ms": round(sum(writes_ms) / len(recording_ms), 3),
                "share_of_tick": round(sum(recording_ms) / sum(ticks), 3),
                "events_per_tick": round(sum(events) / sum(1 for r in controller.tick_log if r.task_seq in
                                                          {s.seq for s in steps}), 2),
                "events_per_task": events,
                "nodes_in_tree": len(list(controller.tree.root.iterate())),
            },
            "control_rate_hz": round(1 / controller.period, 1),
            "pick_and_place_s": round(wall, 2),
            "pick_and_place_robot_s": round(robot, 2),
            "per_instruction_s": [round(s.duration or 0.0, 2) for s in steps],
            "clearance_check_ms": percentiles(check_ms) | {"max": round(max(check_ms), 2)},
            "clearance_checks": len(check_ms),
            "clearance_samples_per_check": percentiles([float(c["samples"]) for c in checks]),
            "clear_travel": {
                "avoided": cleared["avoided"],
                "travel_height_m": cleared["travel_z_m"],
                "path_m": cleared["length_m"],
                "direct_path_m": cleared["direct_length_m"],
                "extra_robot_s": round((cleared["length_m"] - cleared["direct_length_m"]) / 0.10, 2),
                "move_robot_s": round(move_robot, 2),
                "check_ms": cleared["check_ms"],
            },
        }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
