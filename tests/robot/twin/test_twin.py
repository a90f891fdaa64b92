"""The real twin: pick and place, grasp lock, tracking, bad goals, camera, snapshots, stop."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

from instructo.geometry import Pose
from instructo.robot.interface import (
    CartesianGoal,
    GoalStatus,
    GripperGoal,
    PerceptionGoal,
    Robot,
)
from instructo.robot.twin import DrakeTwin
from instructo.robot.twin.camera import X_WC_looking_at

TIMEOUT = 60.0  # wall seconds for any one goal
UPRIGHT = Pose()


def move(twin: DrakeTwin, xyz, **kwargs):
    result = twin.cartesian.send_goal(CartesianGoal(Pose(tuple(float(v) for v in xyz)), **kwargs)).result(TIMEOUT)
    assert result is not None
    return result


def grip(twin: DrakeTwin, on: bool, **kwargs):
    result = twin.gripper.send_goal(GripperGoal(on, **kwargs)).result(TIMEOUT)
    assert result is not None
    return result


def offset(p: np.ndarray, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> np.ndarray:
    return p + np.array([dx, dy, dz])


def key_point(twin: DrakeTwin, name: str) -> np.ndarray:
    result = twin.perception.send_goal(PerceptionGoal(name)).result(TIMEOUT)
    assert result is not None and result.succeeded
    return np.array(result.value.key_point)


def pick(twin: DrakeTwin, name: str):
    """Perception -> above the key point -> suction on -> guarded descent until grasped."""
    top = key_point(twin, name)
    assert move(twin, offset(top, dz=0.05)).succeeded
    assert grip(twin, True).succeeded
    before = twin.observe().object(name).pose
    descent = move(twin, offset(top, dz=-0.01), speed=0.02, stop_on_grasp=True)
    assert descent.succeeded and "grasping" in descent.reason
    at_lock = twin.observe()
    assert at_lock.held_object == name
    return top, before, at_lock


def test_the_twin_is_a_robot(twin):
    robot: Robot = twin  # checked statically; at run time, every member of the protocol is there
    members = [name for name in vars(Robot) if not name.startswith("_")]
    assert len(members) >= 10 and all(hasattr(robot, name) for name in members)
    assert twin.agent.joint_names[0] == "panda_joint1" and len(twin.agent.joint_names) == 7
    assert [spec.name for spec in twin.objects()] == ["red", "green", "blue", "yellow", "orange", "purple"]
    observation = twin.observe()
    assert observation.tip.distance_to(Pose((0.45, 0.0, 0.30))) < 1e-5
    assert observation.tip.angle_to(UPRIGHT) < 1e-4  # identity: suction straight down
    assert not observation.suction and observation.held_object is None


def test_pick_lift_carry_and_place_a_brick_upright_where_put(twin):
    start = twin.observe()
    top, before, at_lock = pick(twin, "yellow")
    assert at_lock.object("yellow").pose.distance_to(before) < 0.002  # no jump at the lock
    X_TB_lock = _tool_to_brick(at_lock, "yellow")
    assert move(twin, offset(top, dz=0.10)).succeeded  # lift 10 cm
    lifted = twin.observe()
    assert lifted.object("yellow").held and lifted.object("yellow").pose.translation[2] > 0.14
    assert _tool_to_brick(lifted, "yellow").distance_to(X_TB_lock) < 5e-4  # held rigidly
    place = np.array([0.55, 0.10])  # the AlignBrick demo's target for yellow, ~20 cm away
    assert move(twin, [*place, top[2] + 0.10]).succeeded
    assert move(twin, [*place, top[2] + 0.003], speed=0.05).succeeded
    released_at = twin.time()
    released = grip(twin, False)
    assert released.succeeded and released.value is None
    assert twin.wait_until_idle(TIMEOUT)  # the brick came to rest by itself, before the settle cap
    assert twin.time() - released_at < twin.config.max_settle_time
    assert move(twin, [*place, 0.25]).succeeded
    assert twin.wait_until_idle(TIMEOUT)
    end = twin.observe()
    yellow = end.object("yellow")
    assert not yellow.held and end.held_object is None
    assert math.dist(yellow.pose.translation[:2], place) < 0.01  # where put
    assert abs(yellow.pose.translation[2] - 0.05) < 0.002  # resting on the table
    assert yellow.pose.angle_to(UPRIGHT) < math.radians(3)  # upright
    for other in ("red", "green", "blue", "orange", "purple"):
        assert end.object(other).pose.distance_to(start.object(other).pose) < 0.001


def test_no_jump_when_the_lock_engages(twin):
    _, before, at_lock = pick(twin, "red")
    jump = at_lock.object("red").pose.distance_to(before)
    assert jump < 0.002
    assert at_lock.object("red").pose.angle_to(before) < math.radians(0.5)
    seen = twin.perception.send_goal(PerceptionGoal("red")).result(TIMEOUT)
    assert seen.succeeded and seen.value.held


def test_waiting_for_a_grasp_succeeds_with_the_grasped_object(twin):
    top = key_point(twin, "blue")
    assert move(twin, offset(top, dz=0.03)).succeeded
    waiting = twin.gripper.send_goal(GripperGoal(True, wait_for_grasp=True, timeout=5.0))
    descent = move(twin, offset(top, dz=-0.01), speed=0.02, stop_on_grasp=True)
    grasped = waiting.result(TIMEOUT)
    assert descent.succeeded and grasped.succeeded and grasped.value == "blue"
    assert waiting.feedback.suction and waiting.feedback.held_object == "blue"


def test_tracking_error_at_the_end_of_a_move_is_below_2_mm(twin):
    target = Pose((0.50, -0.15, 0.22), (0.0, 0.0, math.sin(0.3), math.cos(0.3)))  # and 34 deg of yaw
    result = twin.cartesian.send_goal(CartesianGoal(target, speed=0.15)).result(TIMEOUT)
    assert result.succeeded
    assert result.value.distance_to(target) < 0.002
    assert twin.observe().tip.distance_to(target) < 0.002
    assert twin.observe().tip.angle_to(target) < 0.02


@pytest.mark.parametrize(
    ("target", "words"),
    [
        ((0.5, 0.0, -0.01), "inside the table"),
        ((1.5, 0.0, 0.2), "outside the workspace"),
        ((0.88, 0.65, 0.02), "unreachable"),
        ((0.5, 0.0, float("nan")), "non-finite"),
    ],
)
def test_bad_cartesian_goals_are_rejected_with_a_reason_before_moving(twin, target, words):
    before = twin.observe()
    result = twin.cartesian.send_goal(CartesianGoal(Pose(target))).result(TIMEOUT)
    assert result.status is GoalStatus.REJECTED and words in result.reason
    assert twin.observe().time == before.time  # the arm never moved


def test_bad_speeds_and_wrong_goal_types_are_rejected(twin):
    assert "speed" in move(twin, (0.5, 0.0, 0.3), speed=0.0).reason
    assert "angular_speed" in move(twin, (0.5, 0.0, 0.3), angular_speed=-1).reason
    wrong = twin.cartesian.send_goal(GripperGoal(True)).result(TIMEOUT)
    assert wrong.status is GoalStatus.REJECTED and "CartesianGoal" in wrong.reason


def test_pushing_a_held_brick_into_the_table_is_rejected(twin):
    top, _, _ = pick(twin, "green")
    result = move(twin, offset(top, dz=-0.02))
    assert result.status is GoalStatus.REJECTED and "'green' would be pushed" in result.reason


def test_unknown_object_is_rejected_with_the_known_names(twin):
    result = twin.perception.send_goal(PerceptionGoal("pink")).result(TIMEOUT)
    assert result.status is GoalStatus.REJECTED
    assert "unknown object 'pink'" in result.reason and "red, green, blue" in result.reason


def test_a_second_goal_on_a_busy_server_is_rejected_and_the_first_can_be_cancelled(twin):
    first = twin.cartesian.send_goal(CartesianGoal(Pose((0.45, 0.25, 0.30)), speed=0.05))
    second = twin.cartesian.send_goal(CartesianGoal(Pose((0.45, -0.25, 0.30))))
    result = second.result(TIMEOUT)
    assert result.status is GoalStatus.REJECTED and "busy" in result.reason and first.goal_id in result.reason
    gripper = twin.gripper.send_goal(GripperGoal(True)).result(TIMEOUT)  # another server runs side by side
    assert gripper.succeeded
    first.cancel()
    assert first.result(TIMEOUT).status is GoalStatus.PREEMPTED


def test_a_move_blocked_by_a_brick_aborts_with_a_reason(twin):
    top = key_point(twin, "blue")
    assert move(twin, offset(top, dz=0.03)).succeeded
    result = move(twin, offset(top, dz=-0.03), speed=0.03)  # suction off: the cup hits the brick
    assert result.status is GoalStatus.ABORTED and "blocked" in result.reason
    assert twin.wait_until_idle(TIMEOUT)
    blue = twin.observe().object("blue").pose
    assert blue.translation[2] == pytest.approx(0.025, abs=0.002)  # still on the table, upright
    assert blue.angle_to(UPRIGHT) < math.radians(3)


def test_suction_with_nothing_near_times_out_and_release_succeeds(twin):
    result = grip(twin, True, wait_for_grasp=True, timeout=0.3)
    assert result.status is GoalStatus.ABORTED and "nothing to grasp within 0.3 s" in result.reason
    assert "'" in result.reason  # names the nearest object
    assert grip(twin, False).succeeded


def test_stop_during_a_move_preempts_it_and_the_arm_holds_still(twin):
    target = (0.45, 0.30, 0.30)
    handle = twin.cartesian.send_goal(CartesianGoal(Pose(target), speed=0.05))  # 6 s long
    deadline = time.monotonic() + TIMEOUT
    while (handle.feedback is None or handle.feedback.progress < 0.3) and time.monotonic() < deadline:
        time.sleep(0.005)
    started = time.monotonic()
    twin.stop()
    assert time.monotonic() - started < 0.5  # promptly
    result = handle.result(TIMEOUT)
    assert result.status is GoalStatus.PREEMPTED and result.reason == "stopped"
    assert twin.wait_until_idle(TIMEOUT)
    held = twin.observe()
    assert held.tip.distance_to(result.value) < 0.005  # stopped where it was ...
    assert held.tip.distance_to(Pose(target)) > 0.1  # ... not at the target
    time.sleep(0.05)
    assert twin.observe().tip == held.tip  # and stays there


def test_observations_come_at_a_fixed_rate_and_at_the_end_of_every_goal(twin):
    seen = []
    done = threading.Event()
    unsubscribe = twin.subscribe(seen.append)
    try:
        t0 = twin.observe().time
        ended: list[float] = []  # the clock when the move ended, read on the simulation thread (the
        # done callback runs there before time advances again; this thread may wake later)
        move_handle = twin.cartesian.send_goal(CartesianGoal(Pose((0.45, 0.0, 0.25))))
        move_handle.add_done_callback(lambda _: ended.append(twin.time()))
        result = move_handle.result(TIMEOUT)
        assert result is not None and result.succeeded
        end_time = ended[0]
        handle = twin.perception.send_goal(PerceptionGoal("red"))
        handle.add_done_callback(lambda _: done.set())
        assert done.wait(TIMEOUT) and twin.wait_until_idle(TIMEOUT)
        deadline = time.monotonic() + 5
        while (not seen or seen[-1].time < twin.time() - 1e-9) and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        unsubscribe()
    times = [o.time for o in seen]
    grid = [t for t in times if abs(t * 10 - round(t * 10)) < 1e-6]
    assert len(grid) >= int((end_time - t0) * 10) - 1  # every 0.1 s of robot time
    assert any(abs(t - end_time) < 1e-9 for t in times)  # at the end of the move
    assert {o.object("red").pose for o in seen[-1:]} and seen[-1].joint_positions
    assert times == sorted(times)


def test_a_camera_frame_is_a_real_image_of_the_scene(twin):
    frame = twin.camera_frame()
    image = frame.image
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    assert image.std() > 20  # not a blank image
    u, v = _pixel_of(twin, (0.55, 0.20, 0.045))  # the red brick, near its top
    patch = image[v - 2 : v + 3, u - 2 : u + 3].reshape(-1, 3).astype(float).mean(axis=0)
    assert patch[0] > 100 and patch[0] > 2 * patch[1] and patch[0] > 2 * patch[2], patch
    u, v = _pixel_of(twin, (0.55, 0.0, 0.045))  # the green one
    patch = image[v - 2 : v + 3, u - 2 : u + 3].reshape(-1, 3).astype(float).mean(axis=0)
    assert patch[1] > 1.5 * patch[0] and patch[1] > 1.5 * patch[2], patch


def test_the_camera_sees_a_moved_brick(twin):
    first = twin.camera_frame().image.astype(int)
    pick(twin, "red")
    assert move(twin, (0.55, 0.20, 0.25)).succeeded
    second = twin.camera_frame().image.astype(int)
    u, v = _pixel_of(twin, (0.55, 0.20, 0.025))  # where red stood
    assert np.abs(second[v - 2 : v + 3, u - 2 : u + 3] - first[v - 2 : v + 3, u - 2 : u + 3]).mean() > 30


def test_snapshot_restore_returns_every_pose_exactly_and_replays_the_same_step(twin):
    start = twin.snapshot()
    before = twin.observe()
    top, _, _ = pick(twin, "orange")
    first = move(twin, offset(top, dy=-0.1, dz=0.1))
    assert first.succeeded and twin.wait_until_idle(TIMEOUT)
    after_first = twin.observe()
    twin.restore(start)
    restored = twin.observe()
    assert restored.time == before.time
    assert restored.tip == before.tip and restored.joint_positions == before.joint_positions
    assert restored.objects == before.objects  # bitwise equal poses, nothing held
    assert not restored.suction and restored.held_object is None
    pick(twin, "orange")
    again = move(twin, offset(top, dy=-0.1, dz=0.1))
    assert again.succeeded and twin.wait_until_idle(TIMEOUT)
    # The same step again ends in the same place, to round-off: the geometry engine's broad-phase
    # order is not state, so sums may reorder, and when the settling ends may differ by a tick
    # (resting bricks rock by ~10 nm, far below anything visible).
    assert again.value.distance_to(first.value) < 1e-6
    replayed = twin.observe()
    assert replayed.object("orange").held
    for name in ("red", "green", "yellow"):
        assert replayed.object(name).pose.distance_to(after_first.object(name).pose) < 1e-6


def test_a_snapshot_keeps_the_grasp(twin):
    top, _, _ = pick(twin, "purple")
    assert twin.wait_until_idle(TIMEOUT)  # snapshot and observation of the same instant
    holding = twin.snapshot()
    held = twin.observe()
    assert grip(twin, False).succeeded
    assert move(twin, offset(top, dz=0.1)).succeeded
    assert twin.observe().held_object is None
    twin.restore(holding)
    restored = twin.observe()
    assert restored.held_object == "purple" and restored.suction
    assert restored.objects == held.objects
    assert move(twin, offset(top, dz=0.1)).succeeded  # and the lock still carries it
    assert twin.observe().object("purple").pose.translation[2] > held.object("purple").pose.translation[2] + 0.09


def test_an_encoded_snapshot_restores_every_pose_and_the_grasp_from_its_bytes(twin):
    from instructo.errors import RobotError

    top, _, _ = pick(twin, "purple")
    assert twin.wait_until_idle(TIMEOUT)
    data = twin.encode_snapshot(twin.snapshot())  # what undo keeps on disk: bytes, no pickles
    held = twin.observe()
    assert isinstance(data, bytes) and data.startswith(b"PK")  # an npz
    assert grip(twin, False).succeeded
    assert move(twin, offset(top, dy=-0.1, dz=0.1)).succeeded and twin.wait_until_idle(TIMEOUT)
    twin.restore(twin.decode_snapshot(data))  # as a new process would, with nothing in memory
    restored = twin.observe()
    assert restored.time == held.time and restored.joint_positions == held.joint_positions
    assert restored.objects == held.objects  # bitwise equal poses
    assert restored.held_object == "purple" and restored.suction
    assert move(twin, offset(top, dz=0.1)).succeeded  # the lock still carries it
    assert twin.observe().object("purple").pose.translation[2] > held.object("purple").pose.translation[2] + 0.09
    with pytest.raises(RobotError, match="not a snapshot"):
        twin.decode_snapshot(b"yesterday")


def test_restore_rejects_what_is_not_a_snapshot(twin):
    from instructo.errors import RobotError

    with pytest.raises(RobotError, match="snapshot"):
        twin.restore("yesterday")


def _tool_to_brick(observation, name) -> Pose:
    X_WT = observation.tip.to_rigid_transform()
    X_WB = observation.object(name).pose.to_rigid_transform()
    return Pose.from_rigid_transform(X_WT.InvertAndCompose(X_WB))


def _pixel_of(twin: DrakeTwin, p_W) -> tuple[int, int]:
    camera = twin.scene.camera
    X_WC = X_WC_looking_at(np.array(camera.position), np.array(camera.target))
    x, y, z = X_WC.inverse() @ np.asarray(p_W, dtype=float)
    focal = camera.height / 2 / math.tan(camera.fov_y / 2)
    return round(focal * x / z + camera.width / 2 - 0.5), round(focal * y / z + camera.height / 2 - 0.5)


def test_an_idle_twin_uses_no_cpu_and_its_clock_stands_still(twin):
    assert move(twin, (0.45, 0.0, 0.28)).succeeded
    assert twin.wait_until_idle(TIMEOUT)
    clock = twin.time()
    cpu, wall = time.process_time(), time.monotonic()
    time.sleep(0.3)
    assert time.process_time() - cpu < 0.05 * (time.monotonic() - wall) + 0.01  # all threads, < 5%
    assert twin.time() == clock


def test_a_guarded_descent_without_suction_stops_at_the_brick_and_says_so(twin):
    top = key_point(twin, "green")
    assert move(twin, offset(top, dz=0.02)).succeeded
    result = move(twin, offset(top, dz=-0.02), speed=0.05, stop_on_grasp=True)  # suction is off
    assert result.status is GoalStatus.ABORTED and "grasped nothing" in result.reason
    assert result.value.translation[2] == pytest.approx(top[2], abs=0.003)  # stopped on the top face
    assert twin.wait_until_idle(TIMEOUT)
    assert twin.observe().object("green").pose.angle_to(UPRIGHT) < math.radians(2)
