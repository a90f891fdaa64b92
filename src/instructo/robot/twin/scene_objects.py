"""A scene's objects: boxes, cylinders and meshes, movable or fixed, with named places and affordances.

    scene file entry --parse_object / parse_brick--> SceneObject --object_spec--> ObjectSpec (Table I)
    shape: mesh --trimesh (OBJ, STL, GLB)--> watertight? scaled --> hull vertices, OBJ text for Drake

Frames and units (SI: m, rad, kg): an object's frame O rests upright on the table at ``position_xy``,
turned about W's z by its yaw. A box's and a cylinder's O is at its centre (a cylinder's axis along
O's z); a mesh's O is the mesh file's own frame, scaled, with the mesh resting on the table (its
lowest point at z = 0). ``size`` is the object's bounding box along O's axes, ``centroid`` that
box's centre in O (zero for boxes and cylinders). ``places`` and ``affordances`` are points in O.

Every field is checked here, with a message that names the object and the field and says what is
allowed (``ObjectError``; the loader adds the file's name).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from instructo.geometry import Pose, Vector3
from instructo.perception import NAMED_COLORS
from instructo.perception.markers import FACES, MARKER_DICTIONARIES, MarkerSpec, dictionary
from instructo.robot.interface import ObjectSpec

__all__ = [
    "BRICK_KEYS",
    "DEFAULT_DENSITY",
    "SHAPES",
    "MeshData",
    "ObjectError",
    "SceneObject",
    "footprints_overlap",
    "parse_brick",
    "parse_object",
]

RGBA = tuple[float, float, float, float]

SHAPES = ("box", "cylinder", "mesh")
#: The keys every ``objects:`` entry may have, and those of each shape.
COMMON_KEYS = (
    "name", "shape", "color", "rgba", "position_xy", "yaw_deg", "yaw", "fixed", "places", "affordances", "mass",
    "density", "marker",
)  # fmt: skip
#: The keys of an object's ``marker:`` (see ``instructo.perception.markers``).
MARKER_KEYS = ("dictionary", "id", "size", "face")
SHAPE_KEYS: Mapping[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "height"),
    "mesh": ("mesh", "scale"),
}
#: A ``bricks:`` entry: the paper's box, with Table I's ten affordances and a mass of 0.1 kg unless given.
BRICK_KEYS = ("name", "color", "rgba", "size", "position_xy", "yaw_deg", "yaw", "mass")
DEFAULT_DENSITY = 1000.0  # kg/m^3: an object's mass when neither mass nor density is given (about a plastic)
MESH_SUFFIXES = (".obj", ".stl", ".glb")
_RIM_POINTS = 16  # points on each of a cylinder's two rims (its surface points)


class ObjectError(ValueError):
    """An object entry of a scene file is wrong; the message names the object and the field."""


@dataclass(frozen=True)
class MeshData:
    """A mesh object's geometry, loaded and checked: in O (scaled), as OBJ text for the twin."""

    source: Path  # the file the scene names
    scale: float
    obj: str = field(repr=False)  # the scaled mesh in O, OBJ text (what the camera sees)
    hull_obj: str = field(repr=False)  # its convex hull, OBJ text (what contact uses)
    hull: tuple[Vector3, ...] = field(repr=False)  # the hull's vertices in O, m
    volume: float = 0.0  # m^3
    top_centre: Vector3 = (0.0, 0.0, 0.0)  # centre of the upward faces at the top, in O
    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 3)), repr=False, compare=False)  # in O


