"""Planner benchmark: planning time for towers of 2-6 bricks from all on the table, blocks-world style.

Prints one JSON object: for each tower size n, the planning time p50/p95 in ms (keys like ``6.p50_ms``) over
``--samples`` runs of ``instructo.plan.plan`` (the whole call: building the problem, starting Fast Downward,
translating and searching), and the plan's length (``6.length``; the fewest actions, 2(n-1), when
optimal). The target: p50 < 300 ms for 6 with the optimal planner.

    python bench/plan.py [--samples 10] [--satisficing]
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from instructo.plan import Fact, parse_goal, plan

BRICKS = ("red", "green", "blue", "yellow", "orange", "purple")


@dataclass(frozen=True)
class Action:
    name: str
    params: tuple[str, ...]
    pre: frozenset[Fact]
    add: frozenset[Fact]
    delete: frozenset[Fact]
    calls: Callable[[Mapping[str, str]], list[str]]


def action(name: str, params: str, pre: str, add: str, delete: str) -> Action:
    """An action from its facts written ``"on(x, y), clear(x)"`` over its params ``"x y"``."""
    names = tuple(params.split())

    def facts(text: str) -> frozenset[Fact]:
        return parse_goal(text, names) if text else frozenset()

    return Action(name, names, facts(pre), facts(add), facts(delete), lambda b: [f"{name}({b})"])


PICK, UNSTACK = "clear(x), on_table(x), hand_empty", "clear(x), on(x, y), hand_empty"
ACTIONS = (
    action("pick_from_table", "x", PICK, "holding(x)", PICK),
    action("unstack", "x y", UNSTACK, "holding(x), clear(y)", UNSTACK),
    action("stack", "x y", "holding(x), clear(y)", "on(x, y), clear(x), hand_empty", "holding(x), clear(y)"),
    action("put_on_table", "x", "holding(x)", "on_table(x), clear(x), hand_empty", "holding(x)"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10)
    parser.add_argument("--satisficing", action="store_true", help="fast-downward instead of fast-downward-opt")
    args = parser.parse_args()
    results: dict[str, object] = {"planner": "fast-downward" if args.satisficing else "fast-downward-opt"}
    for size in range(2, 7):
        bricks = BRICKS[:size]
        state = frozenset(
            [Fact("hand_empty"), *(Fact(p, (b,)) for b in bricks for p in ("on_table", "clear"))]
        )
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
