"""Friction, mass and the camera's calibration error: drawn per scene, seeded, independent, refused plainly."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from instructo.cli import main
from instructo.errors import ValidationError
from instructo.evaluate import Variation, parse_camera_pose_error, parse_percent, scene_variation


def test_a_scene_draws_within_the_bounds_and_the_same_each_time():
    variation = Variation(friction=0.3, mass=0.2, camera_offset=0.005, camera_turn=math.radians(1))
    draws = [scene_variation(variation, seed=3, index=i) for i in range(40)]
    assert all(d is not None for d in draws)
    assert all(0.7 <= d.friction_scale <= 1.3 and 0.8 <= d.mass_scale <= 1.2 for d in draws)  # type: ignore[union-attr]
    assert all(d.camera_error_m <= 0.005 + 1e-12 and d.camera_error_rad <= math.radians(1) + 1e-12 for d in draws)  # type: ignore[union-attr]
    assert len({d.friction_scale for d in draws}) == 40  # type: ignore[union-attr]
    assert scene_variation(variation, seed=3, index=7) == draws[7]
    assert scene_variation(variation, seed=4, index=7) != draws[7]
    assert scene_variation(None, seed=3, index=7) is None and scene_variation(Variation(), seed=3, index=7) is None


def test_asking_for_one_factor_leaves_the_others_draws_as_they_were():
    both = scene_variation(Variation(friction=0.3, mass=0.2), seed=3, index=5)
    mass_only = scene_variation(Variation(mass=0.2), seed=3, index=5)
    assert both is not None and mass_only is not None
    assert mass_only.mass_scale == both.mass_scale and mass_only.friction_scale == 1.0


def test_the_calibration_error_is_a_pose_of_the_drawn_size():
    draw = scene_variation(Variation(camera_offset=0.004, camera_turn=math.radians(2)), seed=1, index=0)
    assert draw is not None
    pose = draw.camera_pose_error()
    assert pose is not None
    assert math.hypot(*pose.translation) == pytest.approx(draw.camera_error_m)
    assert 2 * math.acos(min(1.0, abs(pose.orientation[3]))) == pytest.approx(draw.camera_error_rad)
    fields = draw.twin_fields()
    assert fields["camera_pose_error"] == pose and fields["mass_scale"] == 1.0


def test_the_flags_parse_and_refuse_with_what_they_take():
    assert parse_percent("30", "--friction") == pytest.approx(0.3)
    assert parse_camera_pose_error("5,1") == pytest.approx((0.005, math.radians(1)))
    for bad in ("-5", "100", "lots", "nan"):
        with pytest.raises(ValidationError, match=r"--friction takes a percentage in \[0, 100\)"):
            parse_percent(bad, "--friction")
    for bad in ("5", "5,1,2", "a,b", "-1,1", "5,200"):
        with pytest.raises(ValidationError, match="--camera-pose-error takes MM"):
            parse_camera_pose_error(bad)
    with pytest.raises(ValidationError, match=r"fraction in \[0, 1\)"):
        Variation(mass=1.5)


def test_the_cli_refuses_a_bad_variation_before_any_twin_starts(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert main(["evaluate", "AlignBrick", "--data-dir", str(tmp_path), "--mass", "120"]) == 2
    assert "--mass takes a percentage in [0, 100)" in capsys.readouterr().err
    assert main(["evaluate", "--data-dir", str(tmp_path)]) == 2
    assert "--compare A B" in capsys.readouterr().err