@dataclass(frozen=True)
class SceneObject:
    """One object of a scene, resting upright on the table at ``position_xy`` (see the module's frames)."""

    name: str
    color: str  # a name for people and English
    rgba: RGBA  # the object's own colour: what the twin draws and the camera looks for
    size: Vector3  # bounding box along O's axes, m
    position_xy: tuple[float, float]  # m, in W
    yaw: float = 0.0  # rad about W's z
    mass: float = 0.1  # kg
    shape: str = "box"
    fixed: bool = False  # a fixture: welded to the table, never moved
    places: tuple[tuple[str, Vector3], ...] = ()  # named points in O, m
    affordances: tuple[Vector3, ...] = ()  # in O, m; () the shape's default (see ``object_spec``)
    centroid: Vector3 = (0.0, 0.0, 0.0)  # the bounding box's centre in O
    mesh_data: MeshData | None = None
    brick: bool = False  # from a ``bricks:`` entry: Table I's ten affordances by default
    marker: MarkerSpec | None = None  # a fiducial marker on a face: the camera locates the object by it

    @property
    def radius(self) -> float:
        """A cylinder's radius, m (half the bounding box's x extent for any shape)."""
        return self.size[0] / 2.0

    @property
    def height(self) -> float:
        return self.size[2]

    @property
    def initial_pose(self) -> Pose:
        """X_WO at the start: resting on the table (the bounding box's bottom at z = 0)."""
        half = self.yaw / 2.0
        x, y = self.position_xy
        z = self.size[2] / 2.0 - self.centroid[2]
        return Pose((x, y, z), (0.0, 0.0, math.sin(half), math.cos(half)))

    def place(self, name: str) -> Vector3:
        for place, point in self.places:
            if place == name:
                return point
        known = ", ".join(p for p, _ in self.places) or "none"
        raise KeyError(f"object {self.name!r} has no place {name!r}; its places: {known}")

    @property
    def surface_points(self) -> tuple[Vector3, ...]:
        """Points on the surface in O spanning the bounding box: a box's corners, a cylinder's rims, a
        mesh's hull vertices."""
        cx, cy, cz = self.centroid
        hx, hy, hz = (s / 2.0 for s in self.size)
        if self.shape == "cylinder":
            angles = [2.0 * math.pi * k / _RIM_POINTS for k in range(_RIM_POINTS)]
            return tuple((cx + hx * math.cos(a), cy + hx * math.sin(a), cz + z) for z in (hz, -hz) for a in angles)
        if self.shape == "mesh" and self.mesh_data is not None:
            return self.mesh_data.hull
        return tuple(
            (cx + sx * hx, cy + sy * hy, cz + sz * hz) for sz, sx, sy in itertools.product((1.0, -1.0), repeat=3)
        )

    def default_affordances(self) -> tuple[Vector3, ...]:
        """A brick's Table I points; any other object's top-face centre."""
        cx, cy, cz = self.centroid
        hx, hy, hz = (s / 2.0 for s in self.size)
        if self.brick:
            return (
                (0.0, 0.0, hz),  # top-face centre: the key point when upright
                (hx, 0.0, 0.0),  # side-face centres
                (-hx, 0.0, 0.0),
                (0.0, hy, 0.0),
                (0.0, -hy, 0.0),
                (hx, hy, 0.0),  # midpoints of the vertical edges (Table I's [0.02, 0.02, 0])
                (-hx, hy, 0.0),
                (-hx, -hy, 0.0),
                (hx, -hy, 0.0),
                (0.0, 0.0, -hz),  # bottom-face centre: the key point when upside down
            )
        if self.shape == "mesh" and self.mesh_data is not None:
            return (self.mesh_data.top_centre,)
        return ((cx, cy, cz + hz),)

    @property
    def object_spec(self) -> ObjectSpec:
        """The paper's Table I attributes, in the object's own frame O."""
        return ObjectSpec(
            name=self.name,
            color=self.color,
            size=self.size,
            centroid=self.centroid,
            affordances=self.affordances or self.default_affordances(),
            mesh=self.surface_points,
            mass=self.mass,
            shape=self.shape,
            rgba=self.rgba,
            fixed=self.fixed,
            places=self.places,
        )

    def footprint(self) -> np.ndarray:
        """The object's outline on the table in W (N x 2, counter-clockwise, convex): its bounding
        box's, or a polygon around a cylinder's circle."""
        cx, cy, _ = self.centroid
        hx, hy, _ = (s / 2.0 for s in self.size)
        if self.shape == "cylinder":
            n = 24
            r = hx / math.cos(math.pi / n)  # circumscribed
            local = np.array([[r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n)] for k in range(n)])
        else:
            local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        local = local + np.array([cx, cy])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.asarray(local @ np.array([[c, s], [-s, c]]) + np.asarray(self.position_xy))


