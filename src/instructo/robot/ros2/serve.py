"""Run a robot as a ROS 2 node in this process until SIGINT or SIGTERM: ``instructo ros2-twin``.

Shutdown order (else rclpy may abort the process on exit, and Fast DDS leaves shared memory in
/dev/shm): running goals end, the executor stops, the servers and the node are destroyed, the
context shuts down, and only then is the robot closed.
"""

from __future__ import annotations

import logging
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from types import FrameType
from typing import Any

from instructo.robot.interface import Robot
from instructo.robot.ros2.env import normalize_namespace, prepare_environment, require_ros2

__all__ = ["serve_robot", "serve_twin"]

log = logging.getLogger(__name__)


def serve_robot(
    robot: Robot,
    namespace: str,
    *,
    camera_rate: float = 1.0,
    domain_id: int | None = None,
    ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serve ``robot`` under ``namespace`` until SIGINT/SIGTERM (main thread) or ``stop`` is set.
    ``ready(namespace)`` is called once the node serves. The robot stays the caller's to close."""
    require_ros2()
    prepare_environment()
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from instructo.robot.ros2.node import RobotNode

    stop = stop if stop is not None else threading.Event()
    # The robot's own thread (the twin's simulation) holds the GIL in long stretches; every hop of a
    # goal through the executor thread waited up to the default 5 ms switch interval for it.
    sys.setswitchinterval(min(sys.getswitchinterval(), 0.0005))
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    previous: dict[signal.Signals, Any] = {}
    try:
        node = RobotNode(robot, normalize_namespace(namespace), context, camera_rate=camera_rate)

        def on_signal(signum: int, _frame: FrameType | None) -> None:
            log.info("signal %d: shutting down", signum)
            stop.set()

        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                previous[signum] = signal.signal(signum, on_signal)
        if ready is not None:
            ready(node.namespace)
        node.spin(stop)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        context.try_shutdown()


def serve_twin(
    namespace: str = "/panda",
    *,
    scene: str | Path | None = None,
    meshcat: bool = False,
    cache_dir: str | Path | None = None,
    realtime: float | None = None,
    camera_rate: float = 1.0,
    ready: Callable[[str], None] | None = None,
) -> None:
    """Start the Drake twin and serve it under ``namespace`` until SIGINT/SIGTERM. ``cache_dir``: the
    converted Panda model (default ``$INSTRUCTO_CACHE`` or ``~/.cache/instructo``)."""
    require_ros2()
    from instructo.robot.twin import DrakeTwin, TwinConfig

    with DrakeTwin(TwinConfig(scene=scene, cache_dir=cache_dir, realtime_rate=realtime, meshcat=meshcat)) as twin:
        if twin.meshcat_url:
            print(f"3-D view: {twin.meshcat_url}", flush=True)
        serve_robot(twin, namespace, camera_rate=camera_rate, ready=ready)
