# ruff: noqa: E501  (the scene entries and the messages are clearer on one line each)
"""An object's ``marker:`` in the scene file: what is accepted, and every mistake's message."""

import re
from pathlib import Path

import numpy as np
import pytest

from instructo.perception.markers import MARKER_DICTIONARIES, MarkerSpec
from instructo.robot.twin.scene import SceneError, load_scene

from .test_markers_on_twin import HEX
from .test_scene_objects import HEAD


def _scene(tmp_path: Path, entry: str, extra: str = "") -> Path:
    (tmp_path / "carrier.obj").write_bytes(HEX.read_bytes())
    path = tmp_path / "cell.yaml"
    path.write_text(HEAD + "objects:\n" + entry + extra)
    return path


GREY = "  - {{name: cube, size: [0.08, 0.08, 0.05], rgba: [0.5, 0.5, 0.5, 1], position_xy: [0.5, 0.0], marker: {marker}}}\n"


def test_a_grey_box_with_a_marker_is_accepted_and_the_marker_sits_on_its_face(tmp_path):
    path = _scene(tmp_path, GREY.format(marker="{dictionary: DICT_APRILTAG_36h11, id: 3, size: 0.03, face: front}"))
    cube = load_scene(path).object("cube")
    assert cube.marker == MarkerSpec("DICT_APRILTAG_36h11", 3, 0.03, "front")
    X_OM = cube.marker.X_OM(cube.size, cube.centroid)
    assert X_OM[:3, 2] == pytest.approx([1.0, 0.0, 0.0])  # out of the front face
    assert X_OM[:3, 1] == pytest.approx([0.0, 0.0, 1.0])  # the image's top edge up
    assert X_OM[0, 3] == pytest.approx(0.04, abs=2e-4)
    assert cube.marker.plate_size == pytest.approx(0.03 * 10 / 8)  # 36h11: 6 bits + border, one module of margin


def test_the_same_grey_box_without_a_marker_is_refused_for_its_colour(tmp_path):
    path = _scene(tmp_path, GREY.replace(", marker: {marker}", "").format())
    with pytest.raises(SceneError, match="give it a marker, or make it fixed: true"):
        load_scene(path)


@pytest.mark.parametrize(
    ("marker", "message"),
    [
        ("{dictionary: DICT_9X9, id: 1, size: 0.03}", "field marker.dictionary: unknown dictionary 'DICT_9X9'; allowed: DICT_4X4_100, "),
        ("{id: 1, size: 0.03}", "field marker.dictionary: missing; give one of OpenCV's: DICT_4X4_100"),
        ("{dictionary: DICT_4X4_50, id: 50, size: 0.03}", "field marker.id: must be a whole number from 0 to 49 (DICT_4X4_50 has 50 markers), got 50"),
        ("{dictionary: DICT_4X4_50, id: 1.5, size: 0.03}", "field marker.id: must be a whole number from 0 to 49"),
        ("{dictionary: DICT_4X4_50, id: 1}", "field marker.size: missing; give the marker's side"),
        ("{dictionary: DICT_4X4_50, id: 1, size: -0.03}", "field marker.size: must be positive, got -0.03"),
        ("{dictionary: DICT_4X4_50, id: 1, size: 0.03, face: side}", "field marker.face: unknown face 'side'; allowed: top, bottom, front, back, left, right"),
        ("{dictionary: DICT_4X4_50, id: 1, size: 0.03, colour: red}", "field marker: unknown key 'colour'; allowed: dictionary, id, size, face"),
        ("[DICT_4X4_50, 1]", "field marker: must be a mapping like {dictionary: DICT_APRILTAG_36h11, id: 3, size: 0.03, face: top}"),
        (
            "{dictionary: DICT_4X4_50, id: 1, size: 0.04, face: front}",
            "field marker.size: a 4 cm marker needs 5.33 cm with its white margin of one module, more than the front "
            "face's 8.0 x 5.0 cm; give it a size of at most 3.75 cm",
        ),
    ],
    ids=["dictionary", "no-dictionary", "id-range", "id-type", "no-size", "size", "face", "key", "not-a-mapping", "too-big"],
)  # fmt: skip
def test_every_marker_mistake_names_the_field_and_what_is_allowed(tmp_path, marker, message):
    path = _scene(tmp_path, GREY.format(marker=marker))
    with pytest.raises(SceneError, match=re.escape(f"object 'cube', {message}")):
        load_scene(path)