def footprints_overlap(a: SceneObject, b: SceneObject) -> bool:
    """Do the two objects' outlines on the table intersect (separating-axis test on convex polygons)?"""
    pa, pb = a.footprint(), b.footprint()
    for poly in (pa, pb):
        edges = np.roll(poly, -1, axis=0) - poly
        for ex, ey in edges:
            axis = np.array([-ey, ex])
            ra, rb = pa @ axis, pb @ axis
            if ra.max() <= rb.min() + 1e-12 or rb.max() <= ra.min() + 1e-12:
                return False
    return True


# --- parsing -------------------------------------------------------------------------------------


class _Entry:
    """One entry's mapping, read field by field; every error names the object and the field."""

    def __init__(self, data: Any, index: int, section: str) -> None:
        if not isinstance(data, Mapping):
            raise ObjectError(f"{section} entry {index + 1} must be a mapping of fields, got {data!r}")
        self.data = data
        name = data.get("name")
        if not isinstance(name, str) or not name.strip():
            raise ObjectError(f"{section} entry {index + 1}: field name must be a non-empty string, got {name!r}")
        if "." in name or name != name.strip():
            raise ObjectError(
                f"object {name!r}: field name may not contain '.' or spaces at its ends ('.' names places)"
            )
        self.name = name

    def error(self, key: str, message: str) -> ObjectError:
        return ObjectError(f"object {self.name!r}, field {key}: {message}")

    def check_keys(self, allowed: Sequence[str], what: str) -> None:
        unknown = [k for k in self.data if k not in allowed]
        if unknown:
            raise ObjectError(
                f"object {self.name!r}: unknown field {', '.join(map(repr, unknown))} for {what}; "
                f"allowed: {', '.join(allowed)}"
            )

    def required(self, key: str, hint: str) -> Any:
        if key not in self.data:
            raise self.error(key, f"missing; give {hint}")
        return self.data[key]

    def number(self, key: str, value: Any, *, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.error(key, f"must be a number, got {value!r}")
        if positive and not value > 0:
            raise self.error(key, f"must be positive, got {value!r}")
        return float(value)

    def numbers(self, key: str, value: Any, n: int, *, positive: bool = False, unit: str = "m") -> tuple[float, ...]:
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != n:
            raise self.error(key, f"must be a list of {n} numbers ({unit}), got {value!r}")
        return tuple(self.number(key, v, positive=positive) for v in value)

    def point(self, key: str, value: Any) -> Vector3:
        x, y, z = self.numbers(key, value, 3)
        return (x, y, z)

    def rgba(self) -> RGBA:
        value = self.required("rgba", "the object's colour as [r, g, b, a], each 0..1 (what the camera looks for)")
        r, g, b, a = self.numbers("rgba", value, 4, unit="0..1")
        if not all(0.0 <= c <= 1.0 for c in (r, g, b, a)):
            raise self.error("rgba", f"each of r, g, b, a must be from 0 to 1, got {list(value)}")
        return (r, g, b, a)

    def color(self, rgba: RGBA) -> str:
        value = self.data.get("color")
        if value is None:
            return color_name(rgba)
        if not isinstance(value, str) or not value.strip():
            raise self.error("color", f"must be a colour's name for people (red, ...), got {value!r}")
        return value.strip()

    def xy(self) -> tuple[float, float]:
        x, y = self.numbers("position_xy", self.required("position_xy", "[x, y] on the table (m, in W)"), 2)
        return (x, y)

    def yaw(self) -> float:
        """The turn about W's z in rad, from ``yaw_deg`` (degrees) or ``yaw`` (rad)."""
        if "yaw_deg" in self.data and "yaw" in self.data:
            raise self.error("yaw_deg", "give yaw_deg (degrees) or yaw (radians), not both")
        if "yaw_deg" not in self.data:
            return self.number("yaw", self.data.get("yaw", 0.0))
        value = self.data["yaw_deg"]
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.error("yaw_deg", f"must be a number of degrees, got {value!r}")
        if not -360.0 <= value <= 360.0:
            raise self.error("yaw_deg", f"must be from -360 to 360 degrees, got {value}")
        return math.radians(float(value))

    def flag(self, key: str) -> bool:
        value = self.data.get(key, False)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {value!r}")
        return value

    def places(self) -> tuple[tuple[str, Vector3], ...]:
        value = self.data.get("places") or {}
        if not isinstance(value, Mapping):
            raise self.error(
                "places", f"must map place names to points [x, y, z] in the object's frame (m), got {value!r}"
            )
        places = []
        for place, point in value.items():
            if not isinstance(place, str) or not place.strip() or "." in place or " " in place:
                raise self.error("places", f"a place's name must be a word without '.' or spaces, got {place!r}")
            places.append((place, self.point(f"places.{place}", point)))
        return tuple(places)

    def affordances(self) -> tuple[Vector3, ...]:
        value = self.data.get("affordances")
        if value is None:
            return ()
        if not isinstance(value, Sequence) or isinstance(value, str) or not value:
            raise self.error(
                "affordances", f"must be a non-empty list of points [x, y, z] in the object's frame (m), got {value!r}"
            )
        return tuple(self.point("affordances", p) for p in value)

    def marker(self, shape: str, size: Vector3, centroid: Vector3, mesh: MeshData | None) -> MarkerSpec | None:
        """The ``marker:`` mapping, checked: a known dictionary, an id it has, a size that fits the face
        with its white margin (on a mesh, a flat part of that face)."""
        value = self.data.get("marker")
        if value is None:
            return None
        example = "{dictionary: DICT_APRILTAG_36h11, id: 3, size: 0.03, face: top}"
        if not isinstance(value, Mapping):
            raise self.error("marker", f"must be a mapping like {example}, got {value!r}")
        unknown = [k for k in value if k not in MARKER_KEYS]
        if unknown:
            raise self.error(
                "marker", f"unknown key {', '.join(map(repr, unknown))}; allowed: {', '.join(MARKER_KEYS)}"
            )
        name = value.get("dictionary")
        if name is None:
            raise self.error("marker.dictionary", f"missing; give one of OpenCV's: {', '.join(MARKER_DICTIONARIES)}")
        if not isinstance(name, str) or (
            name not in MARKER_DICTIONARIES and name.replace("H", "h") not in MARKER_DICTIONARIES
        ):
            raise self.error(
                "marker.dictionary", f"unknown dictionary {name!r}; allowed: {', '.join(MARKER_DICTIONARIES)}"
            )
        count = int(dictionary(name).bytesList.shape[0])
        marker_id = value.get("id")
        if isinstance(marker_id, bool) or not isinstance(marker_id, int) or not 0 <= marker_id < count:
            raise self.error(
                "marker.id",
                f"must be a whole number from 0 to {count - 1} ({name} has {count} markers), got {marker_id!r}",
            )
        if "size" not in value:
            raise self.error("marker.size", "missing; give the marker's side (m, the black square without its margin)")
        side = self.number("marker.size", value["size"], positive=True)
        face = value.get("face", "top")
        if face not in FACES:
            raise self.error("marker.face", f"unknown face {face!r}; allowed: {', '.join(FACES)} (of the bounding box)")
        spec = MarkerSpec(name, marker_id, side, face)
        a, b = spec.face_extents(size)
        if spec.plate_size > min(a, b) + 1e-9:
            raise self.error(
                "marker.size",
                f"a {side * 100:g} cm marker needs {spec.plate_size * 100:.2f} cm with its white margin of one module, "
                f"more than the {face} face's {a * 100:.1f} x {b * 100:.1f} cm; give it a size of at most "
                f"{min(a, b) * side / spec.plate_size * 100:.2f} cm",
            )
        if shape == "cylinder" and face not in ("top", "bottom"):
            raise self.error("marker.face", f"a cylinder's {face} is curved; a marker goes on its top or bottom")
        if shape == "cylinder" and spec.plate_size / math.sqrt(2.0) > size[0] / 2.0 + 1e-9:
            raise self.error(
                "marker.size",
                f"a {side * 100:g} cm marker needs a {spec.plate_size * 100:.2f} cm square with its white margin, "
                f"which does not fit in the cylinder's {face} disc of {size[0] * 100:.1f} cm; give it a size of at "
                f"most {size[0] / math.sqrt(2.0) * side / spec.plate_size * 100:.2f} cm",
            )
        if mesh is not None and not _flat_under(spec, size, centroid, mesh.triangles):
            raise self.error(
                "marker.face",
                f"the mesh has no flat surface under the marker's {spec.plate_size * 100:.2f} cm square (with its "
                f"margin) at the centre of its bounding box's {face} face; choose another face or a smaller size",
            )
        return spec

    def mass(self, volume: float, default: float | None) -> float:
        if "mass" in self.data and "density" in self.data:
            raise self.error("mass", "give mass (kg) or density (kg/m^3), not both")
        if "mass" in self.data:
            return self.number("mass", self.data["mass"], positive=True)
        if default is not None:
            return default
        density = self.number("density", self.data.get("density", DEFAULT_DENSITY), positive=True)
        return density * volume


def color_name(rgba: Sequence[float]) -> str:
    """A name for a colour that has none in the scene file: the named colour of the nearest hue, or
    grey, white or black for an unsaturated one."""
    import colorsys

    h, s, v = colorsys.rgb_to_hsv(*rgba[:3])
    if s < 0.25:
        return "white" if v > 0.8 else "black" if v < 0.2 else "grey"

    def hue_gap(rgb: tuple[float, float, float]) -> float:
        d = abs(colorsys.rgb_to_hsv(*rgb)[0] - h)
        return min(d, 1.0 - d)

    return min(NAMED_COLORS, key=lambda name: hue_gap(NAMED_COLORS[name]))


def parse_brick(data: Any, index: int) -> SceneObject:
    """A ``bricks:`` entry: the paper's box (Table I affordances, 0.1 kg unless ``mass`` is given)."""
    entry = _Entry(data, index, "bricks")
    entry.check_keys(BRICK_KEYS, "a brick")
    rgba = entry.rgba()
    size = entry.numbers("size", entry.required("size", "[x, y, z] (m)"), 3, positive=True)
    return SceneObject(
        name=entry.name,
        color=entry.color(rgba),
        rgba=rgba,
        size=(size[0], size[1], size[2]),
        position_xy=entry.xy(),
        yaw=entry.yaw(),
        mass=entry.mass(0.0, 0.1),
        brick=True,
    )


def parse_object(data: Any, index: int, folder: Path) -> SceneObject:
    """An ``objects:`` entry (``folder``: where the scene file is, for a mesh's relative path)."""
    entry = _Entry(data, index, "objects")
    shape = entry.data.get("shape", "box")
    if shape not in SHAPES:
        raise entry.error("shape", f"unknown shape {shape!r}; allowed: {', '.join(SHAPES)}")
    entry.check_keys(COMMON_KEYS + SHAPE_KEYS[shape], f"shape {shape}")
    rgba = entry.rgba()
    centroid: Vector3 = (0.0, 0.0, 0.0)
    mesh_data = None
    if shape == "box":
        sx, sy, sz = entry.numbers("size", entry.required("size", "[x, y, z] for a box (m)"), 3, positive=True)
        size = (sx, sy, sz)
        volume = sx * sy * sz
    elif shape == "cylinder":
        radius = entry.number("radius", entry.required("radius", "the cylinder's radius (m)"), positive=True)
        height = entry.number(
            "height", entry.required("height", "the cylinder's height along its axis (m)"), positive=True
        )
        size = (2 * radius, 2 * radius, height)
        volume = math.pi * radius**2 * height
    else:
        mesh_data = _load_mesh(entry, folder)
        points = np.asarray(mesh_data.hull)
        lo, hi = points.min(axis=0), points.max(axis=0)
        size = (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(hi[2] - lo[2]))
        mid = (lo + hi) / 2.0
        centroid = (float(mid[0]), float(mid[1]), float(mid[2]))
        volume = mesh_data.volume
    return SceneObject(
        name=entry.name,
        color=entry.color(rgba),
        rgba=rgba,
        size=size,
        position_xy=entry.xy(),
        yaw=entry.yaw(),
        mass=entry.mass(volume, None),
        shape=shape,
        fixed=entry.flag("fixed"),
        places=entry.places(),
        affordances=entry.affordances(),
        centroid=centroid,
        mesh_data=mesh_data,
        marker=entry.marker(shape, size, centroid, mesh_data),
    )


def _load_mesh(entry: _Entry, folder: Path) -> MeshData:
    import trimesh

    given = entry.required("mesh", "a mesh file (OBJ, STL or GLB) relative to the scene file")
    if not isinstance(given, str) or not given.strip():
        raise entry.error("mesh", f"must be a file name (OBJ, STL or GLB), got {given!r}")
    path = (folder / given).resolve()
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise entry.error("mesh", f"{given!r} is not a mesh file instructo reads; allowed: OBJ, STL, GLB")
    if not path.is_file():
        raise entry.error("mesh", f"no file {given!r} (looked for {path})")
    scale = entry.number("scale", entry.data.get("scale", 1.0), positive=True)
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many kinds for a bad file
        raise entry.error("mesh", f"cannot read {given!r}: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise entry.error("mesh", f"{given!r} holds no triangles")
    if not mesh.is_watertight:
        raise entry.error(
            "mesh",
            f"{given!r} is not watertight (its surface has holes or open edges): the twin needs a closed surface",
        )
    mesh = trimesh.Trimesh(vertices=np.asarray(mesh.vertices) * scale, faces=np.asarray(mesh.faces), process=True)
    hull = mesh.convex_hull
    normals, centres, areas = mesh.face_normals, mesh.triangles_center, mesh.area_faces
    top = float(mesh.vertices[:, 2].max())
    up = (normals[:, 2] > 0.99) & (centres[:, 2] > top - 1e-6)
    if not up.any():  # no flat face at the very top: the highest upward faces
        up = normals[:, 2] > 0.99
    if up.any():
        xy = np.average(centres[up, :2], axis=0, weights=areas[up])
        z = float(centres[up, 2].max())
        top_centre = (float(xy[0]), float(xy[1]), z)
    else:
        mid = mesh.bounds.mean(axis=0)
        top_centre = (float(mid[0]), float(mid[1]), top)
    return MeshData(
        source=path,
        scale=scale,
        obj=_obj_text(mesh),
        hull_obj=_obj_text(hull),
        hull=tuple((float(x), float(y), float(z)) for x, y, z in hull.vertices),
        volume=float(mesh.volume),
        top_centre=top_centre,
        triangles=np.asarray(mesh.triangles, dtype=float),
    )


def _flat_under(marker: MarkerSpec, size: Vector3, centroid: Vector3, triangles: np.ndarray) -> bool:
    """Do the mesh's triangles on the bounding box's face (in its plane, facing out) cover the marker's square
    with its margin (its corners, edge midpoints and centre)?"""
    X_OM = marker.X_OM(size, centroid)
    R, t = X_OM[:3, :3], X_OM[:3, 3]
    local = (triangles.reshape(-1, 3) - t) @ R  # in M
    local = local.reshape(-1, 3, 3)
    normals = np.cross(local[:, 1] - local[:, 0], local[:, 2] - local[:, 0])
    on_face = (np.abs(local[:, :, 2]).max(axis=1) < 5e-4) & (normals[:, 2] > 0)
    h = marker.plate_size / 2.0 * (1.0 - 1e-6)
    probes = np.array([(x, y) for x in (-h, 0.0, h) for y in (-h, 0.0, h)])
    flat = local[on_face][:, :, :2]
    if not len(flat):
        return False
    a, b, c = flat[:, 0][None], flat[:, 1][None], flat[:, 2][None]
    q = probes[:, None, :]

    def side(p: np.ndarray, e0: np.ndarray, e1: np.ndarray) -> np.ndarray:
        return np.asarray(
            (e1[..., 0] - e0[..., 0]) * (p[..., 1] - e0[..., 1]) - (e1[..., 1] - e0[..., 1]) * (p[..., 0] - e0[..., 0])
        )

    eps = -1e-9
    inside = (side(q, a, b) >= eps) & (side(q, b, c) >= eps) & (side(q, c, a) >= eps)
    return bool(inside.any(axis=1).all())


def _obj_text(mesh: Any) -> str:
    """OBJ text with one normal per face (flat shading; Drake's renderer needs normals)."""
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.vertices]
    lines += [f"vn {x:.6g} {y:.6g} {z:.6g}" for x, y, z in mesh.face_normals]
    lines += [f"f {a + 1}//{k + 1} {b + 1}//{k + 1} {c + 1}//{k + 1}" for k, (a, b, c) in enumerate(mesh.faces)]
    return "\n".join(lines) + "\n"
