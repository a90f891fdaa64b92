"""The frame recorder: PNGs named by task, errors reported not raised, work kept in order."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
from PIL import Image

from instructo.controller.frames import FrameRecorder
from instructo.robot.interface import CameraFrame

from ..fakes import FakeRobot


class Camera(FakeRobot):
    """A fake robot whose camera shows a gradient, or raises, or waits until released."""

    def __init__(self) -> None:
        super().__init__()
        self.image = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)
        self.broken = False
        self.release = threading.Event()
        self.release.set()

    def camera_frame(self) -> CameraFrame:
        assert self.release.wait(5), "the test never released the camera"
        if self.broken:
            raise RuntimeError("lens cap on")
        return CameraFrame(0.0, self.image)


def test_capture_saves_the_picture_named_by_the_task(tmp_path: Path):
    robot = Camera()
    recorder = FrameRecorder(robot, tmp_path / "frames", on_error=fail_on_error)
    name = recorder.capture(7)
    assert name == "task-000007.png"
    assert np.array_equal(np.asarray(Image.open(tmp_path / "frames" / name)), robot.image)
    recorder.close()


def test_a_camera_error_is_reported_and_gives_no_frame(tmp_path: Path):
    robot, errors = Camera(), []
    robot.broken = True
    recorder = FrameRecorder(robot, tmp_path, on_error=errors.append)
    done = []
    recorder.submit(3, done.append).result(5)
    assert done == [None] and errors == ["no camera frame for task 3: RuntimeError('lens cap on')"]
    recorder.close()


def test_without_a_folder_nothing_renders_and_the_ending_runs_at_once():
    robot, done = Camera(), []
    robot.broken = True  # would fail if it rendered
    recorder = FrameRecorder(robot, None, on_error=fail_on_error)
    future = recorder.submit(1, done.append)
    assert future.done() and done == [None]
    recorder.close()


def test_endings_run_on_its_thread_in_order_and_the_caller_does_not_wait(tmp_path: Path):
    robot, order = Camera(), []
    robot.release.clear()  # a slow render
    recorder = FrameRecorder(robot, tmp_path, on_error=fail_on_error)
    first = recorder.submit(1, lambda name: order.append(name))
    later = recorder.after(lambda: order.append("after"))
    assert not first.done() and not later.done() and order == []  # submit returned while it renders
    robot.release.set()
    later.result(5)
    assert order == ["task-000001.png", "after"]
    recorder.close()


def test_an_ending_that_raises_is_reported(tmp_path: Path):
    errors: list[str] = []
    recorder = FrameRecorder(Camera(), tmp_path, on_error=errors.append)

    def ending(_: str | None) -> None:
        raise ValueError("graph said no")

    recorder.submit(1, ending).result(5)
    assert errors == ["could not record a task's ending: ValueError('graph said no')"]
    recorder.close()


def fail_on_error(message: str) -> None:
    raise AssertionError(message)
