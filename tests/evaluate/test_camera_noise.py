"""``instructo evaluate --camera-noise MODEL``: each scene's frames degraded by a camera model, seeded per scene."""

from __future__ import annotations

from pathlib import Path

import pytest

from instructo.cli import main
from instructo.errors import ValidationError
from instructo.evaluate import evaluate
from instructo.evaluate.evaluation import _camera


def test_an_unknown_camera_model_is_refused_with_the_allowed_before_any_twin_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    assert main(["evaluate", "AlignBrick", "--data-dir", str(tmp_path), "--camera-noise", "kinect"]) == 2
    assert "unknown camera_noise 'kinect'; known: none, d415, d435" in capsys.readouterr().err
    with pytest.raises(ValidationError, match="known: none, d415, d435"):
        evaluate("AlignBrick", {}, data_dir=tmp_path, out=tmp_path, camera_noise="D415", progress=None)


def test_each_scene_seeds_its_camera_by_the_scene_alone():
    assert _camera("none", 3, 0) == {}  # exact frames: the twin's default, no options
    seeds = {_camera("d415", 3, i)["camera_seed"] for i in range(5)}
    assert len(seeds) == 5
    assert _camera("d415", 3, 2) == _camera("d415", 3, 2)
    assert _camera("d415", 3, 2) != _camera("d415", 4, 2)
    assert _camera("d435", 3, 2)["camera_noise"] == "d435"
