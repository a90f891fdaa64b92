"""Spinning a node's executor on a thread of its own until it is told to stop: the life of the
perception node and the camera publisher (nothing here imports rclpy)."""

from __future__ import annotations

import logging
import threading
from typing import Any

__all__ = ["spin_until_stopped"]

log = logging.getLogger(__name__)


def spin_until_stopped(executor: Any, closing: threading.Event, stop: threading.Event | None, name: str) -> None:
    """Spin ``executor`` on a thread named ``name`` until ``closing`` or ``stop`` is set or the context
    shuts down; then set ``closing``, shut the executor down and join its thread (the caller destroys
    its node)."""
    thread = threading.Thread(target=_spin, args=(executor,), name=name, daemon=True)
    thread.start()
    try:
        while thread.is_alive() and not closing.is_set() and not (stop is not None and stop.is_set()):
            thread.join(0.2)
    finally:
        closing.set()
        executor.shutdown(timeout_sec=2.0)
        thread.join(2.0)


def _spin(executor: Any) -> None:
    try:
        executor.spin()
    except Exception:  # the context shut down under us
        log.debug("the executor stopped", exc_info=True)
