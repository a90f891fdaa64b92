"""Natural language to instructions: accuracy, abstentions and latency on a labelled set.

    python bench/nl.py [--translator minilm|llm|local] [--verbose]

Prints one JSON object: the figures on bench/nl_cases.yaml at the top, those on
bench/nl_holdout.yaml (written later, run untuned) under "holdout", and the load times. Both
sets are written for this bench and kept apart from the translator's example bank (a test
checks); the scene is the paper's six bricks with two saved skills. "exact" counts a case
right when the calls equal the label (defaults filled in) or when both are no call;
"wrong_calls" counts cases where calls came out that differ from the label: those would
have run.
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

from instructo.api.commands import BUILT_IN_SKILLS
from instructo.kg.records import ObjectRecord, SkillKind, SkillRecord
from instructo.nl import EmbeddingTranslator, Translator, Vocabulary, canonical, load_encoder, make_translator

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
    return Vocabulary(objects=objects, skills=(*BUILT_IN_SKILLS, *custom))


def run(translator: Translator, cases: list[dict[str, Any]], verbose: bool) -> dict[str, Any]:
    base = scene()
    exact = abstained = wrong = wrong_unsafe = unsafe = 0
    latencies: list[float] = []
    for case in cases:
        vocabulary = Vocabulary(base.objects, base.skills, tuple(case.get("last", ())), case.get("held"))
        begin = time.perf_counter()
        result = translator.translate(case["text"], vocabulary)
        latencies.append(time.perf_counter() - begin)
        unsafe += bool(case.get("unsafe"))
        abstained += not result.calls
        if canonical(result.calls) == canonical(case["expect"]):
            exact += 1
            continue
        if result.calls:
            wrong += 1
            wrong_unsafe += bool(case.get("unsafe"))
        if verbose:
            shown = list(result.calls) or f"(none: {result.reason})"
            print(f"MISS {case['text']!r}\n  want {case['expect']}\n  got  {shown}", file=sys.stderr)
    ordered = sorted(latencies)
    return {
        "cases": len(cases),
        "unsafe_cases": unsafe,
        "exact_accuracy": round(exact / len(cases), 3),
        "abstention_share": round(abstained / len(cases), 3),
        "wrong_calls": wrong,
        "wrong_calls_on_unsafe": wrong_unsafe,
        "latency_ms_p50": round(1000 * statistics.median(ordered), 1),
        "latency_ms_p95": round(1000 * ordered[int(0.95 * (len(ordered) - 1))], 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--translator", default="minilm", help="minilm (default), llm or local")
    parser.add_argument("--verbose", action="store_true", help="print each miss to stderr")
    args = parser.parse_args()

    start = time.perf_counter()
    load: dict[str, float] = {}
    if args.translator == "minilm":  # cold: the encoder, then the bank encoded afresh (no cache)
        encoder = load_encoder()
        load["encoder_load_s"] = round(time.perf_counter() - start, 2)
        translator: Translator = EmbeddingTranslator(encoder, cache_dir=None)
    else:
        translator = make_translator(args.translator)
    load["model_load_s"] = round(time.perf_counter() - start, 2)

    report: dict[str, Any] = {"translator": translator.name}
    for name, label in (("nl_cases.yaml", None), ("nl_holdout.yaml", "holdout")):
        figures = run(translator, yaml.safe_load((HERE / name).read_text()), args.verbose)
        if label is None:
            report |= figures
        else:
            report[label] = figures
    print(json.dumps(report | load))


if __name__ == "__main__":
    main()