def test_a_cylinders_marker_goes_on_its_flat_ends_and_fits_its_disc(tmp_path):
    puck = "  - {{name: puck, shape: cylinder, radius: 0.03, height: 0.03, rgba: [0.5, 0.5, 0.5, 1], position_xy: [0.5, 0.0], marker: {marker}}}\n"
    with pytest.raises(SceneError, match="a cylinder's front is curved; a marker goes on its top or bottom"):
        load_scene(_scene(tmp_path, puck.format(marker="{dictionary: DICT_4X4_50, id: 1, size: 0.02, face: front}")))
    with pytest.raises(SceneError, match=r"does not fit in the cylinder's top disc of 6.0 cm; give it a size of at most 3.18 cm"):
        load_scene(_scene(tmp_path, puck.format(marker="{dictionary: DICT_4X4_50, id: 1, size: 0.035}")))
    assert load_scene(_scene(tmp_path, puck.format(marker="{dictionary: DICT_4X4_50, id: 1, size: 0.03}"))).object("puck").marker


def test_a_meshs_marker_needs_a_flat_face_under_it(tmp_path):
    part = "  - {{name: part, shape: mesh, mesh: carrier.obj, scale: 0.001, rgba: [0.5, 0.5, 0.5, 1], position_xy: [0.5, 0.0], marker: {marker}}}\n"
    # the hexagon's top: 6 cm across its corners, 5.2 across its flats: a 3.7 cm square fits, 4.4 does not
    ok = load_scene(_scene(tmp_path, part.format(marker="{dictionary: DICT_4X4_50, id: 1, size: 0.028}")))
    assert ok.object("part").marker is not None
    with pytest.raises(SceneError, match=re.escape("field marker.face: the mesh has no flat surface under the marker's 4.40 cm square")):
        load_scene(_scene(tmp_path, part.format(marker="{dictionary: DICT_4X4_50, id: 1, size: 0.033}")))
    with pytest.raises(SceneError, match=re.escape("field marker.face: the mesh has no flat surface")):  # a corner edge, not a face
        load_scene(_scene(tmp_path, part.format(marker="{dictionary: DICT_4X4_50, id: 1, size: 0.01, face: front}")))


def test_two_objects_may_not_carry_the_same_marker(tmp_path):
    second = "  - {name: cube2, size: [0.08, 0.08, 0.05], rgba: [0.5, 0.5, 0.5, 1], position_xy: [0.3, 0.2], marker: {dictionary: DICT_4X4_50, id: 4, size: 0.03}}\n"
    path = _scene(tmp_path, GREY.format(marker="{dictionary: DICT_4X4_50, id: 4, size: 0.03}"), second)
    with pytest.raises(SceneError, match=re.escape("object 'cube2', field marker.id: 'cube' carries marker 4 of DICT_4X4_50 too")):
        load_scene(path)


def test_the_dictionaries_are_opencvs_each_once():
    assert "DICT_APRILTAG_36h11" in MARKER_DICTIONARIES and "DICT_APRILTAG_36H11" not in MARKER_DICTIONARIES
    assert "DICT_4X4_50" in MARKER_DICTIONARIES and len(set(MARKER_DICTIONARIES)) == len(MARKER_DICTIONARIES)
    assert np.all([name.startswith("DICT_") for name in MARKER_DICTIONARIES])
