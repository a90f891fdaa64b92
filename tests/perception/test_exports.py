import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import instructo.perception as perception


def test_the_public_surface_is_exactly_the_intended_names():
    assert sorted(perception.__all__) == [
        "BoxFit",
        "CameraIntrinsics",
        "ColorWindow",
        "CylinderFit",
        "Estimate",
        "LocateParams",
        "NAMED_COLORS",
        "ObjectModel",
        "RgbdFrame",
        "StereoDepthNoise",
        "average_frames",
        "color_rgb",
        "fit_box",
        "fit_cylinder",
        "key_point",
        "locate",
    ]


def test_every_module_documents_itself_and_declares_its_exports():
    for module in pkgutil.iter_modules(perception.__path__):
        loaded = importlib.import_module(f"{perception.__name__}.{module.name}")
        assert loaded.__doc__, module.name
        for name in loaded.__all__:
            assert hasattr(loaded, name), (module.name, name)


def test_the_estimator_runs_without_drake():
    """The same code runs on a real camera's frames: locating an object imports neither Drake nor the twin."""
    script = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parents[2])!r})\n"
        "from tests.perception.synthetic import Box, brick, render, yaw_pose\n"
        "from instructo.perception import locate\n"
        "model = brick()\n"
        "estimate = locate(render([Box(model, yaw_pose(0.45, 0.0, 0.025, 20))]), model)\n"
        "assert abs(estimate.pose.translation[0] - 0.45) < 1e-3\n"
        "print(sorted(m for m in sys.modules if m.startswith(('pydrake', 'instructo.robot.twin'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
