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

Scenes without set-up cost (``SceneJob.reuse``, the default): a worker (``SceneWorker``, one per
process or Ray actor) keeps its graph server, its twin and, per skill, a template graph between
scenes::

    first scene:  graph server ─► twin built ─► template graph (scene registered, skill added)
    every scene:  twin.begin_scene(config)     the clock at 0, arm home, bricks where the scene puts
                                               them, friction/mass/camera error/faults of this scene
                  template ─GRAPH.COPY─► scene graph   a fresh graph key per scene, one server
                  Session on it (controller started: its survey locates every object)
                  skill ─► judged ─► session closed, scene graph deleted

so a scene costs its robot time over the twin's speed plus a small constant; the outcome says
where its wall time went (``phases``: setup, survey, skill, judge). ``reuse=False`` builds a
twin, a graph server and a controller for the scene alone (as before; the test that the two give
the same outcomes uses it). A failed scene's camera frames are replayed from the observations
recorded while it ran (the camera view is a function of the poses) into a short GIF (Pillow).
"""

from __future__ import annotations

import atexit
import contextlib
import io
import math
import os
import shutil
import tempfile
import threading
import time
import traceback
import uuid
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from instructo.evaluate.relation import TaughtRelation
from instructo.evaluate.scenes import ScenePerturbation
from instructo.evaluate.variation import SceneVariation
from instructo.geometry import Pose, Vector3
from instructo.kg.records import SkillRecord
from instructo.robot.twin.faults import Faults

if TYPE_CHECKING:
    from instructo.api.session import Session
    from instructo.kg import EmbeddedServer
    from instructo.robot.interface import Observation
    from instructo.robot.twin import DrakeTwin, TwinConfig

__all__ = ["BYSTANDER_LIMIT", "SceneJob", "SceneWorker", "run_scene"]

BYSTANDER_LIMIT = 0.005  # m: an object the skill does not act on may move this much at most
ANIMATION_FRAMES = 12  # a failed scene's animation: at most this many frames, evenly over its robot time
ANIMATION_WIDTH = 320  # px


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
    variation: SceneVariation | None = None  # friction, mass, camera calibration (None: nominal)
    reuse: bool = True  # run on the worker's kept twin and graph server (False: build them for this scene)

    def twin_config(self, scene_file: Path) -> TwinConfig:
        """The twin this scene runs on, as a fresh ``DrakeTwin`` would be built for it."""
        from instructo.robot.twin import TwinConfig

        varied = self.variation.twin_fields() if self.variation is not None else {}
        return TwinConfig(scene=scene_file, faults=self.faults, **dict(self.twin_options), **varied)


def run_scene(job: SceneJob) -> dict[str, Any]:
    """Run ``job``'s skill in its scene and judge it; never raises. With ``job.reuse`` on this
    process's ``SceneWorker`` (made at the first scene, closed at exit), else on parts of its own."""
    if not job.reuse:
        return _outcome(job, lambda folder, phases: _run_fresh(job, folder, phases))
    return _process_worker().run(job)


_worker: SceneWorker | None = None
_worker_lock = threading.Lock()


def _process_worker() -> SceneWorker:
    global _worker
    with _worker_lock:
        if _worker is None:
            _worker = SceneWorker()
            atexit.register(_worker.close)
        return _worker


class SceneWorker:
    """What one worker keeps between scenes: a graph server, a twin, a template graph per skill.

    One scene at a time (``run``); ``close`` stops the twin and the server. The twin is rebuilt
    only when a scene needs one built otherwise (another cell, another ``twin_options``)."""

    def __init__(self, work_dir: str | None = None) -> None:
        self.folder = Path(tempfile.mkdtemp(prefix="instructo-worker-", dir=work_dir))
        self._server: EmbeddedServer | None = None
        self._twin: DrakeTwin | None = None
        self._twin_key: tuple[Any, ...] | None = None
        self._templates: dict[tuple[Any, ...], str] = {}  # (skill, twin key) -> template graph's name
        self._lock = threading.Lock()

    def run(self, job: SceneJob) -> dict[str, Any]:
        """``job``'s outcome (see ``run_scene``); on this worker's parts unless ``job.reuse`` is False."""
        if not job.reuse:
            return _outcome(job, lambda folder, phases: _run_fresh(job, folder, phases))
        with self._lock:
            return _outcome(job, lambda folder, phases: self._run(job, folder, phases))

    def close(self) -> None:
        with self._lock:
            if self._twin is not None:
                with contextlib.suppress(Exception):
                    self._twin.close()
                self._twin = None
            if self._server is not None:
                self._server.stop()
                self._server = None
            shutil.rmtree(self.folder, ignore_errors=True)

    def _url(self, graph: str) -> str:
        assert self._server is not None
        return f"falkordb+unix://{self._server.socket_path}?graph={graph}"

    def _run(self, job: SceneJob, folder: Path, phases: dict[str, float]) -> dict[str, Any]:
        from instructo.api.session import Session
        from instructo.kg import EmbeddedServer, open_store
        from instructo.robot.twin import DrakeTwin

        started = time.perf_counter()
        config = job.twin_config(job.perturbation.write(folder / "scene.yaml"))
        if self._server is None:
            self._server = EmbeddedServer(self.folder / "graph")
            self._server.start()
        key = _build_key(config, job.perturbation.base)
        if self._twin is None or self._twin_key != key:
            if self._twin is not None:
                self._twin.close()
            self._twin, self._twin_key = None, None
            self._twin = DrakeTwin(config)
            self._twin_key = key
        twin = self._twin
        template_key = (repr(job.skill), key)
        template = self._templates.get(template_key)
        if template is None:  # once per skill: the scene registered, the library and the skill written
            template = f"template-{len(self._templates)}"
            with Session(
                data_dir=self.folder / template, graph=self._url(template), robot=twin, echo=False, world="fresh"
            ) as session:
                if session.local.store.skill(job.skill.name) is None:
                    session.local.store.add_skill(job.skill)
            self._templates[template_key] = template
            phases["first_scene_extra"] = round(time.perf_counter() - started, 3)  # built, once per worker
            started = time.perf_counter()
        twin.begin_scene(config)
        graph = f"scene-{job.perturbation.index}-{uuid.uuid4().hex[:8]}"
        with open_store(self._url(template)) as store:
            store.copy_to(graph)
        try:
            session = Session(data_dir=folder / "data", graph=self._url(graph), robot=twin, echo=False, world="fresh")
            try:
                survey = _survey_s(session)
                phases["setup"] += time.perf_counter() - started - survey
                phases["survey"] += survey
                return _play(job, session, twin, phases)
            finally:
                closing = time.perf_counter()
                session.close()
                phases["setup"] += time.perf_counter() - closing
        finally:
            closing = time.perf_counter()
            if not job.keep:
                with contextlib.suppress(Exception), open_store(self._url(graph)) as store:
                    store.delete()
            phases["setup"] += time.perf_counter() - closing


def _build_key(config: TwinConfig, base: Path) -> tuple[Any, ...]:
    """What a kept twin must share with a scene's config to serve it: the cell and the build-time fields."""
    from instructo.robot.twin.config import RUN_TIME_FIELDS

    return (str(base), *(repr(getattr(config, f.name)) for f in fields(config) if f.name not in RUN_TIME_FIELDS))


def _survey_s(session: Session) -> float:
    controller = session.local.controller
    return float(getattr(controller, "survey_s", 0.0)) if controller is not None else 0.0


def _outcome(job: SceneJob, run: Any) -> dict[str, Any]:
    """The plain outcome of ``run(folder, phases)`` in a scene folder of its own (removed after unless
    ``job.keep``); an exception becomes an "error" outcome with its traceback."""
    started = time.perf_counter()
    index = job.perturbation.index
    folder = Path(tempfile.mkdtemp(prefix=f"instructo-scene{index:03d}-", dir=job.work_dir))
    phases = {"setup": 0.0, "survey": 0.0, "skill": 0.0, "judge": 0.0}
    outcome: dict[str, Any] = {
        "index": index,
        "perturbation": job.perturbation.as_dict(),
        "status": "error",
        "reason": "",
        "errors": {},
        "worker": os.getpid(),
    }
    if job.faults is not None:
        outcome["faults"] = job.faults.as_dict()
    if job.variation is not None:
        outcome["variation"] = job.variation.as_dict()
    try:
        outcome |= run(folder, phases)
    except Exception as exc:  # one broken scene must not end the evaluation
        outcome["reason"] = f"error: {type(exc).__name__}: {exc}"
        outcome["traceback"] = traceback.format_exc(limit=8)
    finally:
        if not job.keep:
            shutil.rmtree(folder, ignore_errors=True)
        else:
            outcome["data_dir"] = str(folder)
    outcome["wall_s"] = round(time.perf_counter() - started, 3)
    outcome["phases"] = {k: round(v, 3) for k, v in phases.items()}
    return outcome


def _run_fresh(job: SceneJob, folder: Path, phases: dict[str, float]) -> dict[str, Any]:
    """The scene on a twin, graph server and controller of its own, closed after it."""
    from instructo.api.session import Session
    from instructo.robot.twin import DrakeTwin

    started = time.perf_counter()
    twin = DrakeTwin(job.twin_config(job.perturbation.write(folder / "scene.yaml")))
    try:
        with Session(data_dir=folder / "data", robot=twin, echo=False) as session:
            store = session.local.store
            if store.skill(job.skill.name) is None:
                store.add_skill(job.skill)
            session.local.refresh()
            survey = _survey_s(session)
            phases["setup"] += time.perf_counter() - started - survey
            phases["survey"] += survey
            return _play(job, session, twin, phases)
    finally:
        closing = time.perf_counter()
        twin.close()
        phases["setup"] += time.perf_counter() - closing


def _play(job: SceneJob, session: Session, twin: DrakeTwin, phases: dict[str, float]) -> dict[str, Any]:
    """Run the skill once in the session's scene and judge it (the failed scene's frames replayed)."""
    store = session.local.store
    session.local.refresh()
    started = time.perf_counter()
    recorded: list[Observation] = []
    unsubscribe = twin.subscribe(recorded.append)
    before = twin.observe()
    robot_started = twin.time()
    try:
        result = session.do_skill_from_library(job.skill.name, dict(job.mapping), **dict(job.skill_options))
    finally:
        unsubscribe()
    after = twin.observe()
    judging = time.perf_counter()
    phases["skill"] += judging - started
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
        verdict["animation_gif"] = _animation(twin, [before, *recorded, after])
    phases["judge"] += time.perf_counter() - judging
    return verdict


def _animation(twin: DrakeTwin, observations: list[Observation]) -> bytes:
    """A short GIF of what the camera saw while the scene ran: the recorded world put back at up to
    ``ANIMATION_FRAMES`` instants, evenly over its robot time, and rendered (the scene is over)."""
    from PIL import Image

    chosen = _evenly(observations, ANIMATION_FRAMES)
    images = []
    for observation in chosen:
        twin.resume(
            {state.name: state.pose for state in observation.objects},
            observation.joint_positions,
            observation.held_object,
        )
        image = Image.fromarray(twin.camera_frame().image)
        images.append(image.resize((ANIMATION_WIDTH, round(image.height * ANIMATION_WIDTH / image.width))))
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], duration=400, loop=0)
    return buffer.getvalue()


def _evenly(observations: list[Observation], count: int) -> list[Observation]:
    """At most ``count`` observations, the first and the last among them, evenly spaced in robot time."""
    ordered = sorted(observations, key=lambda o: o.time)
    if len(ordered) <= count:
        return ordered
    start, end = ordered[0].time, ordered[-1].time
    chosen: list[Observation] = []
    cursor = 0
    for k in range(count):
        at = start + (end - start) * k / (count - 1)
        while cursor < len(ordered) - 1 and ordered[cursor].time < at:
            cursor += 1
        if not chosen or chosen[-1] is not ordered[cursor]:
            chosen.append(ordered[cursor])
    return chosen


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
