"""The shipped tray cell, for real: its demo teaches PlacePuck and puts every puck in its slot, and
the taught skill is evaluated on the cell's jittered variants on both backends, judged against places."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from instructo.api.session import Session
from instructo.demo import PLACE_PUCK, run_experiment, write_report
from instructo.evaluate import evaluate
from instructo.robot.twin.scene import load_scene, scene_file

pytestmark = pytest.mark.slow
MAPPING = {"puck_red": "puck_green", "tray.slot1": "tray.slot5"}


@pytest.fixture(scope="module")
def taught(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    """The tray demo run on a twin of the tray cell: a data folder whose graph holds PlacePuck."""
    data_dir = tmp_path_factory.mktemp("tray")
    with Session(data_dir=data_dir, scene="tray", world="fresh", echo=False) as session:
        run = run_experiment(session, PLACE_PUCK, progress=lambda _line: None)
    return data_dir, run


def test_the_tray_demo_puts_every_puck_within_5_mm_of_its_slot(taught, tmp_path: Path):
    _, run = taught
    assert [s.status for s in run.steps] == ["succeeded"] * len(PLACE_PUCK.script), [s.reason for s in run.steps]
    scene = load_scene(scene_file("tray"))
    assert {b.name for b in run.bricks} == set(scene.targets) == {"puck_red", "puck_blue", "puck_green", "puck_yellow"}
    for puck in run.bricks:
        assert puck.error <= 0.005, (puck.name, puck.error)
        assert puck.goal == scene.targets[puck.name]
    paths = write_report(run, tmp_path / "report")
    assert "PlacePuck" in paths["html"].read_text() and paths["contact_sheet"].exists()


@pytest.mark.parametrize("backend", ["processes", "ray"])
def test_place_puck_is_evaluated_on_the_tray_cells_variants_judged_against_the_slot(taught, tmp_path: Path, backend):
    data_dir, _ = taught
    result = evaluate(
        "PlacePuck", MAPPING, scenes=2, workers=2, seed=5, jitter=0.02, turn=math.radians(10),
        data_dir=data_dir, scene="tray", out=tmp_path, backend=backend, progress=None,
    )
    offset = result["relation"]["offsets"][0]
    assert offset["moved"] == "puck_red" and offset["reference"] == "tray.slot1"
    assert offset["offset_cm"][:2] == pytest.approx([0.0, 0.0], abs=0.5)  # on the slot, 1.5 cm up (its centre)
    assert result["succeeded"] == 2, result["per_scene"]
    assert result["without_learned_effect"] == []
    for scene in result["per_scene"]:
        assert scene["fill"] == MAPPING and scene["errors"]["position_cm"] < 0.5
        assert scene["learned_effect"] == "holds"  # at(puck_green, tray.slot5), as the teaching gave at(...)
        moved = {b["name"] for b in scene["perturbation"]["bricks"]}
        assert moved == {"puck_red", "puck_blue", "puck_green", "puck_yellow"}  # the fixtures stay
