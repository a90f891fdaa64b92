"""Markers and the calibration board in the twin: textured plates the camera renders, made at first use.

    MarkerSpec --cv2.aruco--> PNG --> <cache>/markers/<dictionary>-<id>.obj + .mtl (map_Kd) + .png
    a plate on the object's face (visual only: illustration and perception roles, no collision)

The plate is a unit square (scaled to the marker's side with its white margin) whose texture
coordinates put the image's top edge along the marker frame M's +y; RenderEngineVtk applies the
OBJ's own material (``map_Kd``). The board's plate lies in its frame B (OpenCV's: y down the print,
the print facing -z). Files are written once per marker or board, atomically (several twins may start
at once), into the cache folder (``TwinConfig.cache_dir``), never into the repository.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import cv2
import numpy as np
from pydrake.geometry import GeometryInstance, IllustrationProperties, Mesh, PerceptionProperties
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RigidBody

from instructo.perception.calibration import BoardSpec, board_image
from instructo.perception.markers import MarkerSpec, marker_image
from instructo.robot.twin.scene_objects import SceneObject

__all__ = ["add_board", "add_marker", "board_mesh", "marker_mesh"]


def _write_once(path: Path, data: bytes) -> None:
    if path.exists():
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, staging = tempfile.mkstemp(prefix=f".{path.name}-", dir=path.parent)
    with os.fdopen(fd, "wb") as out:
        out.write(data)
    os.replace(staging, path)


def _png(image: np.ndarray) -> bytes:
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise RuntimeError("OpenCV could not encode a marker image as PNG")
    return bytes(encoded.tobytes())


def _textured_quad(path: Path, image: np.ndarray, corners: np.ndarray, normal: tuple[float, float, float]) -> Path:
    """An OBJ quad (corners: bottom-left, bottom-right, top-right, top-left of the image, 4 x 3) with the
    image as its diffuse map; returns the OBJ's path."""
    stem = path.stem
    _write_once(path.with_suffix(".png"), _png(image))
    _write_once(path.with_suffix(".mtl"), f"newmtl {stem}\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nmap_Kd {stem}.png\n".encode())
    vertices = "".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in corners)
    obj = (
        f"mtllib {stem}.mtl\n{vertices}vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn {normal[0]} {normal[1]} {normal[2]}\n"
        f"usemtl {stem}\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    _write_once(path, obj.encode())
    return path


def marker_mesh(cache_dir: Path, marker: MarkerSpec) -> Path:
    """The marker's plate as a unit square in M (centred, facing +z), textured; made once."""
    path = cache_dir / "markers" / f"{marker.dictionary}-{marker.id}.obj"
    h = 0.5
    corners = np.array([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]])
    return _textured_quad(path, marker_image(marker.dictionary, marker.id), corners, (0.0, 0.0, 1.0))


def board_mesh(cache_dir: Path, board: BoardSpec) -> Path:
    """The board's plate in B (its margin included, the print facing -z), textured; made once."""
    key = hashlib.sha256(repr(board).encode()).hexdigest()[:12]
    path = cache_dir / "markers" / f"board-{key}.obj"
    w, h = board.extent
    m = board.margin
    image = board_image(board)
    # The image's bottom-left is B's (-m, h + m) (y runs down the print); top-left is (-m, -m).
    corners = np.array([[-m, h + m, 0.0], [w + m, h + m, 0.0], [w + m, -m, 0.0], [-m, -m, 0.0]])
    return _textured_quad(path, image, corners, (0.0, 0.0, -1.0))


def _register(plant: MultibodyPlant, body: RigidBody, X_BG: RigidTransform, mesh: Mesh, name: str) -> None:
    instance = GeometryInstance(X_BG, mesh, name)
    instance.set_illustration_properties(IllustrationProperties())  # the OBJ's own material (map_Kd)
    instance.set_perception_properties(PerceptionProperties())
    plant.RegisterVisualGeometry(body, instance)


def add_marker(plant: MultibodyPlant, body: RigidBody, obj: SceneObject, cache_dir: Path) -> None:
    """Draw ``obj``'s marker on its face (a visual plate on ``body``; nothing for contact)."""
    marker = obj.marker
    assert marker is not None
    X_OM = RigidTransform(marker.X_OM(obj.size, obj.centroid))  # type: ignore[arg-type]
    mesh = Mesh(marker_mesh(cache_dir, marker), marker.plate_size)
    _register(plant, body, X_OM, mesh, f"{obj.name}_marker")


def add_board(
    plant: MultibodyPlant, body: RigidBody, X_BodyBoard: RigidTransform, board: BoardSpec, cache_dir: Path
) -> None:
    """Mount the calibration board on ``body`` (the hand) at ``X_BodyBoard``."""
    _register(plant, body, X_BodyBoard, Mesh(board_mesh(cache_dir, board)), "calibration_board")
