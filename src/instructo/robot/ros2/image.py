"""``LatestImage``: the latest color image from NS/camera/color/image_raw, and waiting for one that shows a state.

    spin thread ── put(CameraImage) ─► the latest image and a count of images received
    any thread ─── latest(), wait_for_state(...) (under the same Condition)

No ROS here: the message is kept as it came and converted by the caller.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any

__all__ = ["CameraImage", "LatestImage"]

_EPSILON = 1e-9  # s: stamps closer than this are the same instant


@dataclass(frozen=True)
class CameraImage:
    """One color image as received."""

    message: Any  # the sensor_msgs Image
    stamp: float  # robot clock of its header, s
    generation: int  # the state topics' generation when it arrived (see ``StateTopics.clock``)


class LatestImage:
    """The latest ``CameraImage``, under a Condition of its own."""

    def __init__(self) -> None:
        self._cv = threading.Condition()
        self._image: CameraImage | None = None
        self._count = 0  # images received

    def put(self, image: CameraImage) -> None:
        with self._cv:
            self._image = image
            self._count += 1
            self._cv.notify_all()

    def latest(self) -> tuple[CameraImage | None, int]:
        """The latest image (None before the first) and how many have come."""
        with self._cv:
            return self._image, self._count

    def wait_for_state(self, since: float, generation: int, count: int, deadline: float) -> CameraImage | None:
        """The first image that shows the state of robot time ``since`` (s) and ``generation``, waiting
        until the monotonic ``deadline``; then the latest there is (None if none ever came).

        ``count`` is ``latest()``'s count when that state was read: an image taken at or after
        ``since`` shows it, unless it is of an earlier generation (then it shows the state before a
        restore) and no image has come since."""
        with self._cv:
            while True:
                image = self._image
                if (
                    image is not None
                    and image.stamp >= since - _EPSILON
                    and (image.generation == generation or self._count > count or image.stamp <= since + _EPSILON)
                ):
                    return image
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return image
                self._cv.wait(remaining)
