"""A small real evaluation: AlignBrick taught on a twin, then 2 scenes on 2 workers, on processes and on Ray."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from instructo.api.session import Session
from instructo.errors import ValidationError
from instructo.evaluate import evaluate
from instructo.kg import open_store

pytestmark = pytest.mark.slow
MAPPING = {"yellow": "orange", "red": "green"}


@pytest.fixture(scope="module")
def taught(tmp_path_factory: pytest.TempPathFactory, session_twin) -> Path:
    """A data folder whose graph holds AlignBrick, taught on the test run's twin as the demo teaches it."""
    twin, start = session_twin
    twin.stop()
    twin.restore(start)
    data_dir = tmp_path_factory.mktemp("taught")
    with Session(data_dir=data_dir, robot=twin, echo=False) as session:
        for result in (
            session.pickup_brick("yellow", offset=3),
            session.move_by_object("red", translation=[0, -10, 8]),
            session.drop_brick(offset=3),
        ):
            assert result.ok, result.reason
        session.save_last_n_tasks("AlignBrick", 3)
    twin.restore(start)
    return data_dir


def run(taught: Path, out: Path, backend: str) -> dict:
    return evaluate(
        "AlignBrick", MAPPING, scenes=2, workers=2, seed=3, jitter=0.02, turn=math.radians(10),
        data_dir=taught, out=out, backend=backend, progress=None,
    )


def test_processes_and_ray_give_the_same_outcomes_and_the_report_is_written(taught: Path, tmp_path: Path):
    on_processes = run(taught, tmp_path / "processes", "processes")
    assert on_processes["relation"]["offsets"][0]["moved"] == "yellow"
    assert on_processes["relation"]["offsets"][0]["offset_cm"][1] == pytest.approx(-10.0, abs=0.5)
    written = json.loads((tmp_path / "processes" / "evaluation.json").read_text())
    for key in ("skill", "mapping", "seed", "scenes", "succeeded", "success_rate", "per_scene", "failures",
                "backend", "workers", "wall_s", "scenes_per_minute"):
        assert key in written, key
    assert [s["index"] for s in written["per_scene"]] == [0, 1]
    assert all(s["status"] in ("succeeded", "failed") for s in written["per_scene"]), written["per_scene"]
    html = (tmp_path / "processes" / "report.html").read_text()
    assert "success.png" in html and (tmp_path / "processes" / "errors.png").exists()

    on_ray = run(taught, tmp_path / "ray", "ray")
    assert on_ray["backend"] == "ray"
    same = ("index", "status", "category", "perturbation")
    assert [{k: s.get(k) for k in same} for s in on_ray["per_scene"]] == [
        {k: s.get(k) for k in same} for s in on_processes["per_scene"]
    ]
    for ray_scene, process_scene in zip(on_ray["per_scene"], on_processes["per_scene"], strict=True):
        assert ray_scene["errors"]["position_cm"] == pytest.approx(process_scene["errors"]["position_cm"], abs=0.2)

    with open_store(data_dir=taught) as store:  # recorded on the skill: skills() shows it
        skill = store.skill("AlignBrick")
    assert skill is not None and skill.evaluation is not None
    assert skill.evaluation["success_rate"] == on_ray["success_rate"]
    assert skill.evaluation["backend"] == "ray"


def test_a_mapping_naming_no_role_is_refused_before_any_twin_starts(taught: Path, tmp_path: Path):
    with pytest.raises(ValidationError, match="plays no role"):
        evaluate("AlignBrick", {"blue": "orange"}, scenes=1, data_dir=taught, out=tmp_path, progress=None)
    with pytest.raises(ValidationError, match="no skill"):
        evaluate("Nope", {}, scenes=1, data_dir=taught, out=tmp_path, progress=None)
