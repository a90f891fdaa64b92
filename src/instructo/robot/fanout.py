"""``ObservationFanOut``: every Observation a robot publishes, to every subscriber, from a thread of its own.

    producer thread ── publish(obs) ─► outbox ─► delivery thread ─► callback(obs) for each subscriber
    any thread ─────── subscribe(cb) / unsubscribe() ─► subscribers (under the fan-out's lock)

Shared by the robots that implement ``Robot.subscribe`` (the Drake twin, ``Ros2Robot``): a slow or
failing subscriber never stalls the producer (the simulation thread, the ROS executor), and one that
raises is logged and skipped. Observations are delivered in the order they were published.
"""

from __future__ import annotations

import itertools
import logging
import queue
import threading
from collections.abc import Callable

from instructo.robot.interface import Observation

__all__ = ["ObservationFanOut"]

log = logging.getLogger(__name__)


class ObservationFanOut:
    """Subscribers and the delivery thread ``name``; ``start()`` it once its robot is up, ``close()`` at the end.

    Its lock guards only the subscribers; the outbox is a thread-safe queue."""

    def __init__(self, name: str) -> None:
        self._lock = threading.Lock()
        self._subscribers: dict[int, Callable[[Observation], None]] = {}
        self._ids = itertools.count(1)
        self._outbox: queue.SimpleQueue[Observation | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._deliver, name=name, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def subscribe(self, callback: Callable[[Observation], None]) -> Callable[[], None]:
        """Call ``callback(observation)`` for each one published from now on; returns the unsubscribe."""
        with self._lock:
            key = next(self._ids)
            self._subscribers[key] = callback

        def unsubscribe() -> None:
            with self._lock:
                self._subscribers.pop(key, None)

        return unsubscribe

    def publish(self, observation: Observation) -> None:
        """Queue ``observation`` for the subscribers; returns at once (any thread)."""
        self._outbox.put(observation)

    def close(self, timeout: float | None = None) -> None:
        """Deliver what is queued, then end the delivery thread (waiting up to ``timeout`` s; None: for ever)."""
        self._outbox.put(None)
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _deliver(self) -> None:
        while True:
            observation = self._outbox.get()
            if observation is None:
                return
            with self._lock:
                callbacks = list(self._subscribers.values())
            for callback in callbacks:
                try:
                    callback(observation)
                except Exception:
                    log.exception("an observation subscriber failed")
