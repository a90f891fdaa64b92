"""A small real evaluation: AlignBrick taught on a twin, then 2 scenes on 2 workers, on processes and on Ray."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from instructo.api.session import Session
from instructo.cli import main
from instructo.errors import ValidationError
from instructo.evaluate import Variation, evaluate, wilson_interval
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
        variation=Variation(friction=0.3, mass=0.2, camera_offset=0.003, camera_turn=math.radians(0.5)),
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
    # honest statistics: the interval, success by each factor that varied, what is judged and what not
    assert written["success_interval"] == pytest.approx(list(wilson_interval(written["succeeded"], 2)), abs=1e-4)
    low, high = written["success_interval"]
    assert f"95% Wilson interval [{low:.3f}, {high:.3f}]" in html
    assert {"friction_scale", "mass_scale", "camera_error_mm", "camera_error_deg"} <= set(written["by_factor"])
    for factor in written["by_factor"]:
        assert f"factor-{factor}.png" in html and (tmp_path / "processes" / f"factor-{factor}.png").exists()
    assert "yaw about the vertical" in html and "What is judged, and what is not" in html
    assert all(0.7 <= s["variation"]["friction_scale"] <= 1.3 for s in written["per_scene"])

    on_ray = run(taught, tmp_path / "ray", "ray")
    assert on_ray["backend"] == "ray"
    same = ("index", "status", "category", "perturbation", "variation")  # seeded: the same run twice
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


def test_compare_runs_two_skills_on_the_same_scenes_and_pairs_them(
    taught: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    with open_store(data_dir=taught) as store:  # a second skill: the same three steps under another name
        skill = store.skill("AlignBrick")
        assert skill is not None
        if store.skill("AlignBrickCopy") is None:
            store.add_skill(dataclasses.replace(skill, name="AlignBrickCopy"))
    code = main([
        "evaluate", "--compare", "AlignBrick", "AlignBrickCopy", "--mapping", json.dumps(MAPPING), "--scenes", "1",
        "--workers", "1", "--seed", "3", "--data-dir", str(taught), "--out", str(tmp_path), "--friction", "20",
    ])  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    comparison = json.loads((tmp_path / "comparison.json").read_text())
    assert comparison["a"]["skill"] == "AlignBrick" and comparison["b"]["skill"] == "AlignBrickCopy"
    assert [s["a"] for s in comparison["per_scene"]] == [s["b"] for s in comparison["per_scene"]]  # the same scene
    paired = comparison["paired"]
    assert paired["only_a"] == paired["only_b"] == 0 and paired["difference"] == 0.0
    assert "Paired difference A - B: +0.00 over 1 scenes" in out and "McNemar exact p = 1.000" in out
    a = json.loads((tmp_path / "A" / "evaluation.json").read_text())
    b = json.loads((tmp_path / "B" / "evaluation.json").read_text())
    assert a["per_scene"][0]["variation"] == b["per_scene"][0]["variation"]
