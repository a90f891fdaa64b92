"""The scene file's ``objects:``: boxes, cylinders and meshes, fixtures with places, and every mistake's message."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from instructo.robot.twin.scene import SceneError, load_scene

HEAD = """
table: {size: [1.2, 1.4, 0.05], center_xy: [0.35, 0.0], rgba: [0.62, 0.52, 0.40, 1]}
camera: {position: [1.45, -0.60, 0.95], target: [0.28, 0.0, 0.24]}
home_tip: {translation: [0.45, 0.0, 0.30]}
"""

CELL = (
    HEAD
    + """
bricks:
  - {name: red, color: red, rgba: [0.85, 0.10, 0.10, 1.0], size: [0.04, 0.04, 0.05], position_xy: [0.55, 0.30]}
objects:
  - name: tray
    shape: box
    size: [0.30, 0.20, 0.02]
    fixed: true
    position_xy: [0.50, -0.15]
    yaw_deg: 0
    rgba: [0.35, 0.35, 0.38, 1]
    places:
      slot1: [-0.10, -0.05, 0.01]
      slot2: [0.10, 0.05, 0.01]
  - name: puck_blue
    shape: cylinder
    radius: 0.02
    height: 0.03
    color: blue
    rgba: [0.10, 0.25, 0.90, 1]
    position_xy: [0.40, 0.15]
  - name: carrier
    shape: mesh
    mesh: carrier.obj
    scale: 0.001
    rgba: [0.10, 0.70, 0.15, 1]
    position_xy: [0.30, 0.05]
    affordances: [[0, 0, 0.03]]
