"""``CameraPublisher``: RGB-D frames published as a RealSense driver publishes them, for tests and demos.

Under the node's namespace NS, at ``rate`` Hz, one frame of ``source()`` each time:

    camera/color/image_raw                    sensor_msgs/Image rgb8
    camera/aligned_depth_to_color/image_raw   sensor_msgs/Image 16UC1, millimetres, 0 = no reading
    camera/color/camera_info                  sensor_msgs/CameraInfo (K of the color stream, no distortion)
    camera/aligned_depth_to_color/camera_info the same (the depth is aligned to color)

all three images with one stamp, the node's clock (as ``realsense2_camera`` stamps with the host's
clock), frame ``camera_color_optical_frame``. ``instructo camera-publisher`` runs one over the twin's
workspace camera, so ``instructo perception-node`` can be tried (and tested) without a camera.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from instructo.errors import InstructoError
from instructo.perception import RgbdFrame
from instructo.robot.interface import CameraFrame
from instructo.robot.ros2 import convert
from instructo.robot.ros2.spinning import spin_until_stopped

__all__ = ["OPTICAL_FRAME", "CameraPublisher"]

log = logging.getLogger(__name__)

OPTICAL_FRAME = "camera_color_optical_frame"
# realsense2_camera's default image QoS is the system default: reliable, keep last
_IMAGE_QOS = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)


class CameraPublisher:
    """Publishes ``source()``'s frames on RealSense topic names under ``namespace`` at ``rate`` Hz."""

    def __init__(
        self,
        source: Callable[[], RgbdFrame],
        namespace: str,
        context: Context,
        *,
        rate: float = 10.0,
        name: str = "instructo_camera",
    ) -> None:
        if rate <= 0:
            raise ValueError(f"rate must be positive, got {rate}")
        self.source = source
        self.context = context
        self.node = rclpy.create_node(name, namespace=namespace or "/", context=context)
        self.namespace = self.node.get_namespace()
        pub = self.node.create_publisher
        self._color = pub(Image, "camera/color/image_raw", _IMAGE_QOS)
        self._depth = pub(Image, "camera/aligned_depth_to_color/image_raw", _IMAGE_QOS)
        self._color_info = pub(CameraInfo, "camera/color/camera_info", _IMAGE_QOS)
        self._depth_info = pub(CameraInfo, "camera/aligned_depth_to_color/camera_info", _IMAGE_QOS)
        self._closing = threading.Event()
        self.published = 0
        self._timer = self.node.create_timer(1.0 / rate, self.publish)

    def publish(self) -> None:
        """Take one frame from the source and publish it (the timer's callback)."""
        if self._closing.is_set():
            return
        try:
            frame = self.source()
        except InstructoError:
            log.warning("no frame from the source", exc_info=True)
            return
        now = self.node.get_clock().now().nanoseconds * 1e-9
        info = convert.intrinsics_to_camera_info(now, frame.intrinsics, OPTICAL_FRAME)
        try:
            self._color.publish(convert.image_msg(CameraFrame(now, frame.color), OPTICAL_FRAME))
            self._depth.publish(convert.depth_mm_image_msg(now, frame.depth, OPTICAL_FRAME))
            self._color_info.publish(info)
            self._depth_info.publish(info)
        except Exception:  # the node is being destroyed
            log.debug("could not publish a frame", exc_info=True)
            return
        self.published += 1

    def spin(self, stop: threading.Event | None = None) -> None:
        """Publish until ``stop`` is set, ``close()`` is called or the context shuts down."""
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self.node)
        try:
            spin_until_stopped(executor, self._closing, stop, "instructo-camera")
        finally:
            self.node.destroy_timer(self._timer)
            self.node.destroy_node()

    def close(self) -> None:
        self._closing.set()

