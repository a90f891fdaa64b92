"""``StateTopics``: the four state topics of one robot, the Observation they make, and the results that wait for them.

    spin thread ── update(topic, msg) ─► Assembler ─► a complete observation ─► (the caller publishes it)
    spin thread ── when_caught_up(stamp, finish) ─► finish() now, or once every topic reaches stamp
    spin thread ── sweep(now) after each message ─► the results it caught up
    spin thread ── late(now), sweep(now) (the watch timer) ─► settled observations, expired results
    any thread ─── observation(), clock(), wait_observation(), wait_caught_up() (under the same lock)

A goal's result carries the robot-clock stamp of the state it speaks of; its handle completes only
once every state topic has caught up with that stamp (or after ``fresh_timeout``), so that a
post-condition read just after the result sees that state. No ROS here: messages are opaque and
``build`` turns the latest four (joints, tip, vacuum, objects) into an Observation.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from instructo.robot.interface import AgentSpec, Observation
from instructo.robot.ros2.assembly import Assembler

__all__ = ["BuildObservation", "StateTopics"]

log = logging.getLogger(__name__)

# (joints, tip, vacuum, objects, agent, wall time s) -> Observation; ValueError for a bad message
BuildObservation = Callable[[Any, Any, Any, Any, AgentSpec, float], Observation]


@dataclass(frozen=True)
class _Waiting:
    """A result held back until the topics reach ``stamp`` (ns) or the monotonic ``deadline`` (s) passes."""

    finish: Callable[[], None]
    stamp: int
    deadline: float


class StateTopics:
    """The latest state messages and what depends on them, under one Condition of their own.

    ``finish`` callbacks run outside the lock, on the thread that found them due (the spin thread)."""

    def __init__(self, namespace: str, build: BuildObservation, fresh_timeout: float) -> None:
        self.namespace = namespace
        self.fresh_timeout = fresh_timeout
        self._build = build
        self._cv = threading.Condition()
        self._assembler = Assembler()
        self._agent = AgentSpec("unknown", ())  # the robot's, once described: its joint order
        self._observation: Observation | None = None  # built from the latest messages
        self._version = -1  # the assembler's version it was built from
        self._waiting: list[_Waiting] = []

    def set_agent(self, agent: AgentSpec) -> None:
        """Build observations with ``agent``'s joint order from now on."""
        with self._cv:
            self._agent = agent
            self._version = -1

    # --- the spin thread ---------------------------------------------------------------

    def update(self, topic: str, message: Any, stamp: int, now: float) -> Observation | None:
        """Record a message (``stamp`` in ns, ``now`` monotonic s); the observation it completes, if any."""
        with self._cv:
            ready = self._assembler.update(topic, message, stamp, now)
            observation = self._deliver() if ready else None
            self._cv.notify_all()
        return observation

    def late(self, now: float) -> Observation | None:
        """An observation completed by time alone (topics with clocks of their own, once settled)."""
        with self._cv:
            return self._deliver() if self._assembler.ready(now) else None

    def when_caught_up(self, stamp: int, finish: Callable[[], None]) -> None:
        """Call ``finish()`` once every topic is at ``stamp`` (ns) or newer, or after ``fresh_timeout``."""
        with self._cv:
            if not self._assembler.caught_up(stamp):
                self._waiting.append(_Waiting(finish, stamp, time.monotonic() + self.fresh_timeout))
                return
        finish()

    def sweep(self, now: float) -> None:
        """Finish the results whose topics have caught up or whose time is up: after every state message
        (the one that catches a result up finishes it at once) and on the watch timer (timeouts)."""
        with self._cv:
            if not self._waiting:
                return
            due: list[_Waiting] = []
            keep: list[_Waiting] = []
            for waiting in self._waiting:
                (due if now >= waiting.deadline or self._assembler.caught_up(waiting.stamp) else keep).append(waiting)
            self._waiting = keep
        for waiting in due:
            waiting.finish()

    # --- any thread --------------------------------------------------------------------

    def observation(self) -> Observation | None:
        """The Observation of the latest messages; None until every topic has been heard."""
        with self._cv:
            return self._observation_now()

    def wait_observation(self, deadline: float) -> Observation | None:
        """The first observation, waiting until the monotonic ``deadline`` (s); None if none came."""
        with self._cv:
            while (observation := self._observation_now()) is None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._cv.wait(remaining)
            return observation

    def wait_caught_up(self, stamp: int, deadline: float) -> bool:
        """Wait until every topic carries exactly ``stamp`` (ns: after a restore the robot clock goes back),
        up to the monotonic ``deadline``; False if they did not."""
        with self._cv:
            while not self._assembler.caught_up(stamp, exact=True):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cv.wait(remaining)
            return True

    def clock(self) -> tuple[int, float]:
        """(generation, robot time s) of the latest objects message; the generation changes with its stamp."""
        with self._cv:
            return self._assembler.generation, self._assembler.stamps.get("objects", 0) * 1e-9

    # --- lock held ---------------------------------------------------------------------

    def _deliver(self) -> Observation | None:
        self._assembler.delivered()
        return self._observation_now()

    def _observation_now(self) -> Observation | None:
        """Built once per set of messages."""
        assembler = self._assembler
        if not assembler.complete:
            return None
        if assembler.version != self._version:
            self._version = assembler.version
            try:
                self._observation = self._build(*assembler.latest(), self._agent, time.time())
            except ValueError:
                log.warning("a bad observation from %s", self.namespace, exc_info=True)
        return self._observation
