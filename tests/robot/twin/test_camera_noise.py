"""The twin's camera model (robot/twin/camera_noise.py): seeded, with the statistics it claims; and how
a scene names it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from instructo.errors import ValidationError
from instructo.perception import CameraIntrinsics, RgbdFrame, average_frames
from instructo.robot.twin import TwinConfig, default_scene_path
from instructo.robot.twin.camera_noise import CAMERA_NOISE, NOISE_MODELS, NoisyCamera
from instructo.robot.twin.scene import SceneError, load_scene

K = CameraIntrinsics.from_fov_y(640, 480, math.radians(45.0))  # the twin's camera: f = 579 px
D415 = CAMERA_NOISE["d415"]


def wall(z: float = 1.5, box: tuple[int, int, int, int] | None = None, box_z: float = 1.2) -> RgbdFrame:
    """An exact frame of a flat grey wall at depth ``z`` (m), optionally a red box (left, top, right, bottom
    in pixels) standing in front of it at ``box_z``."""
    depth = np.full((K.height, K.width), z, dtype=np.float32)
    color = np.full((K.height, K.width, 3), 120, dtype=np.uint8)
    if box is not None:
        left, top, right, bottom = box
        depth[top:bottom, left:right] = box_z
        color[top:bottom, left:right] = (200, 30, 30)
    return RgbdFrame(color, depth, K, np.eye(4))


def test_the_same_seed_gives_the_same_frames_and_another_seed_others():
    exact = wall(box=(300, 200, 380, 300))
    first, again, other = NoisyCamera(D415, seed=7), NoisyCamera(D415, seed=7), NoisyCamera(D415, seed=8)
    a = [first.degrade(exact) for _ in range(2)]
    b = [again.degrade(exact) for _ in range(2)]
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.depth, y.depth) and np.array_equal(x.color, y.color)
    assert not np.array_equal(a[0].depth, a[1].depth)  # each frame its own draw
    assert not np.array_equal(a[0].depth, other.degrade(exact).depth)


def test_depth_noise_at_1_5_m_is_the_rms_formula_in_1_mm_units():
    frame = NoisyCamera(D415, seed=1).degrade(wall(1.5))
    formula = 1.5**2 * D415.subpixel / (K.fx * D415.baseline)  # Intel's z^2 subpixel / (f b)
    assert 0.005 < formula < 0.006  # about 5.6 mm
    valid = frame.depth > 0
    seen = frame.depth[valid]
    assert np.std(seen) == pytest.approx(formula, rel=0.05)
    assert abs(float(np.mean(seen)) - 1.5) < 0.0005  # unbiased
    assert np.allclose(seen * 1000, np.rint(seen * 1000), atol=1e-3)  # whole millimetres
    assert frame.depth_std is not None
    assert float(np.median(frame.depth_std[valid])) == pytest.approx(formula, rel=0.02)
    # the random holes of the model, and the invalid band at the left edge (no match in the right imager)
    band = math.ceil(K.fx * D415.baseline / 1.5)
    assert not valid[:, : band - 1].any()
    assert 1.0 - valid[:, band + 1 :].mean() == pytest.approx(D415.random_holes, abs=0.002)


def test_holes_and_flying_pixels_lie_along_depth_edges():
    exact = wall(1.5, box=(300, 200, 380, 300), box_z=1.2)
    frame = NoisyCamera(D415, seed=2).degrade(exact)
    valid = frame.depth > 0
    # the stereo shadow: left of the box, as wide as the disparity difference (f b (1/1.2 - 1/1.5) = 5.3 px)
    shadow = math.floor(K.fx * D415.baseline * (1 / 1.2 - 1 / 1.5))
    assert not valid[200:300, 300 - shadow + 1 : 300].any()
    assert valid[200:300, 300 - shadow - 8 : 300 - shadow - 2].mean() > 0.98
    # along the box's other edges a third of the pixels drop, and about a third read between the surfaces
    right_edge, inside = valid[205:295, 379:381], valid[220:280, 320:360]
    assert 0.2 < 1.0 - right_edge.mean() < 0.5
    assert 1.0 - inside.mean() < 0.02
    between = frame.depth[205:295, 379:381]
    assert np.mean((between > 1.22) & (between < 1.48)) > 0.15  # flying pixels
    assert frame.color[250, 340, 0] != 200 or frame.color[250, 341, 0] != 200  # colour gain and noise


def test_averaging_frames_divides_the_noise_by_the_square_root_of_their_number():
    camera = NoisyCamera(D415, seed=3)
    exact = wall(1.5)
    single = camera.degrade(exact)
    averaged = average_frames([camera.degrade(exact) for _ in range(9)])
    inner = (slice(20, 460), slice(60, 620))
    ratio = np.std(averaged.depth[inner][averaged.depth[inner] > 0]) / np.std(
        single.depth[inner][single.depth[inner] > 0]
    )
    assert ratio == pytest.approx(1 / 3, rel=0.15)
    assert averaged.depth_std is not None and single.depth_std is not None
    assert float(np.median(averaged.depth_std[inner])) == pytest.approx(
        float(np.median(single.depth_std[inner])) / 3, rel=0.1
    )


def test_a_scene_names_its_camera_model_and_a_wrong_name_lists_the_allowed(tmp_path: Path):
    scene = yaml.safe_load(default_scene_path().read_text())
    assert load_scene().camera.noise == "none"  # the demo's default: exact frames
    scene["camera"]["noise"] = "d415"
    scene["camera"]["seed"] = 4
    path = tmp_path / "noisy.yaml"
    path.write_text(yaml.safe_dump(scene))
    loaded = load_scene(path)
    assert (loaded.camera.noise, loaded.camera.seed) == ("d415", 4)
    scene["camera"]["noise"] = "kinect"
    path.write_text(yaml.safe_dump(scene))
    with pytest.raises(
        SceneError, match="camera, field noise: unknown camera model 'kinect'; allowed: none, d415, d435"
    ):
        load_scene(path)
    assert NOISE_MODELS == ("none", "d415", "d435")
    with pytest.raises(ValidationError, match="unknown camera_noise 'd455'; known: none, d415, d435"):
        TwinConfig(camera_noise="d455")
    with pytest.raises(ValidationError, match="locate_frames"):
        TwinConfig(locate_frames=0)
