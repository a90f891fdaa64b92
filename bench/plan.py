"""Planner benchmark: planning time for towers of 2-6 bricks from all on the table, blocks-world style.

Prints one JSON object: for each tower size n, the planning time p50/p95 in ms (keys like ``6.p50_ms``) over
``--samples`` runs of ``instructo.plan.plan`` (the whole call: building the problem, writing its PDDL,
Fast Downward's translation and search), and the plan's length (``6.length``; the fewest actions, 2(n-1),
when optimal). ``first_call_ms`` is the process's first plan, which also starts the translator's process
(plan/fast_downward.py). The target: p50 < 300 ms for 6 with the optimal planner.

    python bench/plan.py [--samples 10] [--satisficing]
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import time

from instructo.kg.records import ObjectRecord
from instructo.plan import Fact, plan
from instructo.skills.models import built_in_actions

BRICKS = ("red", "green", "blue", "yellow", "orange", "purple")


# The actions achieve() plans with: skills.models' blocks-world actions over the paper's bricks.
ACTIONS = built_in_actions([ObjectRecord(name, name, (0.04, 0.04, 0.05)) for name in BRICKS])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10)
    parser.add_argument("--satisficing", action="store_true", help="fast-downward instead of fast-downward-opt")
    args = parser.parse_args()
    results: dict[str, object] = {"planner": "fast-downward" if args.satisficing else "fast-downward-opt"}
    started = time.perf_counter()
    lone = frozenset([Fact("hand_empty"), *(Fact(p, (b,)) for b in BRICKS[:2] for p in ("on_table", "clear"))])
    plan(BRICKS[:2], lone, frozenset([Fact("on", BRICKS[:2])]), ACTIONS, optimal=not args.satisficing)
    results["first_call_ms"] = round((time.perf_counter() - started) * 1000, 1)
    for size in range(2, 7):
        bricks = BRICKS[:size]
        state = frozenset([Fact("hand_empty"), *(Fact(p, (b,)) for b in bricks for p in ("on_table", "clear"))])
        goal = frozenset(Fact("on", pair) for pair in itertools.pairwise(bricks))
        times, lengths = [], set()
        for _ in range(args.samples):
            started = time.perf_counter()
            found = plan(bricks, state, goal, ACTIONS, optimal=not args.satisficing)
            times.append((time.perf_counter() - started) * 1000)
            lengths.add(len(found))
        quantiles = statistics.quantiles(times, n=20, method="inclusive")
        results[f"{size}.p50_ms"] = round(statistics.median(times), 1)
        results[f"{size}.p95_ms"] = round(quantiles[18], 1)
        results[f"{size}.length"] = sorted(lengths)[0] if len(lengths) == 1 else sorted(lengths)
    results["target_6_p50_ms"] = 300
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
