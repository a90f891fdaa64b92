"""Run a node in this process until SIGINT or SIGTERM: a robot (``instructo ros2-twin``), the perception
node (``instructo perception-node``) or a camera's frames (``instructo camera-publisher``).

Shutdown order (else rclpy may abort the process on exit, and Fast DDS leaves shared memory in
/dev/shm): running goals end, the executor stops, the servers and the node are destroyed, the
context shuts down, and only then is the robot closed.
"""

from __future__ import annotations

import logging
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial.transform import Rotation

from instructo.robot.interface import Robot
from instructo.robot.ros2.env import normalize_namespace, prepare_environment, require_ros2

if TYPE_CHECKING:
    from instructo.perception import RgbdFrame, StereoDepthNoise
    from instructo.robot.ros2.perceiver import CameraPerceiver
    from instructo.robot.ros2.perception_node import CameraTopics

__all__ = ["perceiver_for_scene", "serve_camera", "serve_perception", "serve_robot", "serve_twin"]

log = logging.getLogger(__name__)


def serve_robot(
    robot: Robot,
    namespace: str,
    *,
    camera_rate: float = 1.0,
    locate: bool = True,
    domain_id: int | None = None,
    ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serve ``robot`` under ``namespace`` until SIGINT/SIGTERM (main thread) or ``stop`` is set.
    ``ready(namespace)`` is called once the node serves. ``locate``: serve NS/locate (off when
    ``instructo perception-node`` serves it). The robot stays the caller's to close."""
    # The robot's own thread (the twin's simulation) holds the GIL in long stretches; every hop of a
    # goal through the executor thread waited up to the default 5 ms switch interval for it.
    sys.setswitchinterval(min(sys.getswitchinterval(), 0.0005))

    def make(context: Any) -> Any:
        from instructo.robot.ros2.node import RobotNode

        return RobotNode(robot, normalize_namespace(namespace), context, camera_rate=camera_rate, locate=locate)

    _serve(make, domain_id, ready, stop)


def serve_perception(
    perceiver: CameraPerceiver,
    X_WC: Any,
    namespace: str,
    *,
    topics: CameraTopics | None = None,
    frames: int = 1,
    frame_timeout: float = 3.0,
    depth_noise: StereoDepthNoise | None = None,
    publish_objects: bool = True,
    domain_id: int | None = None,
    ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serve NS/locate (and NS/objects) from a camera's topics until SIGINT/SIGTERM or ``stop``:
    ``instructo perception-node``. X_WC: the camera's pose in W (4 x 4)."""

    def make(context: Any) -> Any:
        from instructo.robot.ros2.perception_node import PerceptionNode

        return PerceptionNode(
            perceiver,
            X_WC,
            normalize_namespace(namespace),
            context,
            topics=topics,
            frames=frames,
            frame_timeout=frame_timeout,
            depth_noise=depth_noise,
            publish_objects=publish_objects,
        )

    _serve(make, domain_id, ready, stop)


def serve_camera(
    source: Callable[[], RgbdFrame],
    namespace: str,
    *,
    rate: float = 10.0,
    domain_id: int | None = None,
    ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Publish ``source()``'s frames on RealSense topic names until SIGINT/SIGTERM or ``stop``:
    ``instructo camera-publisher``."""

    def make(context: Any) -> Any:
        from instructo.robot.ros2.camera_publisher import CameraPublisher

        return CameraPublisher(source, normalize_namespace(namespace), context, rate=rate)

    _serve(make, domain_id, ready, stop)


def _serve(
    make: Callable[[Any], Any],
    domain_id: int | None,
    ready: Callable[[str], None] | None,
    stop: threading.Event | None,
) -> None:
    """One node (``make(context)``: anything with ``namespace`` and ``spin(stop)``) in a context of its own,
    until SIGINT/SIGTERM (when called on the main thread) or ``stop``; then the context shuts down."""
    require_ros2()
    prepare_environment()
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    stop = stop if stop is not None else threading.Event()
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    previous: dict[signal.Signals, Any] = {}
    try:
        node = make(context)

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
    locate: bool = True,
    ready: Callable[[str], None] | None = None,
) -> None:
    """Start the Drake twin and serve it under ``namespace`` until SIGINT/SIGTERM. ``cache_dir``: the
    converted Panda model (default ``$INSTRUCTO_CACHE`` or ``~/.cache/instructo``)."""
    require_ros2()
    from instructo.robot.twin import DrakeTwin, TwinConfig

    with DrakeTwin(TwinConfig(scene=scene, cache_dir=cache_dir, realtime_rate=realtime, meshcat=meshcat)) as twin:
        if twin.meshcat_url:
            print(f"3-D view: {twin.meshcat_url}", flush=True)
        serve_robot(twin, namespace, camera_rate=camera_rate, locate=locate, ready=ready)


def perceiver_for_scene(
    scene: str | Path | None, objects: Sequence[Any] | None = None, calibration: str | Path | None = None
) -> tuple[CameraPerceiver, np.ndarray]:
    """The perception node's objects and camera pose X_WC (4 x 4) from a scene file (a path, a shipped
    cell's name, or None: the paper's scene): the objects to look for are the scene's movable ones (by
    their marker when they carry one), or ``objects`` (the graph's ``ObjectRecord``\\ s, Table I) when
    given; its fixtures answer with their pose in the scene. X_WC: the ``calibration`` file's (written
    by ``instructo calibrate-camera``), else the one the scene's camera entry names, else where that
    entry puts the camera (position, target)."""
    from instructo.geometry import Pose
    from instructo.perception import ObjectModel
    from instructo.robot.calibration import read_calibration
    from instructo.robot.ros2.perceiver import CameraPerceiver, Fixture
    from instructo.robot.twin.camera import X_WC_looking_at
    from instructo.robot.twin.scene import load_scene

    cell = load_scene(scene)
    if objects is None:
        models = [ObjectModel.from_attributes(o.object_spec) for o in cell.bricks]
    else:
        models = [ObjectModel.from_attributes(o) for o in objects if not getattr(o, "fixed", False)]
    looked_for = {m.name for m in models}
    markers = {o.name: o.marker for o in cell.bricks if o.marker is not None and o.name in looked_for}
    fixtures = {f.name: Fixture(ObjectModel.from_attributes(f.object_spec), f.initial_pose) for f in cell.fixtures}
    camera = cell.camera
    X_WC: Pose = (
        read_calibration(Path(calibration)).X_WC
        if calibration is not None
        else camera.calibrated
        or Pose.from_rigid_transform(X_WC_looking_at(np.array(camera.position), np.array(camera.target)))
    )
    R, p = Rotation.from_quat(X_WC.orientation).as_matrix(), np.asarray(X_WC.translation)
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = R, p
    return CameraPerceiver(models, fixtures, markers=markers), matrix
