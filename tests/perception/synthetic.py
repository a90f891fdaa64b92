"""Synthetic RGB-D frames made with NumPy: boxes on a grey table, ray-cast per pixel (exact depth)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from instructo.geometry import Pose
from instructo.perception import CameraIntrinsics, ObjectModel, RgbdFrame
from instructo.perception.model import pose_matrix

TABLE_RGB = (0.45, 0.42, 0.40)  # grey-brown, unsaturated
INTRINSICS = CameraIntrinsics.from_fov_y(320, 240, np.radians(45.0))


@dataclass(frozen=True)
class Box:
    model: ObjectModel
    pose: Pose
    rgb: tuple[float, float, float] | None = None  # default: the model's color


def look_at(position: tuple[float, float, float], target: tuple[float, float, float]) -> np.ndarray:
    """X_WC (4 x 4) at ``position`` with +z towards ``target``, image upright."""
    z = np.subtract(target, position)
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    X = np.eye(4)
    X[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    X[:3, 3] = position
    return X


CAMERA = look_at((0.85, -0.35, 0.55), (0.45, 0.0, 0.02))


def yaw_pose(x: float, y: float, z: float, yaw_deg: float, tilt_deg: float = 0.0) -> Pose:
    R = Rotation.from_euler("zx", [yaw_deg, tilt_deg], degrees=True)
    qx, qy, qz, qw = R.as_quat()
    return Pose((x, y, z), (qx, qy, qz, qw))


def render(boxes: list[Box], X_WC: np.ndarray = CAMERA, intrinsics: CameraIntrinsics = INTRINSICS) -> RgbdFrame:
    k = intrinsics
    v, u = np.mgrid[0 : k.height, 0 : k.width]
    d_C = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u, dtype=float)], axis=-1).reshape(-1, 3)
    d_W = d_C @ X_WC[:3, :3].T  # t along d_W is the depth z in C
    o_W = X_WC[:3, 3]
    depth = np.full(len(d_W), np.inf)
    color = np.zeros((len(d_W), 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = np.where(d_W[:, 2] < 0, -o_W[2] / d_W[:, 2], np.inf)
    hit = t_table < depth
    depth[hit] = t_table[hit]
    color[hit] = TABLE_RGB
    color[~hit] = (0.75, 0.85, 0.95)  # sky
    for box in boxes:
        R, p_WO = pose_matrix(box.pose)
        p = p_WO + R @ box.model.box_center_O
        h = box.model.half_size
        o_B, d_B = R.T @ (o_W - p), d_W @ R
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-h - o_B) / d_B, (h - o_B) / d_B
        t_near = np.nanmax(np.minimum(t1, t2), axis=1)
        t_far = np.nanmin(np.maximum(t1, t2), axis=1)
        hit = (t_far >= t_near) & (t_near > 0) & (t_near < depth)
        q = o_B + t_near[hit, None] * d_B[hit]
        face = np.argmax(np.abs(q) / h, axis=1)
        shade = np.array([0.9, 0.7, 1.0])[face]
        depth[hit] = t_near[hit]
        color[hit] = np.asarray(box.rgb if box.rgb is not None else box.model.color) * shade[:, None]
    return RgbdFrame(
        color=np.clip(color * 255, 0, 255).astype(np.uint8).reshape(k.height, k.width, 3),
        depth=depth.astype(np.float32).reshape(k.height, k.width),
        intrinsics=k,
        X_WC=X_WC,
    )


def brick(name: str = "red", color: str = "red", height: float = 0.05) -> ObjectModel:
    from instructo.perception import color_rgb

    hx, hz = 0.02, height / 2
    corners = tuple((sx * hx, sy * hx, sz * hz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1))
    return ObjectModel(
        name=name,
        color=color_rgb(color),
        size=(0.04, 0.04, height),
        affordances=((0.0, 0.0, hz), (hx, 0.0, 0.0), (-hx, 0.0, 0.0), (0.0, hx, 0.0), (0.0, -hx, 0.0), (0.0, 0.0, -hz)),
        mesh=corners,
    )
