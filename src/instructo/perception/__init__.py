"""Perception from the fixed workspace camera: an object's pose from one color + depth frame.

    from instructo.perception import CameraIntrinsics, ObjectModel, RgbdFrame, locate
    frame = RgbdFrame(color, depth, CameraIntrinsics(640, 480, fx, fy, cx, cy), X_WC)
    estimate = locate(frame, ObjectModel.from_attributes(object_record))
    estimate.pose, estimate.key_point, estimate.yaw, estimate.residual

Inputs (``frame``): ``color`` H x W x 3 uint8 RGB and ``depth`` H x W float32 metres (z in the camera
frame, 0/NaN/inf for no reading), registered to each other; pinhole ``CameraIntrinsics``; ``X_WC``
the camera's pose in the world (4 x 4). Camera frame C: +z out of the lens, +x right, +y down.
The object (``ObjectModel``): its color (RGB, or from the graph's color name), its shape (box or
cylinder), size, mesh points and affordances in its own frame O, as the graph's Object node stores
them. Optionally the objects that look like it and where each was last seen (``last_seen``, from
the graph): the camera tells them apart by it, and a cylinder (whose yaw it cannot see) keeps its yaw.

Output: an ``Estimate`` (pose X_WO, affordances and key point in W, yaw, tilt, residual, visible
fraction, confidence), or an ``instructo.errors.PerceptionError`` whose ``kind`` is ``not_visible``,
``occluded``, ``ambiguous`` or ``bad_fit``.

A leaf: it imports only ``instructo.errors`` and ``instructo.geometry``, so it runs without the
robot interface; the twin turns an ``Estimate`` into the interface's ``PerceivedObject``
(``instructo.robot.twin.perception``).

Modules: ``frame`` (the inputs), ``model`` (the object and its key point), ``segmentation`` (color
mask and regions), ``backprojection`` (pixels to points), ``box_fit`` (the box's pose from points),
``cylinder_fit`` (a cylinder's axis and top disc from points), ``assignment`` (objects of one colour and
shape told apart by where each was last seen), ``locate`` (the whole estimator and its checks),
``overlay`` (a picture of what it saw).
"""

from instructo.perception.box_fit import BoxFit, fit_box
from instructo.perception.cylinder_fit import CylinderFit, fit_cylinder
from instructo.perception.depth_noise import StereoDepthNoise
from instructo.perception.frame import CameraIntrinsics, RgbdFrame
from instructo.perception.locate import Estimate, LocateParams, locate
from instructo.perception.model import NAMED_COLORS, ObjectModel, color_rgb, key_point
from instructo.perception.segmentation import ColorWindow
from instructo.perception.temporal import average_frames

__all__ = [
    "NAMED_COLORS",
    "BoxFit",
    "CameraIntrinsics",
    "ColorWindow",
    "CylinderFit",
    "Estimate",
    "LocateParams",
    "ObjectModel",
    "RgbdFrame",
    "StereoDepthNoise",
    "average_frames",
    "color_rgb",
    "fit_box",
    "fit_cylinder",
    "key_point",
    "locate",
]
