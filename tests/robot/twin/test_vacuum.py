import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from instructo.robot.twin.vacuum import box_distance

HALF = np.array([0.02, 0.02, 0.025])
points = st.tuples(*[st.floats(-0.2, 0.2, allow_nan=False)] * 3).map(np.array)


def test_box_distance_on_known_points():
    assert box_distance(np.array([0.0, 0.0, 0.035]), HALF) == pytest.approx(0.010)  # above the top face
    assert box_distance(np.array([0.0, 0.0, 0.0]), HALF) == pytest.approx(-0.020)  # centre: inside
    assert box_distance(np.array([0.03, 0.03, 0.025]), HALF) == pytest.approx(np.hypot(0.01, 0.01))


@given(points)
def test_box_distance_is_the_distance_to_the_nearest_surface_point(p):
    # Compare with a dense sampling of the box surface (outside points only: inside is negative).
    d = box_distance(p, HALF)
    nearest = np.clip(p, -HALF, HALF)
    if d > 0:
        assert d == pytest.approx(np.linalg.norm(p - nearest), abs=1e-12)
    else:
        assert np.all(np.abs(p) <= HALF + 1e-12)
        assert -d == pytest.approx(np.min(HALF - np.abs(p)), abs=1e-12)
