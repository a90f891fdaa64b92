"""``--faults SPEC``: the spec parsed and refused as units, each scene's seed, and one faulted scene run for real."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from instructo.cli import main
from instructo.errors import ValidationError
from instructo.evaluate import evaluate, parse_faults, scene_faults
from instructo.robot.twin import Faults
from tests.evaluate.test_evaluation import MAPPING, taught  # noqa: F401  (the taught graph, a fixture)


@pytest.mark.parametrize(
    ("spec", "faults"),
    [
        ("vacuum", Faults(vacuum_release_after=1.0)),
        ("vacuum=1.5", Faults(vacuum_release_after=1.5)),
        ("vacuum=0.5, grasp=2", Faults(vacuum_release_after=0.5, vacuum_release_on_grasp=2)),
        ("locate=0.2", Faults(locate_miss_rate=0.2)),
        ("abort=0.1,locate=0.2,vacuum", Faults(vacuum_release_after=1.0, locate_miss_rate=0.2, abort_rate=0.1)),
    ],
)
def test_a_spec_names_the_faults(spec: str, faults: Faults):
    assert parse_faults(spec) == faults


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("", "comma-separated items"),
        ("vacuum,,abort=0.1", "comma-separated items"),
        ("gravity=2", "unknown fault 'gravity'"),
        ("locate", "needs a value"),
        ("locate=often", "'often' is not a number"),
        ("locate=nan", "not a finite number"),
        ("locate=1.5", "probability in \\[0, 1\\]"),
        ("vacuum=-1", "vacuum_release_after"),
        ("grasp=2", "needs vacuum_release_after"),
        ("vacuum,grasp=1.5", "whole number"),
        ("abort=0.1,abort=0.2", "twice"),
    ],
)
def test_a_bad_spec_is_refused_with_what_is_allowed(spec: str, words: str):
    with pytest.raises(ValidationError, match=words) as refused:
        parse_faults(spec)
    for item in ("vacuum=VALUE", "grasp=VALUE", "locate=VALUE", "abort=VALUE"):
        assert item in str(refused.value)


def test_the_cli_refuses_a_bad_spec_plainly_before_any_twin_starts(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert main(["evaluate", "AlignBrick", "--data-dir", str(tmp_path), "--faults", "gravity"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("instructo: unknown fault 'gravity' in --faults 'gravity'; allowed: vacuum=VALUE")


def test_each_scene_has_its_own_seed_that_depends_on_the_scene_alone():
    faults = parse_faults("locate=0.2")
    seeds = {scene_faults(faults, seed=3, index=i).seed for i in range(5)}  # type: ignore[union-attr]
    assert len(seeds) == 5
    assert scene_faults(faults, seed=3, index=2) == scene_faults(faults, seed=3, index=2)
    assert scene_faults(faults, seed=3, index=2) != scene_faults(faults, seed=4, index=2)
    assert scene_faults(None, seed=3, index=2) is None


def test_faults_go_in_faults_not_in_twin_options(tmp_path: Path):
    with pytest.raises(ValidationError, match="not in twin_options"):
        evaluate("AlignBrick", {}, data_dir=tmp_path, out=tmp_path, twin_options={"faults": None}, progress=None)


@pytest.mark.slow
def test_a_scene_whose_vacuum_lets_go_fails_says_so_and_records_the_fault(taught: Path, tmp_path: Path):  # noqa: F811
    result = evaluate(
        "AlignBrick", MAPPING, scenes=1, workers=1, seed=3, data_dir=taught, out=tmp_path,
        faults=parse_faults("vacuum=0.3"), progress=None, record=False,
    )  # fmt: skip
    written = json.loads((tmp_path / "evaluation.json").read_text())
    assert written["faults"]["vacuum_release_after"] == 0.3
    scene = written["per_scene"][0]
    assert scene["faults"] == {**result["faults"], "seed": scene_faults(Faults(0.3), seed=3, index=0).seed}  # type: ignore[union-attr]
    assert scene["status"] == "failed" and "injected" in scene["reason"], scene["reason"]
    assert scene["injected"] and {f["kind"] for f in scene["injected"]} == {"vacuum"}
    html = (tmp_path / "report.html").read_text()  # the failed scene's animation, made with Pillow
    assert "frames/scene-000.gif" in html and (tmp_path / "frames" / "scene-000.gif").read_bytes()[:6] == b"GIF89a"
