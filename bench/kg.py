"""Knowledge-graph benchmark: latency of the controller's and the user's queries as the graph grows.

Prints one JSON object. For each scale (1k observations + 100 tasks, 10k + 1,000, 100k + 10k,
and with ``--scales 1k,10k,100k,1M`` 1M + 100k: a day of robot work) it times single task
inserts, polls for new tasks, the last 10 tasks and a task's full context, as p50/p95 in ms
(keys like ``100k.insert_ms.p50``); and batched observation writes in rows/s. The targets: insert
p50 < 1.5 ms, context and poll p95 < 5 ms at every scale. Runs on a fresh embedded server in a
temporary folder.

    python bench/kg.py [--fsync always|everysec] [--samples 200] [--scales 1k,10k,100k]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
import tempfile
import time
from collections.abc import Callable

from instructo.kg import (
    AgentRecord,
    GraphStore,
    ObjectRecord,
    ObservationRecord,
    SkillKind,
    SkillRecord,
    TaskRequest,
    open_store,
)

COLORS = ("red", "green", "blue", "yellow", "orange", "purple")
ENTITIES = ("panda", *COLORS)
SCALES = {"1k": (1_000, 100), "10k": (10_000, 1_000), "100k": (100_000, 10_000), "1M": (1_000_000, 100_000)}
BATCH_SNAPSHOTS = 10  # a batch: 10 readings of the robot and 6 bricks (70 rows), as the controller writes


def percentiles(samples_s: list[float]) -> dict[str, float]:
    ms = sorted(s * 1000 for s in samples_s)
    return {"p50": round(statistics.median(ms), 3), "p95": round(ms[int(0.95 * (len(ms) - 1))], 3)}


def timed(fn: Callable[[], object], n: int) -> list[float]:
    out = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def setup(store: GraphStore) -> None:
    store.add_agent(AgentRecord("panda", joint_names=tuple(f"panda_joint{i}" for i in range(1, 8))))
    for color in COLORS:
        store.add_object(
            ObjectRecord(color, color, (0.04, 0.04, 0.05), affordances=((0, 0, 0.025),), mesh=((0.02, 0.02, 0.025),))
        )
    store.add_skill(SkillRecord("pickup_brick", SkillKind.COMPOSITE, "pickup_brick(obj, offset=cm)"))


def task(i: int) -> TaskRequest:
    color = COLORS[i % len(COLORS)]
    return TaskRequest(
        "pickup_brick", f"pickup_brick({color!r}, offset=3)", "panda", {"offset": 0.03}, (("target", color),)
    )


class Grower:
    """Adds observations (in controller-sized batches) and tasks up to a target size."""

    def __init__(self, store: GraphStore) -> None:
        self.store, self.observations, self.tasks, self.robot_time = store, 0, 0, 0.0
        self.write_seconds = 0.0

    def grow_to(self, observations: int, tasks: int) -> None:
        while self.observations < observations:
            batch = []
            for _ in range(BATCH_SNAPSHOTS):
                self.robot_time += 0.1
                now = time.time()
                for entity in ENTITIES:
                    batch.append(ObservationRecord(entity, now, self.robot_time, (0.5, 0.1, 0.025), (0, 0, 0, 1)))
            start = time.perf_counter()
            self.observations += self.store.observations.write(batch)
            self.write_seconds += time.perf_counter() - start
        while self.tasks < tasks:
            self.store.insert_task(task(self.tasks))
            self.tasks += 1


def measure(store: GraphStore, grower: Grower, samples: int) -> dict[str, object]:
    ids = [t.element_id for t in store.poll_tasks(0, limit=1_000_000)]
    cursor = ids[-10]
    figures: dict[str, object] = {"observations": store.observations.count(), "tasks": store.count_tasks()}
    for name, fn in {
        "poll_ms": lambda: store.poll_tasks(cursor),
        "last10_ms": lambda: store.last_tasks(10),
        "context_ms": lambda: store.task_context(random.choice(ids)),
    }.items():
        for key, value in percentiles(timed(fn, samples)).items():
            figures[f"{name}.{key}"] = value
    inserts = timed(lambda: store.insert_task(task(0)), samples)
    grower.tasks += samples
    for key, value in percentiles(inserts).items():
        figures[f"insert_ms.{key}"] = value
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fsync", choices=("always", "everysec"), default="everysec")
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--scales", default="1k,10k,100k", help=f"comma-separated, of {', '.join(SCALES)}")
    args = parser.parse_args()
    scales = [scale.strip() for scale in args.scales.split(",")]
    unknown = [scale for scale in scales if scale not in SCALES]
    if unknown:
        parser.error(f"unknown scales {unknown}; known: {', '.join(SCALES)}")
    random.seed(7)
    with tempfile.TemporaryDirectory(prefix="instructo-bench-") as data_dir:
        store = open_store(data_dir=data_dir, fsync=args.fsync)
        try:
            setup(store)
            grower = Grower(store)
            report: dict[str, object] = {"fsync": args.fsync, "samples": args.samples}
            for label in scales:
                observations, tasks = SCALES[label]
                print(f"growing the graph to {observations} observations, {tasks} tasks ...", file=sys.stderr)
                started = time.perf_counter()
                grower.grow_to(observations, tasks)
                report[label] = measure(store, grower, args.samples)
                report[label]["grow_s"] = round(time.perf_counter() - started, 1)
                report[label]["load_average"] = round(os.getloadavg()[0], 2)
            report["observation_rows_per_s"] = round(grower.observations / grower.write_seconds)
        finally:
            store.close()
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
