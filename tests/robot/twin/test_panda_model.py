import threading
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex

from instructo.robot.twin.panda_model import (
    ARM_JOINTS,
    add_panda,
    default_cache_dir,
    prepare_panda_model,
    source_urdf_path,
)
from instructo.robot.twin.scene import ToolSpec


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    """Two threads convert into the same empty cache at once; both must end with a usable model."""
    cache = tmp_path_factory.mktemp("cache")
    results = []
    threads = [threading.Thread(target=lambda: results.append(prepare_panda_model(cache))) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return cache, results


def test_concurrent_first_conversions_agree_and_leave_one_model(converted):
    cache, results = converted
    assert len(results) == 2 and results[0].urdf == results[1].urdf
    assert [p.name for p in cache.iterdir()] == [results[0].urdf.parent.name]  # no staging folders left
    meshes = sorted(p.name for p in (results[0].urdf.parent / "meshes").iterdir())
    assert "hand.obj" in meshes and "hand.mtl" in meshes and "link7.obj" in meshes


def test_the_cache_is_reused_on_the_second_build(converted):
    cache, results = converted
    stamp = results[0].urdf.stat().st_mtime_ns
    again = prepare_panda_model(cache)
    assert again.converted is False and again.urdf == results[0].urdf
    assert again.urdf.stat().st_mtime_ns == stamp


def test_obj_files_have_normals_and_their_own_materials(converted):
    folder = converted[1][0].urdf.parent / "meshes"
    obj = (folder / "link0.obj").read_text()
    assert "mtllib link0.mtl" in obj and "\nvn " in obj and "//" in obj
    assert all(line.split()[1].startswith("link0_") for line in obj.splitlines() if line.startswith("usemtl"))


def test_drake_loads_the_real_panda_with_its_limits_and_a_fixed_open_hand(converted):
    urdf = converted[1][0].urdf
    plant = MultibodyPlant(0.0)
    parts = add_panda(plant, urdf, ToolSpec(), with_tool_geometry=False)
    plant.Finalize()
    assert plant.num_positions() == 7  # fingers are fixed joints now
    source = ET.parse(source_urdf_path()).getroot()
    link3 = next(link for link in source.findall("link") if link.get("name") == "panda_link3")
    assert plant.GetBodyByName("panda_link3").default_mass() == pytest.approx(
        float(link3.find("inertial/mass").get("value"))
    )
    efforts = [plant.get_joint_actuator(JointActuatorIndex(i)).effort_limit() for i in range(7)]
    assert efforts == [87.0] * 4 + [12.0] * 3
    assert plant.GetJointByName("panda_joint4").position_upper_limits()[0] == pytest.approx(-0.0698)
    assert [plant.GetJointByName(name).velocity_upper_limits()[0] for name in ARM_JOINTS][-1] == 2.61
    assert parts.tip_frame.name() == "suction_tip"
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]))
    X_WT = parts.tip_frame.CalcPoseInWorld(ctx)
    # In the ready posture the hand points down, so T is (nearly) aligned with W.
    assert np.allclose(X_WT.rotation().matrix(), np.eye(3), atol=2e-3)


def test_default_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("INSTRUCTO_CACHE", str(tmp_path))
    assert default_cache_dir() == tmp_path
    monkeypatch.delenv("INSTRUCTO_CACHE")
    assert default_cache_dir().name == "instructo"
