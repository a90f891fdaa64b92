"""Ros2Robot's parts alone (no ROS needed): the state topics and the results that wait for them,
liveness, and the latest camera image; the perception node's: frames paired by stamp, the perceiver."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from instructo.cli import main
from instructo.geometry import Pose
from instructo.perception import ObjectModel
from instructo.robot.interface import ActionResult, AgentSpec, GoalStatus, Observation
from instructo.robot.ros2.assembly import TOPICS
from instructo.robot.ros2.image import CameraImage, LatestImage
from instructo.robot.ros2.liveness import Liveness
from instructo.robot.ros2.perceiver import CameraPerceiver, Fixture
from instructo.robot.ros2.rgbd import FrameSync
from instructo.robot.ros2.topics import StateTopics


def build(joints: Any, tip: Any, vacuum: Any, objects: Any, agent: AgentSpec, wall_time: float) -> Observation:
    if objects == "bad":
        raise ValueError("a bad message")
    return Observation(float(objects), wall_time, Pose((0.0, 0.0, 0.0)), (), suction=False, held_object=None)


def feed(topics: StateTopics, stamp: int, now: float = 0.0) -> list[Observation | None]:
    return [topics.update(topic, str(stamp), stamp, now) for topic in TOPICS]


def test_an_observation_once_all_four_topics_share_its_stamp() -> None:
    topics = StateTopics("/t", build, fresh_timeout=1.0)
    assert topics.observation() is None and topics.wait_observation(time.monotonic()) is None
    delivered = feed(topics, 100)
    assert delivered[:3] == [None, None, None] and delivered[3] is not None and delivered[3].time == 100.0
    assert topics.observation() is delivered[3]  # built once per set of messages
    assert topics.clock() == (1, pytest.approx(100e-9))
    assert topics.wait_caught_up(100, time.monotonic()) and not topics.wait_caught_up(200, time.monotonic())


def test_a_result_waits_for_the_topics_or_its_time() -> None:
    topics = StateTopics("/t", build, fresh_timeout=0.5)
    finished: list[str] = []
    feed(topics, 100)
    topics.when_caught_up(100, lambda: finished.append("now"))
    topics.when_caught_up(200, lambda: finished.append("caught up"))
    topics.when_caught_up(300, lambda: finished.append("timed out"))
    assert finished == ["now"]
    feed(topics, 200)
    topics.sweep(time.monotonic())
    assert finished == ["now", "caught up"]
    topics.sweep(time.monotonic() + 1.0)
    assert finished == ["now", "caught up", "timed out"]


@dataclass
class FakeHandle:
    ros_handle: Any
    sent_at: float


@dataclass
class FakeChannel:
    ros_name: str
    active: list[FakeHandle]
    ended: list[tuple[FakeHandle, ActionResult[Any]]] = field(default_factory=list)

    def handles(self) -> list[FakeHandle]:
        return list(self.active)

    def finish(self, handle: FakeHandle, result: ActionResult[Any]) -> None:
        self.active.remove(handle)
        self.ended.append((handle, result))


def test_a_node_gone_quiet_loses_its_goals() -> None:
    liveness = Liveness("/t", liveness_timeout=2.0, connect_timeout=3.0)
    assert not liveness.alive() and liveness.silent_for(0.0) == float("inf")
    liveness.heard(1.0)
    assert liveness.silent_for(3.5) == pytest.approx(2.5)
    accepted, sending, unanswered = FakeHandle(object(), 0.0), FakeHandle(None, 9.0), FakeHandle(None, 0.0)
    channel = FakeChannel("/t/move_tip", [accepted, sending, unanswered])
    liveness.check([channel], 2.0)  # heard 1 s ago: nothing ends
    assert channel.ended == []
    liveness.check([channel], 10.0)  # silent 9 s: all but the goal still being sent end
    assert [h for h, _ in channel.ended] == [accepted, unanswered]
    assert all(r.status is GoalStatus.ABORTED and "lost the robot at /t" in r.reason for _, r in channel.ended)


def test_a_goal_the_live_node_never_answers_ends() -> None:
    liveness = Liveness("/t", liveness_timeout=2.0, connect_timeout=3.0)
    waiting, late = FakeHandle(None, 5.0), FakeHandle(None, 0.0)
    channel = FakeChannel("/t/move_tip", [waiting, late])
    liveness.heard(7.0)
    liveness.check([channel], 7.0)
    assert [(h, r.reason) for h, r in channel.ended] == [(late, "/t/move_tip did not answer the goal")]


def test_an_image_shows_the_state_it_was_taken_at_or_after() -> None:
    images = LatestImage()
    assert images.latest() == (None, 0)
    assert images.wait_for_state(1.0, 1, 0, time.monotonic()) is None
    old = CameraImage("old", stamp=0.5, generation=1)
    images.put(old)
    assert images.wait_for_state(1.0, 1, 1, time.monotonic() + 0.01) is old  # the latest there is, on timeout
    after_restore = CameraImage("after a restore", stamp=2.0, generation=1)  # later stamp, earlier generation
    images.put(after_restore)
    image, count = images.latest()
    assert image is after_restore and count == 2
    assert images.wait_for_state(1.0, 2, 2, time.monotonic() + 0.01) is after_restore  # none newer came: times out
    newer = CameraImage("newer", stamp=2.0, generation=2)
    images.put(newer)
    assert images.wait_for_state(1.0, 2, 2, time.monotonic() + 5.0) is newer  # at once


def test_color_and_depth_pair_by_stamp_once_camera_info_came() -> None:
    sync = FrameSync(tolerance=0.005)
    assert sync.missing() == "no color image and no depth image and no camera_info"
    assert sync.put("color", "c0", 1_000_000_000, now=1.0) is None  # no camera_info yet
    sync.put("info", "k", 0, now=1.0)
    assert sync.put("depth", "d1", 1_100_000_000, now=1.1) is None  # 100 ms from c0: not its pair
    frame = sync.put("color", "c1", 1_103_000_000, now=1.2)  # 3 ms from d1: a RealSense frameset
    assert frame is not None and (frame.color, frame.depth, frame.info, frame.stamp) == ("c1", "d1", "k", 1_103_000_000)
    assert sync.missing() == ""
    later = sync.put("depth", "d2", 1_200_000_000, now=1.3)
    assert later is None  # c0 was dropped as too old
    sync.put("color", "c2", 1_200_000_000, now=1.4)
    assert [f.color for f in sync.wait(2, after=1.15, deadline=time.monotonic())] == ["c1", "c2"]
    assert [f.color for f in sync.wait(1, after=1.3, deadline=time.monotonic())] == ["c2"]
    assert sync.wait(1, after=1.5, deadline=time.monotonic() + 0.01) == []  # none came after


BRICK = ObjectModel(
    "red", (0.85, 0.1, 0.1), (0.04, 0.04, 0.05), ((0.0, 0.0, 0.025), (0.02, 0.0, 0.0)), shape="box"
)


def test_the_perceiver_answers_fixtures_unknown_names_and_the_held_object_without_a_frame() -> None:
    post = Fixture(ObjectModel("post", (0.5, 0.5, 0.5), (0.02, 0.02, 0.2), ((0.0, 0.0, 0.1),)), Pose((0.3, 0.3, 0.1)))
    perceiver = CameraPerceiver([BRICK], {"post": post})
    unknown = perceiver.check("teapot")
    assert unknown is not None and unknown.status is GoalStatus.REJECTED and "red, post" in unknown.reason
    fixture = perceiver.check("post")
    assert fixture is not None and fixture.value is not None and fixture.value.source == "scene"
    assert fixture.value.key_point == pytest.approx((0.3, 0.3, 0.2))
    assert perceiver.check("red") is None  # not held: the camera must look
    assert [o.name for o in perceiver.objects()] == ["post"]  # red not seen yet


def test_the_perceiver_follows_a_grasp_from_the_sighting_it_began_with() -> None:
    perceiver = CameraPerceiver([BRICK])
    on_table = Pose((0.5, 0.2, 0.025), (0.0, 0.0, math.sin(0.2), math.cos(0.2)))
    perceiver._seen["red"] = on_table  # as a camera sighting leaves it
    tip = Pose((0.5, 0.2, 0.05), (1.0, 0.0, 0.0, 0.0))  # a tool pointing down, on the brick's top
    perceiver.grasp("red", tip)
    lifted = Pose((0.4, 0.1, 0.15), (1.0, 0.0, 0.0, 0.0))
    perceiver.grasp("red", lifted)
    held = perceiver.check("red")
    assert held is not None and held.value is not None and held.value.source == "grasp" and held.value.held
    assert held.value.pose.translation == pytest.approx((0.4, 0.1, 0.125))
    assert held.value.pose.angle_to(on_table) == pytest.approx(0.0, abs=1e-9)
    assert held.value.key_point == pytest.approx((0.4, 0.1, 0.15))
    (state,) = perceiver.objects()
    assert state.held and state.pose.translation == pytest.approx((0.4, 0.1, 0.125))
    perceiver.grasp(None, lifted)  # let go: where the tool last had it, until the camera sees it
    assert perceiver.check("red") is None
    (state,) = perceiver.objects()
    assert not state.held and state.pose.translation == pytest.approx((0.4, 0.1, 0.125))


def test_the_perception_node_refuses_a_missing_scene_or_an_empty_graph_plainly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("instructo_interfaces", reason="ROS 2 is not installed here: run `make ros2`")
    assert main(["perception-node", "--scene", str(tmp_path / "nowhere.yaml")]) == 2
    assert "cannot read scene file" in capsys.readouterr().err
    assert main(["perception-node", "--objects", "graph", "--data-dir", str(tmp_path)]) == 2
    assert "the graph has no objects" in capsys.readouterr().err


def test_the_perception_node_takes_the_calibrated_camera_pose_and_the_markers(tmp_path: Path) -> None:
    from instructo.robot.ros2.serve import perceiver_for_scene

    scene = tmp_path / "cell.yaml"
    scene.write_text(
        """
