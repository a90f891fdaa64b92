"""``evaluate``: a saved skill run in many seeded, randomized scenes, in parallel, judged and reported.

    evaluate("AlignBrick", {"yellow": "orange", "red": "green"}, scenes=6, workers=2, seed=3,
             jitter=0.02, turn=math.radians(10), data_dir=".instructo", out="evaluation-output",
             faults=parse_faults("vacuum=1.5"),  # optional: failures injected, seeded per scene
             variation=Variation(friction=0.3, mass=0.2, camera_offset=0.005, camera_turn=math.radians(1)))
    compare("AlignBrick", "AlignBrick2", {...}, scenes=20, ...)  # both on the same scenes, paired

Reads the skill and the relation it produced when taught from the graph (``data_dir`` or
``graph``), makes the scenes (``scenes.py``), runs each on its own twin (``runner.py``) on a
backend (``backends.py``), writes ``evaluation.json`` and ``report.html`` (``report.py``) and
records the summary on the skill in the graph (``skills()`` shows its last success rate).

The statistics say how sure they are: the success rate comes with its 95% Wilson score interval
(SciPy's ``binomtest``), so does the success rate within each band of every factor that varied
(``by_factor``), and ``compare`` pairs two skills scene by scene (the same scenes, variation and
faults) and gives the difference with McNemar's exact test on the scenes where they disagree.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from instructo.errors import ValidationError
from instructo.evaluate.backends import default_workers, run_scenes
from instructo.evaluate.faults import scene_faults
from instructo.evaluate.relation import taught_relation
from instructo.evaluate.report import write_report
from instructo.evaluate.runner import BYSTANDER_LIMIT, SceneJob
from instructo.evaluate.scenes import scene_variants
from instructo.evaluate.statistics import by_factor, paired_difference, wilson_interval
from instructo.evaluate.variation import Variation, scene_variation
from instructo.kg import open_store
from instructo.robot.twin.camera_noise import NOISE_MODELS
from instructo.robot.twin.faults import Faults
from instructo.robot.twin.scene import load_scene

__all__ = ["LineProgress", "compare", "evaluate"]


class LineProgress:
    """A one-line progress bar on stderr: ``[####------] 4/10 scenes, 3 ok, 1 failed, 52 s``."""

    def __init__(self, total: int, *, stream: Any = None, width: int = 24) -> None:
        self.total, self.width, self.done, self.ok = total, width, 0, 0
        self.stream = stream if stream is not None else sys.stderr
        self.started = time.perf_counter()
        self._show()

    def update(self, outcome: Mapping[str, Any]) -> None:
        self.done += 1
        self.ok += outcome.get("status") == "succeeded"
        self._show()
        if self.done == self.total:
            self.stream.write("\n")
            self.stream.flush()

    def _show(self) -> None:
        filled = round(self.width * self.done / self.total) if self.total else self.width
        elapsed = time.perf_counter() - self.started
        bar = "#" * filled + "-" * (self.width - filled)
        failed = self.done - self.ok
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} scenes, {self.ok} ok, {failed} failed, {elapsed:.0f} s")
        self.stream.flush()


