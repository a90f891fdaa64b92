import dataclasses

import numpy as np
import pytest

from instructo.kg.records import ObjectRecord
from instructo.perception import NAMED_COLORS, ObjectModel, color_rgb, key_point
from instructo.robot.twin import load_scene


def test_colors_come_from_names_or_hex_and_unknown_ones_list_the_known():
    assert color_rgb("Red") == NAMED_COLORS["red"]
    assert color_rgb("#ff8000") == pytest.approx((1.0, 128 / 255, 0.0))
    with pytest.raises(ValueError, match="known: blue, cyan, green"):
        color_rgb("pink")


def test_a_model_from_the_graphs_object_node_keeps_table_i():
    spec = load_scene().brick("yellow").object_spec
    record = ObjectRecord(spec.name, spec.color, spec.size, affordances=spec.affordances, mesh=spec.mesh)
    model = ObjectModel.from_attributes(record)
    assert model == ObjectModel.from_attributes(spec)
    assert model.color == NAMED_COLORS["yellow"] and model.size == (0.04, 0.04, 0.10)
    assert model.box_center_O == pytest.approx((0, 0, 0)) and model.diagonal == pytest.approx(np.sqrt(0.0132))
    assert np.ptp(model.corners_O, axis=0) == pytest.approx(model.size)


def test_mesh_points_must_span_the_size():
    with pytest.raises(ValueError, match="mesh points span"):
        ObjectModel("x", (1.0, 0.0, 0.0), (0.04, 0.04, 0.05), ((0, 0, 0.025),), mesh=((0, 0, 0), (0.04, 0.04, 0.04)))


@pytest.mark.parametrize(
    ("size", "count"), [((0.04, 0.04, 0.05), 8), ((0.04, 0.04, 0.04), 24), ((0.03, 0.04, 0.05), 4)]
)
def test_a_box_has_the_symmetries_of_its_extents(size, count):
    model = ObjectModel("x", (1.0, 0.0, 0.0), size, ((0.0, 0.0, size[2] / 2),))
    symmetries = model.symmetries()
    assert len(symmetries) == count
    for S in symmetries:
        assert np.linalg.det(S) == pytest.approx(1.0)
        assert np.abs(S) @ model.half_size == pytest.approx(model.half_size)


def test_key_point_is_the_highest_affordance_first_listed_on_a_tie():
    assert key_point(((0, 0, 1.0), (1, 1, 1.0), (0, 0, 0.5))) == (0, 0, 1.0)
    assert key_point(((0, 0, 0.5), (1, 1, 1.0))) == (1, 1, 1.0)
    with pytest.raises(ValueError):
        key_point(())


def test_the_camera_looks_for_the_objects_own_rgba_not_its_colour_name():
    from instructo.robot.interface import ObjectSpec

    # a "magenta" brick whose rgba is some 18 degrees of hue off the named magenta
    spec = ObjectSpec("m", "magenta", (0.04, 0.04, 0.05), (0, 0, 0), ((0, 0, 0.025),), (), rgba=(0.9, 0.1, 0.45, 1.0))
    assert ObjectModel.from_attributes(spec).color == (0.9, 0.1, 0.45)
    assert ObjectModel.from_attributes(dataclasses.replace(spec, rgba=())).color == NAMED_COLORS["magenta"]
