"""One evaluated scene: its own twin, its own data folder and graph, the skill run once, judged.

``run_scene(job)`` is what every backend runs (a worker process, a Ray task): it takes a
picklable ``SceneJob`` and returns a plain ``dict`` (JSON-ready, plus the final camera frame as
PNG bytes when the scene failed), so the same function serves a local pool and a cluster.

Each scene's twin is the twin's default (camera perception, 10 ms steps) unless ``twin_options``
(``TwinConfig`` fields, e.g. ``perception='simulator'``) say otherwise; ``skill_options`` go to
``do_skill_from_library`` (e.g. ``travel='direct'``; the default is the checked, clear travel).
``faults`` (``robot/twin/faults.py``, seeded for this scene by ``evaluate/faults.py``) make the
twin fail on purpose; the outcome records them and every fault the twin injected.
Bystander warnings a task result carries are kept in the outcome when present. The bystander check here does not rely
on them: it compares every other object's pose before and after the skill.
"""

from __future__ import annotations

import io
import math
import shutil
import tempfile
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from instructo.evaluate.relation import TaughtRelation
from instructo.evaluate.scenes import ScenePerturbation
from instructo.geometry import Pose, Vector3
from instructo.kg.records import SkillRecord
from instructo.robot.twin.faults import Faults

__all__ = ["BYSTANDER_LIMIT", "SceneJob", "run_scene"]

BYSTANDER_LIMIT = 0.005  # m: an object the skill does not act on may move this much at most


@dataclass(frozen=True)
class SceneJob:
    """Everything one scene needs, picklable: the scene, the skill and how to judge it."""

    perturbation: ScenePerturbation
    skill: SkillRecord  # as stored in the teaching graph (copied into the scene's own graph)
    mapping: Mapping[str, str]  # {old: new}, as do_skill_from_library takes it
    relation: TaughtRelation
    twin_options: Mapping[str, Any] = field(default_factory=dict)  # TwinConfig fields
    skill_options: Mapping[str, Any] = field(default_factory=dict)  # extra do_skill_from_library arguments
    work_dir: str | None = None  # parent of the scene's data folder (default: the system's temp dir)
    keep: bool = False  # keep the scene's data folder (graph, frames) after the run
    faults: Faults | None = None  # failures the scene's twin injects, seeded for this scene (None: none)


def run_scene(job: SceneJob) -> dict[str, Any]:
    """Run ``job``'s skill in its scene on a fresh twin and judge it; never raises."""
    started = time.perf_counter()
    index = job.perturbation.index
    folder = Path(tempfile.mkdtemp(prefix=f"instructo-scene{index:03d}-", dir=job.work_dir))
    outcome: dict[str, Any] = {
        "index": index,
        "perturbation": job.perturbation.as_dict(),
        "status": "error",
        "reason": "",
        "errors": {},
    }
    if job.faults is not None:
        outcome["faults"] = job.faults.as_dict()
    try:
        outcome |= _run(job, folder)
    except Exception as exc:  # one broken scene must not end the evaluation
        outcome["reason"] = f"error: {type(exc).__name__}: {exc}"
        outcome["traceback"] = traceback.format_exc(limit=8)
    finally:
        if not job.keep:
            shutil.rmtree(folder, ignore_errors=True)
        else:
            outcome["data_dir"] = str(folder)
    outcome["wall_s"] = round(time.perf_counter() - started, 3)
    return outcome


def _run(job: SceneJob, folder: Path) -> dict[str, Any]:
    from instructo.api.session import Session
    from instructo.robot.twin import DrakeTwin, TwinConfig

    scene_file = job.perturbation.write(folder / "scene.yaml")
    twin = DrakeTwin(TwinConfig(scene=scene_file, faults=job.faults, **dict(job.twin_options)))
    try:
        with Session(data_dir=folder / "data", robot=twin, echo=False) as session:
            store = session.local.store
            if store.skill(job.skill.name) is None:
                store.add_skill(job.skill)
            session.local.refresh()
            before = twin.observe()
            robot_started = twin.time()
            result = session.do_skill_from_library(job.skill.name, dict(job.mapping), **dict(job.skill_options))
            after = twin.observe()
            fill = dict(store.task(result.element_id).objects)  # role -> object it played
            places = {f"{o.name}.{place}": point for o in twin.scene.objects for place, point in o.places}
            verdict = _judge(job.relation, fill, poses_of(before), poses_of(after), result, places)
            verdict["robot_s"] = round(twin.time() - robot_started, 3)
            verdict["fill"] = fill
            verdict["learned_effect"] = _learned_effect(job.skill, fill, session)
            if job.faults is not None:
                verdict["injected"] = [
                    {"time": round(f.time, 3), "kind": f.kind, "detail": f.detail} for f in twin.injected_faults()
                ]
            if verdict["status"] != "succeeded":
                verdict["frame_png"] = _png(twin.camera_frame().image)
            return verdict
    finally:
        twin.close()


