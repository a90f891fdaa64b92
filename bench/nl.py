"""Natural language to instructions: accuracy, abstentions and latency on a labelled set.

    python bench/nl.py [--translator minilm] [--cases bench/nl_cases.yaml] [--verbose]

Prints one JSON object. The cases (bench/nl_cases.yaml) are written for this bench and kept
apart from the translator's example bank; the scene is the paper's six bricks with two saved
skills. "exact" counts a case right when the calls equal the label (defaults filled in) or
when both are no call; "wrong_calls" counts cases where calls came out that differ from the
label: those would have run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from instructo.kg.records import ObjectRecord, SkillKind, SkillRecord
from instructo.nl import Vocabulary, canonical, make_translator
from instructo.skills.library import BUILT_IN

HERE = Path(__file__).parent
BRICKS = {"red": 0.05, "green": 0.05, "blue": 0.05, "yellow": 0.10, "orange": 0.10, "purple": 0.10}
SAVED = {"AlignBrick": ("yellow", "red"), "PileBrickOnBrick": ("red", "blue")}


def scene() -> Vocabulary:
    objects = tuple(ObjectRecord(name, name, (0.04, 0.04, height)) for name, height in BRICKS.items())
    custom = tuple(
        SkillRecord(
            name,
            SkillKind.CUSTOM,
            f"do_skill_from_library({name!r}, {{...}})",
            params={"role_colors": {r: r for r in roles}},
            roles=roles,
        )
        for name, roles in SAVED.items()
    )
    return Vocabulary(objects=objects, skills=(*BUILT_IN, *custom))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--translator", default="minilm", help="minilm (default), llm or local")
    parser.add_argument("--cases", type=Path, default=HERE / "nl_cases.yaml")
    parser.add_argument("--verbose", action="store_true", help="print each miss to stderr")
    args = parser.parse_args()
    cases: list[dict[str, Any]] = yaml.safe_load(args.cases.read_text())

    start = time.perf_counter()
    translator = make_translator(args.translator)
    load_s = time.perf_counter() - start
    base = scene()

    exact = abstained = wrong = wrong_unsafe = unsafe = 0
    latencies: list[float] = []
    for case in cases:
        vocabulary = Vocabulary(base.objects, base.skills, tuple(case.get("last", ())), case.get("held"))
        begin = time.perf_counter()
        result = translator.translate(case["text"], vocabulary)
        latencies.append(time.perf_counter() - begin)
        expected = canonical(case["expect"])
        got = canonical(result.calls)
        unsafe += bool(case.get("unsafe"))
        abstained += not result.calls
        if got == expected:
            exact += 1
            continue
        if result.calls:
            wrong += 1
            wrong_unsafe += bool(case.get("unsafe"))
        if args.verbose:
            shown = list(result.calls) or f"(none: {result.reason})"
            print(f"MISS {case['text']!r}\n  want {case['expect']}\n  got  {shown}", file=sys.stderr)

    ordered = sorted(latencies)
    report = {
        "translator": translator.name,
        "cases": len(cases),
        "unsafe_cases": unsafe,
        "exact_accuracy": round(exact / len(cases), 3),
        "abstention_share": round(abstained / len(cases), 3),
        "wrong_calls": wrong,
        "wrong_calls_on_unsafe": wrong_unsafe,
        "latency_ms_p50": round(1000 * statistics.median(ordered), 1),
        "latency_ms_p95": round(1000 * ordered[int(0.95 * (len(ordered) - 1))], 1),
        "model_load_s": round(load_s, 2),
    }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
