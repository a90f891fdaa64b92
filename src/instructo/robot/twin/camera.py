"""The fixed workspace camera: an RgbdSensor rendered headless by VTK on EGL (Mesa, no GPU needed).

Nothing is connected to the sensor's output ports, so no image is rendered
while the simulation steps; the twin evaluates the color port when a frame is
asked for, and the color and 32-bit depth ports when camera perception
locates an object; ``Engine.camera_image`` keeps each image with the scene state it shows
and gives it again while nothing has moved. Drake's camera
frame C: +z out of the lens, +x to the image's right, +y down the image; it
centres pixel (u, v) at image coordinates (u + 0.5, v + 0.5), see
``Engine.rgbd``.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from instructo.robot.twin.scene import CameraSpec

__all__ = ["RENDERER", "X_WC_looking_at", "add_workspace_camera"]

RENDERER = "instructo_vtk"


def X_WC_looking_at(position: np.ndarray, target: np.ndarray) -> RigidTransform:
    """The camera pose at ``position`` with +z towards ``target`` and the image upright (W's z up)."""
    z = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-9:  # looking straight down: let the image's right be W's -y
        x = np.array([0.0, -1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), np.asarray(position, dtype=float))  # type: ignore[arg-type]


def add_workspace_camera(builder: DiagramBuilder, scene_graph: SceneGraph, spec: CameraSpec) -> RgbdSensor:
    """Add the VTK renderer (once) and the fixed camera; returns the sensor."""
    if not scene_graph.HasRenderer(RENDERER):
        scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams(backend="EGL")))
    intrinsics = CameraInfo(spec.width, spec.height, spec.fov_y)
    core = RenderCameraCore(RENDERER, intrinsics, ClippingRange(0.05, 5.0), RigidTransform())
    sensor = RgbdSensor(
        scene_graph.world_frame_id(),
        X_WC_looking_at(np.array(spec.position), np.array(spec.target)),
        ColorRenderCamera(core),
        DepthRenderCamera(core, DepthRange(0.06, 4.9)),
    )
    builder.AddSystem(sensor)
    sensor.set_name("workspace_camera")
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor
