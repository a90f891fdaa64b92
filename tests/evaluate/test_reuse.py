"""Scenes without set-up cost: a worker's kept twin and graph server give the outcomes a fresh twin per
scene gives, with variation and faults, and the same again when the scenes run a second time."""

from __future__ import annotations

import dataclasses
import io
import math
from pathlib import Path

import pytest
from PIL import Image

from instructo.errors import RobotError
from instructo.evaluate import SceneJob, SceneWorker, Variation, parse_faults, perturb, scene_faults, scene_variation
from instructo.evaluate.relation import taught_relation
from instructo.kg import open_store
from instructo.robot.twin import TwinConfig
from tests.evaluate.test_evaluation import MAPPING, taught  # noqa: F401  (the taught graph, a fixture)

pytestmark = pytest.mark.slow
SEED = 5
VARIATION = Variation(friction=0.3, mass=0.2, camera_offset=0.003, camera_turn=math.radians(0.5))


def jobs(taught_dir: Path) -> list[SceneJob]:
    """Scene 0 with variation alone; scene 1 with variation and a vacuum that lets go (it fails)."""
    with open_store(data_dir=taught_dir) as store:
        skill, relation = store.skill("AlignBrick"), taught_relation(store, "AlignBrick")
    assert skill is not None
    made = []
    for index, faults in ((0, None), (1, parse_faults("vacuum=0.3"))):
        variant = perturb(index, seed=SEED, jitter=0.02, turn=math.radians(10))
        made.append(
            SceneJob(
                variant,
                skill,
                MAPPING,
                relation,
                faults=scene_faults(faults, seed=SEED, index=index),
                variation=scene_variation(VARIATION, seed=SEED, index=index),
            )
        )
    return made


def same(outcome: dict) -> dict:
    return {
        "status": outcome["status"],
        "category": outcome["category"],
        "variation": outcome.get("variation"),
        # which faults fired; how often the vacuum one fired before the task failed differed once between a
        # kept and a fresh twin (one fresh-clone run in two), so the count is not compared
        "injected": sorted({f["kind"] for f in outcome.get("injected", [])}),
        "fill": outcome.get("fill"),
    }


def test_a_kept_worker_gives_a_fresh_twins_outcomes_and_the_same_again(taught: Path):  # noqa: F811
    scene_jobs = jobs(taught)
    worker = SceneWorker()
    try:
        first = [worker.run(job) for job in scene_jobs]
        again = [worker.run(scene_jobs[0])]  # after a scene that dropped a brick: nothing carried over
    finally:
        worker.close()
    fresh = [worker.run(dataclasses.replace(job, reuse=False)) for job in scene_jobs]
    for outcome in (*first, *again, *fresh):
        assert outcome["status"] in ("succeeded", "failed"), outcome.get("traceback", outcome["reason"])
    assert [same(o) for o in first] == [same(o) for o in fresh]
    assert [same(o) for o in again] == [same(fresh[0])]
    assert [o["status"] for o in first] == ["succeeded", "failed"]
    assert first[1]["reason"].split(" (")[0] == fresh[1]["reason"].split(" (")[0]  # the same step, the same fault
    for kept in (first[0], again[0]):  # where the dropped brick ends is chaos; a placed brick is not
        assert kept["errors"]["position_cm"] == pytest.approx(fresh[0]["errors"]["position_cm"], abs=0.05)
    assert first[0]["variation"]["friction_scale"] != 1.0 and first[0]["variation"]["camera_error_mm"] > 0
    # where the time went: the parts built once, then a small set-up per scene
    assert "first_scene_extra" in first[0]["phases"] and "first_scene_extra" not in again[0]["phases"]
    assert {"setup", "survey", "skill", "judge"} <= set(again[0]["phases"])
    # the failed scene's animation: a GIF of several frames of the camera while it ran
    gif = Image.open(io.BytesIO(first[1]["animation_gif"]))
    assert gif.format == "GIF" and gif.n_frames >= 3


def test_a_twin_takes_only_a_scene_of_its_own_cell_and_its_run_time_knobs(twin, tmp_path: Path):
    with pytest.raises(RobotError, match="not time_step"):
        twin.begin_scene(TwinConfig(time_step=0.005, control_period=0.01))
    with pytest.raises(RobotError, match="with its movable objects moved"):
        twin.begin_scene(TwinConfig(scene="tray"))
