"""The whole arm on the real Drake twin: the check before acting sweeps every link along the dry
run's joint path and names the link it refuses for; below the check the arm's links collide, so
an arm driven into a box pushes it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from instructo.geometry import Pose
from instructo.robot.interface import CartesianGoal
from instructo.robot.twin import DrakeTwin, TwinConfig
from instructo.robot.twin.arm import PandaArm
from instructo.robot.twin.panda_model import prepare_panda_model
from instructo.robot.twin.scene import default_scene_path, load_scene
from instructo.skills import clearance

DOWN = (0.0, 0.0, 0.0, 1.0)
# Tall, thin columns beside the robot's base, where the forearm passes when the tip reaches
# sideways 20 cm over the table; the tool's straight way passes 17 cm from them.
PILLAR = {
    "name": "pillar",
    "color": "magenta",
    "rgba": [0.85, 0.1, 0.85, 1.0],
    "size": [0.06, 0.06, 0.60],
    "position_xy": [0.16, 0.27],
    "mass": 50.0,
}
POST = {
    "name": "post",
    "color": "cyan",
    "rgba": [0.1, 0.8, 0.8, 1.0],
    "size": [0.06, 0.06, 0.60],
    "position_xy": [0.16, -0.27],
    "mass": 0.3,
}


@pytest.fixture(scope="module")
def pillar_twin(tmp_path_factory):
    data = yaml.safe_load(default_scene_path().read_text())
    data["name"] = "pillars"
    data["bricks"] = [*data["bricks"], PILLAR, POST]
    data.pop("targets", None)
    path = Path(tmp_path_factory.mktemp("scene")) / "pillars.yaml"
    path.write_text(yaml.safe_dump(data))
    twin = DrakeTwin(TwinConfig(scene=path))
    try:
        yield twin, twin.snapshot()
    finally:
        twin.close()


@pytest.fixture
def twin(pillar_twin):
    twin, start = pillar_twin
    twin.stop()
    twin.restore(start)
    return twin


def test_a_move_where_only_the_forearm_would_cross_the_pillar_is_refused_naming_the_link(twin):
    """The check itself, on the twin's own arm model and the pillar as the scene places it: the
    tool's way is free, the forearm's is not."""
    observation = twin.observe()
    pillar = observation.object("pillar").pose
    obstacles = [clearance.Box("pillar", tuple(PILLAR["size"]), Pose((*pillar.translation[:2], 0.30), DOWN))]
    goal = CartesianGoal(Pose((0.25, 0.45, 0.20), DOWN))
    kwargs = {"tool": twin.agent.tool, "held": None, "obstacles": obstacles}
    assert clearance.sweep((observation.tip, goal.target), **kwargs).hit is None  # the tool alone passes
    with pytest.raises(clearance.PathBlockedError) as refused:
        clearance.check_goal(
            goal,
            tip=observation.tip,
            **kwargs,
            travel="direct",
            arm=twin.agent.arm,
            joint_positions=observation.joint_positions,
        )
    assert "(panda_link" in str(refused.value) and "would hit pillar" in str(refused.value), refused.value
    assert "cm into the move" in str(refused.value)


def test_an_arm_driven_into_a_movable_post_below_the_check_pushes_it(twin):
    start = twin.observe().object("post").pose.translation
    result = twin.cartesian.send_goal(CartesianGoal(Pose((0.25, -0.45, 0.20), DOWN))).result(timeout=60)
    assert result is not None
    twin.wait_until_idle(30)
    moved = math.dist(twin.observe().object("post").pose.translation, start)
    assert moved > 0.02, (moved, result)


def test_the_checks_coarse_dry_run_stays_within_a_centimetre_of_the_controllers():
    scene = load_scene()
    urdf = prepare_panda_model().urdf
    coarse, fine = PandaArm(urdf, scene.tool), PandaArm(urdf, scene.tool, period=0.01)
    q0 = tuple(coarse.kinematics.solve_ik(scene.home_tip.to_rigid_transform()))
    poses = (scene.home_tip, Pose((0.25, 0.45, 0.20), DOWN))
    a, b = coarse.link_path(q0, poses, 0.1, 0.8), fine.link_path(q0, poses, 0.1, 0.8)
    assert len(b.along) > 4 * len(a.along) - 8
    for k, along in enumerate(a.along):  # each coarse sample against the fine sample nearest in travel
        j = int(np.argmin(np.abs(np.array(b.along) - along)))
        worst = np.abs(a.X_WL[k, :, :3, 3] - b.X_WL[j, :, :3, 3]).max()
        assert worst < 0.01, (k, worst)


def test_a_task_whose_tool_passes_but_whose_forearm_would_hit_the_tray_cells_pillar_is_refused(tmp_path: Path):
    """Through a Session on the shipped tray cell: the tool's straight way passes 18 cm from the
    pillar (a fixture), the forearm would cross it; nothing moves, and the refusal names the link."""
    from instructo import Session

    with Session(data_dir=tmp_path, scene="tray", world="fresh", echo=False) as session:
        before = session.state()
        refused = session.move_hand(translation=[-40, 60, -10], travel="direct")
        assert refused.status == "failed"
        assert "the forearm (panda_link5) would hit pillar" in refused.reason and "nothing moved" in refused.reason
        assert "the tool would hit" not in refused.reason
        after = session.state()
        assert math.dist(after["robot"]["tip_translation"], before["robot"]["tip_translation"]) < 1e-3
        assert after["objects"]["pillar"]["centroid"] == before["objects"]["pillar"]["centroid"]
        cleared = session.move_hand(translation=[-40, 60, -10])  # clear travel finds no way over it either
        assert cleared.status == "failed" and "pillar" in cleared.reason and "(nothing moved)" in cleared.reason
        assert session.move_hand(translation=[0, 10, 0]).ok  # a move the arm can make still runs
