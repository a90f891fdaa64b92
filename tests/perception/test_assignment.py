"""Look-alike objects told apart by where each was last seen, or a failure naming the two."""

import numpy as np
import pytest

from instructo.errors import PerceptionError
from instructo.perception.assignment import assign

A, B = np.array([0.40, 0.10, 0.02]), np.array([0.50, -0.10, 0.02])


def test_each_region_goes_to_the_nearest_last_sighting_even_after_one_moved():
    moved = np.array([0.35, 0.0, 0.02])  # a moved 11 cm; b stayed
    last = {"a": (0.40, 0.10, 0.015), "b": (0.50, -0.10, 0.015)}
    assert assign("a", [B, moved], last, 0.02) == 1
    assert assign("b", [B, moved], last, 0.02) == 0


def test_sightings_that_do_not_tell_them_apart_fail_naming_both():
    middle = (0.45, 0.0, 0.015)
    with pytest.raises(PerceptionError, match="cannot tell 'a' and 'b' apart") as caught:
        assign("a", [A, B], {"a": middle, "b": middle}, 0.02)
    assert caught.value.kind == "ambiguous"


def test_a_look_alike_never_seen_makes_it_ambiguous():
    with pytest.raises(PerceptionError, match="no sighting of 'b'"):
        assign("a", [A, B], {"a": tuple(A), "b": None}, 0.02)


def test_the_only_region_seen_may_be_the_other_ones():
    with pytest.raises(PerceptionError, match="is not visible") as caught:
        assign("a", [B], {"a": tuple(A), "b": tuple(B)}, 0.02)
    assert caught.value.kind == "not_visible"
    assert assign("b", [B], {"a": tuple(A), "b": tuple(B)}, 0.02) == 0