name: cell
table: {size: [1.2, 1.4, 0.05], center_xy: [0.35, 0.0], rgba: [0.62, 0.52, 0.40, 1.0]}
camera: {position: [1.45, -0.60, 0.95], target: [0.28, 0.0, 0.24], calibration: calibration.yaml}
home_tip: {translation: [0.45, 0.0, 0.30], orientation: [0.0, 0.0, 0.0, 1.0]}
objects:
  - {name: grey, shape: box, size: [0.08, 0.08, 0.04], rgba: [0.5, 0.5, 0.5, 1], position_xy: [0.6, 0.1],
     marker: {dictionary: DICT_4X4_50, id: 3, size: 0.06, face: top}}
  - {name: red, shape: box, size: [0.04, 0.04, 0.05], rgba: [0.85, 0.1, 0.1, 1], position_xy: [0.4, 0.0]}
  - {name: post, shape: box, size: [0.04, 0.04, 0.2], rgba: [0.2, 0.2, 0.8, 1], position_xy: [0.3, 0.3], fixed: true}
"""
    )
    _, looked_at = perceiver_for_scene(scene)  # no calibration file yet: the entry's position and target
    assert looked_at[:3, 3] == pytest.approx((1.45, -0.60, 0.95))
    (tmp_path / "calibration.yaml").write_text(
        "X_WC: {translation: [1.4, -0.6, 0.9], orientation: [0.0, 0.0, 0.0, 1.0]}\n"
    )
    perceiver, X_WC = perceiver_for_scene(scene)
    assert np.allclose(X_WC, [[1, 0, 0, 1.4], [0, 1, 0, -0.6], [0, 0, 1, 0.9], [0, 0, 0, 1]])
    assert perceiver.names == ("grey", "red", "post") and set(perceiver.markers) == {"grey"}
    other = tmp_path / "other.yaml"
    other.write_text("X_WC: {translation: [1.0, 0.0, 1.0], orientation: [0.0, 0.0, 0.0, 1.0]}\n")
    assert perceiver_for_scene(scene, calibration=other)[1][:3, 3] == pytest.approx((1.0, 0.0, 1.0))