def evaluate(
    skill: str,
    mapping: Mapping[str, str] | None = None,
    *,
    scenes: int = 10,
    workers: int | None = None,
    seed: int = 0,
    jitter: float = 0.02,
    turn: float = math.radians(10.0),
    data_dir: str | Path | None = None,
    graph: str | None = None,
    scene: str | Path | None = None,
    out: str | Path = "evaluation-output",
    backend: str = "processes",
    ray_address: str | None = None,
    twin_options: Mapping[str, Any] | None = None,
    skill_options: Mapping[str, Any] | None = None,
    faults: Faults | None = None,
    camera_noise: str = "none",
    variation: Variation | None = None,
    progress: Callable[[int], Any] | None = LineProgress,
    record: bool = True,
    reuse: bool = True,
) -> dict[str, Any]:
    """Evaluate ``skill`` (with ``mapping``, {old: new}) over ``scenes`` seeded scenes; returns the
    figures ``evaluation.json`` holds. ``jitter`` in m, ``turn`` in rad (each brick's largest move and turn).
    ``progress``: made with the number of scenes, then ``update``d with each outcome (None: quiet).
    ``faults``: failures every scene's twin injects (``parse_faults``), seeded per scene by its seed and
    index, so a run is reproducible; None: none. ``camera_noise``: the camera model degrading every scene's
    frames (``none``, ``d415``, ``d435``; ``robot/twin/camera_noise.py``), seeded per scene likewise.
    ``variation``: friction, mass and the camera's calibration error drawn per scene (``variation.py``),
    recorded in each scene's outcome. ``reuse``: each worker keeps its twin and graph server between
    scenes (False: built per scene)."""
    if faults is not None and not isinstance(faults, Faults):
        raise ValidationError(f"faults takes a Faults (see parse_faults) or None, not {type(faults).__name__}")
    if camera_noise not in NOISE_MODELS:
        raise ValidationError(f"unknown camera_noise {camera_noise!r}; known: {', '.join(NOISE_MODELS)}")
    if twin_options and "faults" in twin_options:
        raise ValidationError("give faults as evaluate(faults=...), not in twin_options (they are seeded per scene)")
    count = workers if workers is not None else default_workers()
    with open_store(graph, data_dir=data_dir) as store:
        record_skill = store.skill(skill)
        if record_skill is None:
            known = [s.name for s in store.library() if s.kind.value == "custom"]
            raise ValidationError(f"no skill {skill!r} in the graph at {store.location}; saved skills: {known}")
        relation = taught_relation(store, skill)
    mapping = dict(mapping or {})
    _check_mapping(record_skill.roles, record_skill.params.get("role_colors", {}), mapping, scene)
    variants = scene_variants(scenes, seed=seed, jitter=jitter, turn=turn, base=scene)
    jobs = [
        SceneJob(
            variant,
            record_skill,
            mapping,
            relation,
            twin_options=dict(twin_options or {}) | _camera(camera_noise, variant.seed, variant.index),
            skill_options=dict(skill_options or {}),
            faults=scene_faults(faults, seed=variant.seed, index=variant.index),
            variation=scene_variation(variation, seed=variant.seed, index=variant.index),
            reuse=reuse,
        )
        for variant in variants
    ]
    bar = progress(len(jobs)) if progress is not None else None
    started = time.perf_counter()
    outcomes = []
    for outcome in run_scenes(jobs, backend=backend, workers=count, ray_address=ray_address):
        outcomes.append(outcome)
        if bar is not None:
            bar.update(outcome)
    wall = time.perf_counter() - started
    outcomes.sort(key=lambda o: o["index"])
    frames = {o["index"]: o.pop("frame_png") for o in outcomes if "frame_png" in o}
    animations = {o["index"]: o.pop("animation_gif") for o in outcomes if "animation_gif" in o}
    succeeded = sum(o["status"] == "succeeded" for o in outcomes)
    low, high = wilson_interval(succeeded, len(outcomes))
    failures: dict[str, list[int]] = {}
    for o in outcomes:
        if o["status"] != "succeeded":
            failures.setdefault(o.get("category") or o["reason"].split(":")[0], []).append(o["index"])
    evaluation: dict[str, Any] = {
        "skill": skill,
        "mapping": mapping,
        "seed": seed,
        "scenes": len(outcomes),
        "succeeded": succeeded,
        "success_rate": round(succeeded / len(outcomes), 4),
        "success_interval": [round(low, 4), round(high, 4)],  # 95% Wilson score interval
        "confidence": 0.95,
        "jitter_cm": round(jitter * 100, 4),
        "jitter_deg": round(math.degrees(turn), 4),
        "relation": relation.as_dict(),
        "tolerances": {
            "position_cm": relation.position_tolerance * 100,
            "angle_deg": round(math.degrees(relation.angle_tolerance), 4),
            "bystander_mm": BYSTANDER_LIMIT * 1000,
        },
        "variation": variation.as_dict() if variation is not None else None,  # each scene's draw: per_scene
        "judged": judged(relation),
        "per_scene": outcomes,
        "by_factor": by_factor(outcomes),
        "phases_median_s": _median_phases(outcomes),
        "failures": failures,
        # scenes whose end lacks what the skill's learned model says it gives (None: no model)
        "without_learned_effect": [
            o["index"] for o in outcomes if str(o.get("learned_effect") or "").startswith("missing")
        ],
        "backend": backend,
        "workers": count,
        "wall_s": round(wall, 3),
        "scenes_per_minute": round(60.0 * len(outcomes) / wall, 3) if wall > 0 else 0.0,
        "twin_options": dict(twin_options or {}),
        "faults": faults.as_dict() if faults is not None else None,  # each scene's own seed: per_scene
        "camera_noise": camera_noise,
    }
    paths = write_report(evaluation, frames, out, animations)
    evaluation["report"] = str(paths["html"])
    if record:
        summary = {
            k: evaluation[k]
            for k in ("mapping", "seed", "scenes", "succeeded", "success_rate", "success_interval", "backend")
        }
        summary |= {"jitter_cm": evaluation["jitter_cm"], "jitter_deg": evaluation["jitter_deg"], "when": time.time()}
        with open_store(graph, data_dir=data_dir) as store:
            store.record_evaluation(skill, summary)
    return evaluation