"""
)


def write_carrier(folder: Path) -> Path:
    """A 60 x 60 x 30 mm block, in mm, with its origin at its bottom's centre (a CAD part's frame)."""
    carrier = trimesh.creation.box((60.0, 60.0, 30.0))
    carrier.apply_translation((0.0, 0.0, 15.0))
    path = folder / "carrier.obj"
    carrier.export(path)
    return path


@pytest.fixture
def cell(tmp_path: Path) -> Path:
    write_carrier(tmp_path)
    path = tmp_path / "cell.yaml"
    path.write_text(CELL)
    return path


def test_a_cell_of_boxes_cylinders_meshes_and_a_fixture_loads(cell: Path):
    scene = load_scene(cell)
    assert scene.object_names == ("red", "tray", "puck_blue", "carrier")
    assert scene.brick_names == ("red", "puck_blue", "carrier")  # the movable ones
    assert [f.name for f in scene.fixtures] == ["tray"]
    tray, puck, carrier = scene.object("tray"), scene.object("puck_blue"), scene.object("carrier")
    assert tray.fixed and tray.place("slot1") == (-0.10, -0.05, 0.01)
    assert tray.object_spec.affordances == ((0.0, 0.0, 0.01),)  # the default: the top face's centre
    assert puck.size == pytest.approx((0.04, 0.04, 0.03)) and puck.radius == pytest.approx(0.02)
    assert puck.mass == pytest.approx(1000.0 * math.pi * 0.02**2 * 0.03)  # from its size and the default density
    assert puck.initial_pose.translation == pytest.approx((0.40, 0.15, 0.015))
    spec = puck.object_spec
    assert spec.shape == "cylinder" and spec.rgba == (0.10, 0.25, 0.90, 1.0)
    assert np.ptp(np.array(spec.mesh), axis=0) == pytest.approx((0.04, 0.04, 0.03))
    # the mesh: in mm, scaled to m; its frame O is the file's, so it rests with its bottom (z = 0 in O) on the table
    assert carrier.size == pytest.approx((0.06, 0.06, 0.03), abs=1e-6)
    assert carrier.centroid == pytest.approx((0.0, 0.0, 0.015), abs=1e-6)
    assert carrier.initial_pose.translation == pytest.approx((0.30, 0.05, 0.0), abs=1e-6)
    assert carrier.object_spec.affordances == ((0.0, 0.0, 0.03),)
    assert scene.object("red").object_spec.affordances[0] == (0.0, 0.0, 0.025)  # a brick keeps Table I's ten
    assert len(scene.object("red").object_spec.affordances) == 10


def test_color_is_a_name_and_defaults_from_the_rgba(tmp_path: Path):
    path = tmp_path / "nameless.yaml"
    path.write_text(
        HEAD + "objects:\n  - {name: p, shape: cylinder, radius: 0.02, height: 0.03, rgba: [0.9, 0.1, 0.7, 1],"
        " position_xy: [0.5, 0]}\n"
    )
    assert load_scene(path).object("p").color == "magenta"


AT = "rgba: [0.85, 0.1, 0.1, 1], position_xy: [0.5, 0]"
ENTRY = "  - {name: puck, shape: cylinder, radius: 0.02, height: 0.03, " + AT


@pytest.mark.parametrize(
    ("objects", "message"),
    [
        (
            "  - {name: puck, shape: cylinder, size: [0.04, 0.04, 0.03], " + AT + "}",
            "object 'puck': unknown field 'size' for shape cylinder; allowed: name, shape, color, rgba, position_xy, "
            "yaw_deg, yaw, fixed, places, affordances, mass, density, marker, radius, height",
        ),
        (
            ENTRY.replace("cylinder", "sphere") + "}",
            "object 'puck', field shape: unknown shape 'sphere'; allowed: box, cylinder, mesh",
        ),
        (
            ENTRY.replace("rgba: [0.85, 0.1, 0.1, 1], ", "") + "}",
            "object 'puck', field rgba: missing; give the object's colour",
        ),
        (ENTRY.replace("radius: 0.02, ", "") + "}", "object 'puck', field radius: missing; give the cylinder's radius"),
        (
            ENTRY.replace("0.85, 0.1, 0.1", "1, 1, 1") + ", color: white}",
            "object 'puck', field rgba: the camera cannot segment [1.0, 1.0, 1.0, 1.0]: too unsaturated",
        ),
        (ENTRY + ", places: {a.b: [0, 0, 0]}}", "object 'puck', field places: a place's name must be a word"),
        (ENTRY + ", mass: 0.1, density: 900}", "object 'puck', field mass: give mass (kg) or density"),
        (
            ENTRY + "}\n" + ENTRY.replace("puck", "puck2").replace("[0.5, 0]", "[0.51, 0]") + "}",
            "objects 'puck' and 'puck2' overlap",
        ),
        (ENTRY + "}\n" + ENTRY + "}", "object 'puck', field name: two objects are named 'puck'"),
        (
            "  - {name: m, shape: mesh, mesh: nowhere.stl, " + AT + "}",
            "object 'm', field mesh: no file 'nowhere.stl'",
        ),
        (
            "  - {name: m, shape: mesh, mesh: m.ply, " + AT + "}",
            "object 'm', field mesh: 'm.ply' is not a mesh file instructo reads; allowed: OBJ, STL, GLB",
        ),
        (
            "  - {name: grey, shape: box, size: [0.2, 0.2, 0.02], fixed: true, rgba: [0.9, 0.15, 0.1, 1],"
            " position_xy: [0.3, 0.3]}\n" + ENTRY + "}",
            "object 'puck', field rgba: its hue is within 10 degrees of the fixture 'grey'",
        ),
    ],
)
def test_each_mistake_names_the_object_and_the_field(tmp_path: Path, objects: str, message: str):
    path = tmp_path / "bad.yaml"
    path.write_text(HEAD + "objects:\n" + objects + "\n")
    with pytest.raises(SceneError, match=re.escape(message)):
        load_scene(path)


def test_an_unknown_section_is_refused_with_the_allowed_ones(tmp_path: Path):
    path = tmp_path / "trays.yaml"
    path.write_text(HEAD + "objects: []\ntrays:\n  - {name: t}\n")
    with pytest.raises(
        SceneError, match=re.escape("unknown section 'trays'; allowed: name, table, bricks, objects, camera")
    ):
        load_scene(path)


def test_a_mesh_with_a_hole_in_its_surface_is_refused(tmp_path: Path):
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)  # one face missing
    open_box.export(tmp_path / "open.stl")
    path = tmp_path / "open.yaml"
    path.write_text(HEAD + "objects:\n  - {name: lid, shape: mesh, mesh: open.stl, " + AT + "}\n")
    with pytest.raises(SceneError, match=re.escape("object 'lid', field mesh: 'open.stl' is not watertight")):
        load_scene(path)
