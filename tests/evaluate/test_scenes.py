"""Seeded scene variants: the same for the same seed, different otherwise, never overlapping, loadable."""

from __future__ import annotations

import math

import pytest

from instructo.errors import ValidationError
from instructo.evaluate.scenes import off_table, overlapping, perturb, scene_variants
from instructo.robot.twin.scene import load_scene


def test_the_same_seed_gives_the_same_scenes_on_every_call():
    first = scene_variants(5, seed=3, jitter=0.02, turn=math.radians(10))
    again = scene_variants(5, seed=3, jitter=0.02, turn=math.radians(10))
    assert first == again
    assert perturb(3, seed=3, jitter=0.02, turn=math.radians(10)) == first[3]  # scene i alone, as a worker makes it


def test_other_seeds_and_indices_give_other_scenes():
    scenes = scene_variants(4, seed=3, jitter=0.02, turn=math.radians(10))
    assert len({s.bricks for s in scenes}) == 4
    assert scene_variants(1, seed=4, jitter=0.02, turn=math.radians(10))[0].bricks != scenes[0].bricks


@pytest.mark.parametrize("seed", range(8))
def test_moves_and_turns_stay_within_their_bounds_and_bricks_never_overlap(seed: int):
    base = load_scene()
    for variant in scene_variants(6, seed=seed, jitter=0.06, turn=math.radians(30)):
        assert overlapping(base, variant) == [] and off_table(base, variant) == []
        assert variant.max_distance <= 0.06 + 1e-12
        assert variant.max_turn <= math.radians(30) + 1e-12
        assert {b.name for b in variant.bricks} == set(base.brick_names)


def test_a_variant_is_a_scene_file_the_twin_loads(tmp_path):
    variant = perturb(0, seed=3, jitter=0.02, turn=math.radians(10))
    scene = load_scene(variant.write(tmp_path / "scene.yaml"))
    base = load_scene()
    for move in variant.bricks:
        brick, original = scene.brick(move.name), base.brick(move.name)
        x, y = original.position_xy
        assert brick.position_xy == pytest.approx((x + move.dx, y + move.dy))
        assert brick.yaw == pytest.approx(original.yaw + move.dyaw)
    assert "yaw_deg" in (tmp_path / "scene.yaml").read_text()


def test_a_jitter_too_large_for_the_table_is_refused():
    with pytest.raises(ValidationError, match="on the table and none overlapping"):
        perturb(0, seed=0, jitter=5.0, turn=0.0)
    with pytest.raises(ValidationError, match="scenes"):
        scene_variants(0, seed=0, jitter=0.01, turn=0.0)


def test_the_tray_cells_variants_move_the_pucks_only_and_keep_them_off_the_fixtures(tmp_path):
    from instructo.robot.twin.scene import load_scene, scene_file

    base = load_scene(scene_file("tray"))
    for index in range(8):
        variant = perturb(index, seed=3, jitter=0.03, turn=0.3, base=scene_file("tray"))
        assert sorted(b.name for b in variant.bricks) == sorted(o.name for o in base.bricks)  # no fixture moved
        written = load_scene(variant.write(tmp_path / f"v{index}.yaml"))  # the mesh file found from elsewhere
        assert {f.name: f.position_xy for f in written.fixtures} == {f.name: f.position_xy for f in base.fixtures}
        assert not overlapping(base, variant) and {o.shape for o in written.objects} == {"box", "cylinder", "mesh"}