_CAMERA_STREAM = 2  # the third word of a scene camera's seed (variation.py draws on 1)


def _camera(noise: str, seed: int, index: int) -> dict[str, Any]:
    """The twin options of scene ``index``'s camera model: its frames seeded by (seed, index)."""
    if noise == "none":
        return {}
    derived = int(np.random.SeedSequence([seed, index, _CAMERA_STREAM]).generate_state(1)[0])
    return {"camera_noise": noise, "camera_seed": derived}


def judged(relation: Any) -> dict[str, list[str]]:
    """What a scene's success is judged on, and what is reported but not judged, in words."""
    position = f"{relation.position_tolerance * 100:g} cm"
    angle = f"{math.degrees(relation.angle_tolerance):g} deg"
    return {
        "judged": [
            "every step of the skill succeeded (the task's status)",
            f"no bystander (an object the skill does not act on) moved more than {BYSTANDER_LIMIT * 1000:g} mm",
            f"each moved object ends within {position} of its taught offset from its reference",
            f"each moved object's up axis ends within {angle} of the taught one (tilt: the angle error)",
        ],
        "not_judged": [
            "yaw about the vertical: the skills keep the tip's yaw, so a brick turned in the scene stays "
            "turned relative to its reference; reported as yaw change, never a failure",
            "whether the learned model's facts hold at the end: reported (learned effect), not judged",
            "how long the scene took (robot or wall time)",
        ],
    }


def _median_phases(outcomes: list[dict[str, Any]]) -> dict[str, float]:
    """The median wall seconds of each phase over the scenes (the first scene of a worker builds its
    parts: ``first_scene_extra``, left out of the others)."""
    names = sorted({name for o in outcomes for name in o.get("phases", {}) if name != "first_scene_extra"})
    medians = {}
    for name in names:
        values = sorted(float(o["phases"][name]) for o in outcomes if name in o.get("phases", {}))
        medians[name] = round(values[len(values) // 2], 3) if values else 0.0
    return medians


def compare(
    skill_a: str,
    skill_b: str,
    mapping: Mapping[str, str] | None = None,
    *,
    out: str | Path = "evaluation-output",
    progress: Callable[[int], Any] | None = LineProgress,
    **options: Any,
) -> dict[str, Any]:
    """Evaluate ``skill_a`` and ``skill_b`` on the same scenes (same seed, variation and faults:
    ``options`` as ``evaluate`` takes them), each into ``out/A`` and ``out/B``, and pair them scene by
    scene: ``out/comparison.json`` holds both rates and the paired difference (``paired_difference``)."""
    folder = Path(out)
    a = evaluate(skill_a, mapping, out=folder / "A", progress=progress, **options)
    b = evaluate(skill_b, mapping, out=folder / "B", progress=progress, **options)
    ok_a = [o["status"] == "succeeded" for o in a["per_scene"]]
    ok_b = [o["status"] == "succeeded" for o in b["per_scene"]]
    comparison: dict[str, Any] = {
        "a": {k: a[k] for k in ("skill", "succeeded", "scenes", "success_rate", "success_interval", "report")},
        "b": {k: b[k] for k in ("skill", "succeeded", "scenes", "success_rate", "success_interval", "report")},
        "mapping": dict(mapping or {}),
        "seed": a["seed"],
        "paired": paired_difference(ok_a, ok_b),
        "per_scene": [
            {"index": oa["index"], "a": oa["status"], "b": ob["status"]}
            for oa, ob in zip(a["per_scene"], b["per_scene"], strict=True)
        ],
    }
    (folder / "comparison.json").write_text(json.dumps(comparison, indent=2))
    comparison["path"] = str(folder / "comparison.json")
    return comparison


def _check_mapping(
    roles: tuple[str, ...], colors: Mapping[str, str], mapping: Mapping[str, str], scene: str | Path | None
) -> None:
    """Refuse a mapping that names no role or an object the scene lacks, before any twin starts."""
    cell = load_scene(scene)
    names = set(cell.brick_names) | {f"{o.name}.{place}" for o in cell.objects for place, _ in o.places}
    keys = set(roles) | set(colors.values())
    for old, new in mapping.items():
        if not isinstance(old, str) or not isinstance(new, str):
            raise ValidationError(f"the mapping takes object names, {{old: new}}; got {old!r}: {new!r}")
        if old not in keys:
            raise ValidationError(f"{old!r} plays no role in the skill; its roles: {', '.join(roles)}")
        if new not in names:
            raise ValidationError(f"unknown object {new!r}; the scene has {', '.join(sorted(names))}")
