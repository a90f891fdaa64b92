"""The camera renders a scene once: a frame of a scene in which nothing moved is the one rendered
before (bit for bit what a new render gives), and anything that moved makes a new one."""

from __future__ import annotations

import numpy as np

from instructo.geometry import Pose
from instructo.robot.interface import CartesianGoal
from instructo.robot.twin import DrakeTwin


def test_nothing_moved_no_new_render_even_after_a_restore(twin: DrakeTwin):
    first = twin.rgbd_frame()
    renders = twin.camera_renders()
    again = twin.rgbd_frame()
    twin.restore(twin.snapshot())  # the simulator's context changed, the scene did not
    restored = twin.rgbd_frame()
    assert twin.camera_renders() == renders
    for frame in (again, restored):
        assert np.array_equal(frame.color, first.color) and np.array_equal(frame.depth, first.depth)
    assert twin.camera_frame().image.tobytes() == first.color.tobytes()  # the color a camera frame shows
    again.color[:] = 0  # each caller gets its own copy
    assert np.array_equal(twin.rgbd_frame().color, first.color)


def test_a_moved_brick_makes_a_new_frame(twin: DrakeTwin):
    before = twin.rgbd_frame()
    renders = twin.camera_renders()
    red = next(o for o in twin.observe().objects if o.name == "red")
    x, y, z = red.pose.translation
    twin.resume({"red": Pose((x + 0.03, y, z), red.pose.orientation)})
    after = twin.rgbd_frame()
    assert twin.camera_renders() == {kind: n + 1 for kind, n in renders.items()}
    assert not np.array_equal(after.color, before.color) and not np.array_equal(after.depth, before.depth)


def test_a_moved_arm_makes_a_new_frame_and_the_old_scene_renders_as_before(twin: DrakeTwin):
    start = twin.snapshot()
    before = twin.rgbd_frame()
    tip = twin.observe().tip
    x, y, z = tip.translation
    assert twin.cartesian.send_goal(CartesianGoal(Pose((x, y + 0.15, z), tip.orientation))).result(30).succeeded
    moved = twin.rgbd_frame()
    assert not np.array_equal(moved.color, before.color)
    twin.restore(start)  # back where the first frame was taken: rendered anew, and the same to the bit
    renders = twin.camera_renders()
    back = twin.rgbd_frame()
    assert twin.camera_renders() == {kind: n + 1 for kind, n in renders.items()}
    assert np.array_equal(back.color, before.color) and np.array_equal(back.depth, before.depth)
