"""``FrameSync``: color, aligned depth and camera_info messages of one camera, paired into frames.

    spin thread ── put("color" | "depth" | "info", msg, stamp) ─► a frame once a color and a depth
                   image share a stamp (within ``tolerance``) and an info has come
    any thread ─── wait(count, after, deadline) ─► the ``count`` newest frames received after ``after``

A RealSense driver publishes the color image and the depth aligned to it with the stamps of one
frameset (equal, or a few milliseconds apart); the camera_info rarely changes. No ROS here:
messages are opaque, and the caller turns a ``SyncedFrame`` into an ``RgbdFrame``.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

__all__ = ["FrameSync", "SyncedFrame"]

KINDS = ("color", "depth", "info")


@dataclass(frozen=True)
class SyncedFrame:
    """One color image and the depth aligned to it, with the camera_info that came last."""

    color: Any
    depth: Any
    info: Any
    stamp: int  # ns, the color image's
    received: float  # monotonic s when the pair was complete


class FrameSync:
    """The newest frames (at most ``keep``), under a Condition of their own. ``tolerance``: how far (s)
    a depth image's stamp may be from its color image's."""

    def __init__(self, *, tolerance: float = 0.02, keep: int = 8, pending: int = 4) -> None:
        self.tolerance = tolerance
        self._cv = threading.Condition()
        self._frames: deque[SyncedFrame] = deque(maxlen=keep)
        self._colors: deque[tuple[int, Any]] = deque(maxlen=pending)  # images waiting for their other half
        self._depths: deque[tuple[int, Any]] = deque(maxlen=pending)
        self._info: Any = None
        self.count = 0  # frames made
        self.heard = dict.fromkeys(KINDS, 0)  # messages received, per kind

    def put(self, kind: str, message: Any, stamp: int, now: float | None = None) -> SyncedFrame | None:
        """Record a message (``stamp`` in ns); the frame it completes, if any."""
        if kind not in KINDS:
            raise ValueError(f"unknown kind {kind!r}; known: {', '.join(KINDS)}")
        received = time.monotonic() if now is None else now
        with self._cv:
            self.heard[kind] += 1
            if kind == "info":
                self._info = message
                return None
            mine, theirs = (self._colors, self._depths) if kind == "color" else (self._depths, self._colors)
            limit = int(self.tolerance * 1e9)
            match = min(theirs, key=lambda item: abs(item[0] - stamp), default=None)
            if match is None or abs(match[0] - stamp) > limit or self._info is None:
                mine.append((stamp, message))
                return None
            theirs.remove(match)
            color, depth = (message, match[1]) if kind == "color" else (match[1], message)
            color_stamp = stamp if kind == "color" else match[0]
            # older halves can no longer pair with anything newer than this frame
            for queue in (self._colors, self._depths):
                while queue and queue[0][0] < color_stamp - limit:
                    queue.popleft()
            frame = SyncedFrame(color, depth, self._info, color_stamp, received)
            self._frames.append(frame)
            self.count += 1
            self._cv.notify_all()
            return frame

    def latest(self) -> SyncedFrame | None:
        with self._cv:
            return self._frames[-1] if self._frames else None

    def wait(self, count: int, after: float, deadline: float) -> list[SyncedFrame]:
        """The ``count`` newest frames completed after the monotonic time ``after`` (oldest first), waiting
        until the monotonic ``deadline``; fewer (maybe none) if no more came by then."""
        with self._cv:
            while True:
                fresh = [f for f in self._frames if f.received > after]
                remaining = deadline - time.monotonic()
                if len(fresh) >= count or remaining <= 0:
                    return fresh[-count:] if count > 0 else []
                self._cv.wait(remaining)

    def missing(self) -> str:
        """What has not come yet, for a reason: e.g. "no depth image and no camera_info"."""
        with self._cv:
            names = {"color": "color image", "depth": "depth image", "info": "camera_info"}
            absent = [names[k] for k in KINDS if self.heard[k] == 0]
            if absent:
                return "no " + " and no ".join(absent)
            if not self._frames:
                return "color and depth images whose stamps never matched"
            return ""
