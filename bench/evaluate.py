"""Evaluation benchmark: scenes per minute of ``instructo evaluate`` with 1 and 2 workers, on both backends.

Teaches AlignBrick once on a twin (as the demo does) in a temporary data folder, then
evaluates it with ``{'yellow': 'orange', 'red': 'green'}`` on ``--scenes`` seeded scenes
(2 cm, 10 degrees) for each backend and worker count. Prints one JSON object: per run the
scenes per minute, wall seconds and success rate, plus the load average before each run
(the machine is shared; compare runs taken at similar load).

    python bench/evaluate.py [--scenes 4] [--backends processes,ray] [--workers 1,2]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

from instructo.api.session import Session
from instructo.evaluate import evaluate

MAPPING = {"yellow": "orange", "red": "green"}


def teach(data_dir: Path) -> None:
    with Session(data_dir=data_dir, echo=False) as session:
        for result in (
            session.pickup_brick("yellow", offset=3),
            session.move_by_object("red", translation=[0, -10, 8]),
            session.drop_brick(offset=3),
        ):
            if not result.ok:
                raise SystemExit(f"teaching failed: {result.reason}")
        session.save_last_n_tasks("AlignBrick", 3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=4)
    parser.add_argument("--backends", default="processes,ray")
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args()
    report: dict[str, object] = {"scenes": args.scenes, "cpus": os.cpu_count()}
    with tempfile.TemporaryDirectory(prefix="instructo-bench-evaluate-") as folder:
        data_dir = Path(folder) / "taught"
        print("teaching AlignBrick ...", file=sys.stderr)
        teach(data_dir)
        for backend in args.backends.split(","):
            for workers in (int(w) for w in args.workers.split(",")):
                load = os.getloadavg()[0]
                print(f"{backend}, {workers} worker(s), {args.scenes} scenes ...", file=sys.stderr)
                result = evaluate(
                    "AlignBrick",
                    MAPPING,
                    scenes=args.scenes,
                    workers=workers,
                    seed=args.seed,
                    jitter=0.02,
                    turn=math.radians(10),
                    data_dir=data_dir,
                    out=Path(folder) / f"{backend}-{workers}",
                    backend=backend,
                    progress=None,
                    record=False,
                )
                scene_wall = sorted(s["wall_s"] for s in result["per_scene"])
                report[f"{backend}.{workers}"] = {
                    "scenes_per_minute": result["scenes_per_minute"],
                    "wall_s": result["wall_s"],
                    "scene_wall_s_median": scene_wall[len(scene_wall) // 2],
                    "success_rate": result["success_rate"],
                    "outcomes": [s["status"] for s in result["per_scene"]],
                    "load_average_before": round(load, 2),
                }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
