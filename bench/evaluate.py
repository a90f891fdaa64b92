"""Evaluation benchmark: scenes per minute of ``instructo evaluate`` with 1 and 2 workers, on both
backends, and where a scene's wall time goes.

Teaches AlignBrick once on a twin (as the demo does) in a temporary data folder, then
evaluates it with ``{'yellow': 'orange', 'red': 'green'}`` on ``--scenes`` seeded scenes
(2 cm, 10 degrees) for each backend and worker count. Prints one JSON object: per run the
scenes per minute, wall seconds, success rate, the median seconds of each phase of a scene
(``setup``: the twin put back and the scene's graph copied and opened, then closed; ``survey``:
the controller's first look at every object; ``skill``; ``judge``) and of its robot time, the
real-time factor of the skill phase, the parts' one-off build per worker (``first_scene_extra``),
plus the load average before and after each run (the machine is shared; compare runs taken at
similar load). ``--fresh`` adds the same runs with a twin, graph server and controller per scene.

    python bench/evaluate.py [--scenes 10] [--backends processes,ray] [--workers 1,2] [--fresh]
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


def median(values: list[float]) -> float:
    ordered = sorted(values)
    return round(ordered[len(ordered) // 2], 3) if ordered else 0.0


def summary(result: dict[str, object], load: float) -> dict[str, object]:
    scenes = result["per_scene"]
    assert isinstance(scenes, list)
    phases = result["phases_median_s"]
    robot = median([s["robot_s"] for s in scenes if "robot_s" in s])
    skill = phases.get("skill", 0.0) if isinstance(phases, dict) else 0.0
    return {
        "scenes_per_minute": result["scenes_per_minute"],
        "wall_s": result["wall_s"],
        "scene_wall_s_median": median([s["wall_s"] for s in scenes]),
        "phases_median_s": phases,
        "robot_s_median": robot,
        "skill_real_time_factor": round(robot / skill, 2) if skill else None,
        "first_scene_extra_s": [s["phases"]["first_scene_extra"] for s in scenes if "first_scene_extra" in s["phases"]],
        "success_rate": result["success_rate"],
        "success_interval": result["success_interval"],
        "outcomes": [s["status"] for s in scenes],
        "load_average_before": round(load, 2),
        "load_average_after": round(os.getloadavg()[0], 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=10)
    parser.add_argument("--backends", default="processes,ray")
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--fresh", action="store_true", help="also run with a twin per scene (the old way)")
    args = parser.parse_args()
    report: dict[str, object] = {"scenes": args.scenes, "cpus": os.cpu_count()}
    with tempfile.TemporaryDirectory(prefix="instructo-bench-evaluate-") as folder:
        data_dir = Path(folder) / "taught"
        print("teaching AlignBrick ...", file=sys.stderr)
        teach(data_dir)
        modes = (True, False) if args.fresh else (True,)
        for reuse in modes:
            for backend in args.backends.split(","):
                for workers in (int(w) for w in args.workers.split(",")):
                    name = f"{backend}.{workers}" + ("" if reuse else ".fresh")
                    load = os.getloadavg()[0]
                    print(f"{name}, {args.scenes} scenes ...", file=sys.stderr)
                    result = evaluate(
                        "AlignBrick",
                        MAPPING,
                        scenes=args.scenes,
                        workers=workers,
                        seed=args.seed,
                        jitter=0.02,
                        turn=math.radians(10),
                        data_dir=data_dir,
                        out=Path(folder) / name,
                        backend=backend,
                        progress=None,
                        record=False,
                        reuse=reuse,
                    )
                    report[name] = summary(result, load)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
