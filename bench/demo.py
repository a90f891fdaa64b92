"""The AlignBrick demo as a benchmark; prints one JSON object.

wall_s              the experiment's wall time (start-up excluded; see startup_s)
robot_s             the robot (simulated) time it took
real_time_factor    robot_s / wall_s (target > 1: the demo runs faster than its simulated time)
per_instruction_s   wall time of each instruction
goals_met           every tall brick upright within 1 cm of its goal

python bench/demo.py
"""

from __future__ import annotations

import json
import math
import tempfile
import time

from instructo import Session
from instructo.demo import run_align_brick


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="instructo-bench-") as data_dir:
        started = time.perf_counter()
        with Session(data_dir=data_dir) as session:
            startup = time.perf_counter() - started
            run = run_align_brick(session, progress=lambda line: None)
    figures = {
        "startup_s": round(startup, 2),
        "wall_s": round(run.wall_time, 2),
        "robot_s": round(run.robot_time, 2),
        "real_time_factor": round(run.real_time_factor, 2),
        "per_instruction_s": {s.instruction: round(s.duration, 2) for s in run.steps},
        "goals_met": run.ok,
        "goal_error_cm": {b.name: round(b.error * 100, 3) for b in run.bricks},
        "tilt_deg": {b.name: round(math.degrees(b.tilt), 2) for b in run.bricks},
    }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
