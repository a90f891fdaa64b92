"""One observation from four topics: when it is complete, and when the topics have caught up.

An observation arrives as four messages (joint states, tip pose, vacuum, objects), each with a
stamp in integer nanoseconds of the robot clock. Pure Python, no ROS: the rules are tested alone.

- Complete: an objects message with a stamp not delivered before is ready once the other three
  topics carry the same stamp (instructo's node publishes all four with one stamp), or, for a robot
  whose topics have their own clocks, once they are all at least as new and ``settle`` seconds passed.
  Heartbeats (the same observation again) are never delivered twice.
- Caught up with ``t``: every topic's latest stamp is at least ``t`` (``exact``: equals ``t``, for a
  restore, after which the robot clock goes back).

Whether the node is still heard from is ``liveness.Liveness``'s business, not this module's.
"""

from __future__ import annotations

from typing import Any

__all__ = ["TOPICS", "Assembler"]

TOPICS = ("joints", "tip", "vacuum", "objects")


class Assembler:
    """The latest message of each topic, and the rules above. Not thread-safe: one caller (the executor)."""

    def __init__(self, settle: float = 0.05) -> None:
        self.settle = settle
        self.messages: dict[str, Any] = {}
        self.stamps: dict[str, int] = {}
        self.generation = 0  # changes whenever the objects' stamp does
        self.version = 0  # changes with every message
        self._delivered: int | None = None
        self._pending: tuple[int, float] | None = None  # (stamp, monotonic s it arrived)

    def update(self, topic: str, message: Any, stamp: int, now: float) -> bool:
        """Record a message; True if a complete observation is ready now (then ``delivered()``)."""
        if topic not in TOPICS:
            raise ValueError(f"unknown topic {topic!r}; known: {', '.join(TOPICS)}")
        self.version += 1
        if topic == "objects" and self.stamps.get("objects") != stamp:
            self.generation += 1
        self.messages[topic], self.stamps[topic] = message, stamp
        if topic == "objects" and stamp != self._delivered:
            self._pending = (stamp, now) if self._pending is None or self._pending[0] != stamp else self._pending
        return self.ready(now)

    def ready(self, now: float) -> bool:
        if self._pending is None or len(self.stamps) < len(TOPICS):
            return False
        stamp, since = self._pending
        others = [self.stamps[t] for t in TOPICS if t != "objects"]
        if all(s == stamp for s in others):
            return True
        return all(s >= stamp for s in others) and now - since >= self.settle

    def delivered(self) -> tuple[Any, Any, Any, Any]:
        """Mark the pending observation delivered; its four messages (joints, tip, vacuum, objects)."""
        assert self._pending is not None
        self._delivered, self._pending = self._pending[0], None
        return self.latest()

    def latest(self) -> tuple[Any, Any, Any, Any]:
        return (self.messages["joints"], self.messages["tip"], self.messages["vacuum"], self.messages["objects"])

    @property
    def complete(self) -> bool:
        """Every topic has been heard at least once."""
        return len(self.messages) == len(TOPICS)

    def caught_up(self, stamp: int, exact: bool = False) -> bool:
        if not self.complete:
            return False
        if exact:
            return all(self.stamps[t] == stamp for t in TOPICS)
        return all(self.stamps[t] >= stamp for t in TOPICS)