def _learned_effect(skill: SkillRecord, fill: Mapping[str, str], session: Any) -> str | None:
    """Whether the facts the skill's learned model gives, its roles filled by this scene's objects,
    hold at the end (``facts()``, as a user would ask): "holds", "missing: on(orange, green)", or None
    when the skill has no model."""
    if not skill.model:
        return None
    now = {row["fact"] for row in session.facts()}
    missing = sorted(_filled(str(fact), fill) for fact in skill.model.get("add", ()))
    missing = [fact for fact in missing if fact not in now]
    return "missing: " + ", ".join(missing) if missing else "holds"


def _filled(fact: str, fill: Mapping[str, str]) -> str:
    """``on(red, blue)`` with its arguments (role names) replaced by the objects that played them."""
    predicate, _, rest = fact.partition("(")
    if not rest:
        return fact
    args = [fill.get(a.strip(), a.strip()) for a in rest.rstrip(")").split(",")]
    return f"{predicate}({', '.join(args)})"


def poses_of(observation: Any) -> dict[str, Pose]:
    """Every object's pose X_WO in an observation."""
    return {state.name: state.pose for state in observation.objects}


def _judge(
    relation: TaughtRelation,
    fill: Mapping[str, str],
    before: Mapping[str, Pose],
    after: Mapping[str, Pose],
    result: Any,
    places: Mapping[str, Vector3] | None = None,
) -> dict[str, Any]:
    """The scene's status, reason and errors: every step succeeded, bystanders still, relation kept
    (to objects, or to places: ``places`` has each place's point in its object's frame)."""
    acted_on = set(fill.values())
    bystanders = {name: after[name].distance_to(before[name]) for name in before if name not in acted_on}
    worst = max(bystanders, key=lambda n: bystanders[n], default=None)
    checks = relation.check(fill, after, places)
    errors: dict[str, Any] = {
        "position_cm": round(max(c.position_error for c in checks) * 100, 4) if checks else None,
        "angle_deg": round(math.degrees(max(c.angle_error for c in checks)), 4) if checks else None,
        "yaw_change_deg": round(math.degrees(max((c.yaw_change for c in checks), key=abs)), 4) if checks else None,
        "bystander_mm": round(bystanders[worst] * 1000, 3) if worst is not None else 0.0,
        "bystander": worst,
    }
    warnings = list(getattr(result, "warnings", ()) or ())  # bystander warnings, when TaskResult has them
    status, category, reason = "succeeded", "ok", ""
    if not result.ok:
        status, category, reason = "failed", "task failed", f"task {result.status}: {result.reason}"
    elif worst is not None and bystanders[worst] > BYSTANDER_LIMIT:
        status, category = "failed", "bystander moved"
        reason = f"bystander {worst} moved {bystanders[worst] * 1000:.1f} mm (limit {BYSTANDER_LIMIT * 1000:.0f} mm)"
    else:
        for check in checks:
            if check.position_error > relation.position_tolerance:
                status, category = "failed", "relation missed: position"
                reason = (
                    f"{check.moved} is {check.position_error * 100:.2f} cm from where it belongs relative to "
                    f"{check.reference} (tolerance {relation.position_tolerance * 100:.1f} cm)"
                )
                break
            if check.angle_error > relation.angle_tolerance:
                status, category = "failed", "relation missed: angle"
                reason = (
                    f"{check.moved} is tilted {math.degrees(check.angle_error):.1f} deg from its taught relation "
                    f"to {check.reference} (tolerance {math.degrees(relation.angle_tolerance):.1f} deg)"
                )
                break
    return {
        "status": status,
        "category": category,
        "reason": reason,
        "errors": errors,
        "task": {"seq": result.seq, "status": str(result.status.value), "reason": result.reason},
        "warnings": [str(w) for w in warnings],
    }


def _png(image: Any) -> bytes:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG")
    return buffer.getvalue()
