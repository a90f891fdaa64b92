"""The frame recorder: the workspace camera's picture at the end of each task, saved as PNG.

A render takes about 50 ms on the twin (more on a real camera's first frame), so it runs on
the recorder's own thread: the control loop goes on polling and answering stops, and the
tree can be shown meanwhile. The loop hands each task's ending over as ``then``, which runs
on that thread once the picture is saved, so a task is recorded finished only with its frame
on disk, and endings land in the graph in the order the tasks ended.
"""

from __future__ import annotations

import concurrent.futures
import logging
from collections.abc import Callable
from pathlib import Path

from instructo.robot.interface import Robot

log = logging.getLogger(__name__)


def frame_name(seq: int) -> str:
    return f"task-{seq:06d}.png"


class FrameRecorder:
    """Renders and saves one frame per task into ``frames_dir`` (no frames without one)."""

    def __init__(self, robot: Robot, frames_dir: Path | None, on_error: Callable[[str], None]) -> None:
        self.robot, self.frames_dir, self.on_error = robot, frames_dir, on_error
        self._worker = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="frames")

    def capture(self, seq: int) -> str | None:
        """Render the camera now and save it for task ``seq``; the file's name, or None.

        A missing picture must not fail a task: errors are reported to ``on_error``."""
        if self.frames_dir is None:
            return None
        try:
            from PIL import Image

            frame = self.robot.camera_frame()
            self.frames_dir.mkdir(parents=True, exist_ok=True)
            name = frame_name(seq)
            Image.fromarray(frame.image).save(self.frames_dir / name, optimize=False, compress_level=1)
            return name
        except Exception as exc:
            self.on_error(f"no camera frame for task {seq}: {exc!r}")
            return None

    def submit(self, seq: int, then: Callable[[str | None], None]) -> concurrent.futures.Future[None]:
        """Capture task ``seq``'s frame, then call ``then(name)``; on the recorder's thread, or at
        once on the caller's if there is no folder to save frames in."""
        if self.frames_dir is None:
            return self._now(lambda: then(None))
        return self._worker.submit(self._guarded, lambda: then(self.capture(seq)))

    def after(self, job: Callable[[], None]) -> concurrent.futures.Future[None]:
        """Run ``job`` once everything submitted before it is done (at once if there are no frames)."""
        if self.frames_dir is None:
            return self._now(job)
        return self._worker.submit(self._guarded, job)

    def close(self) -> None:
        """Finish what was submitted, then stop the thread."""
        self._worker.shutdown(wait=True)

    def _now(self, job: Callable[[], None]) -> concurrent.futures.Future[None]:
        future: concurrent.futures.Future[None] = concurrent.futures.Future()
        self._guarded(job)
        future.set_result(None)
        return future

    def _guarded(self, job: Callable[[], None]) -> None:
        try:
            job()
        except Exception as exc:  # nobody waits on this thread's futures: say it
            log.exception("a task's ending failed")
            self.on_error(f"could not record a task's ending: {exc!r}")
