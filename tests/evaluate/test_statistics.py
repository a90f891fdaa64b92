"""The intervals and paired differences an evaluation reports, against values worked by hand."""

from __future__ import annotations

import math

import pytest

from instructo.evaluate import by_factor, paired_difference, wilson_interval


def wilson_by_hand(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize(("k", "n"), [(9, 10), (10, 10), (0, 10), (5, 10), (37, 100), (1, 3)])
def test_the_wilson_interval_is_the_score_interval(k: int, n: int):
    low, high = wilson_interval(k, n)
    assert (low, high) == pytest.approx(wilson_by_hand(k, n), abs=1e-9)
    assert 0.0 <= low <= k / n <= high <= 1.0


def test_known_wilson_values_and_the_edges():
    assert wilson_interval(9, 10) == pytest.approx((0.5958, 0.9821), abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)  # never [1, 1] on 10 scenes
    assert wilson_interval(0, 0) == (0.0, 1.0)
    narrow, wide = wilson_interval(90, 100), wilson_interval(9, 10)
    assert narrow[1] - narrow[0] < wide[1] - wide[0]


def test_the_paired_difference_counts_the_scenes_where_the_skills_disagree():
    a = [True, True, True, False, True, False, True, True]
    b = [True, False, False, False, True, True, False, True]
    paired = paired_difference(a, b)
    assert (paired["both"], paired["only_a"], paired["only_b"], paired["neither"]) == (3, 3, 1, 1)
    assert paired["difference"] == pytest.approx((6 - 4) / 8)
    assert paired["p_value"] == pytest.approx(0.625, abs=1e-4)  # 2 * P(X <= 1), X ~ B(4, 1/2)
    assert paired_difference(a, a)["p_value"] == 1.0 and paired_difference(a, a)["difference"] == 0.0
    with pytest.raises(ValueError, match="same scenes"):
        paired_difference(a, b[:-1])


def scene(i: int, ok: bool, friction: float) -> dict:
    return {
        "index": i,
        "status": "succeeded" if ok else "failed",
        "perturbation": {"max_cm": 1.0, "max_deg": float(i)},
        "variation": {"friction_scale": friction, "mass_scale": 1.0},
    }


def test_success_by_factor_bands_only_the_factors_that_varied():
    scenes = [scene(i, ok=f > 0.9, friction=f) for i, f in enumerate([0.7, 1.2, 0.8, 1.1, 0.75, 1.3, 0.95, 0.85])]
    factors = by_factor(scenes)
    assert set(factors) == {"max_turn_deg", "friction_scale"}  # the move and the mass never varied
    bands = factors["friction_scale"]
    assert [b["scenes"] for b in bands] == [2, 2, 2, 2]
    assert [b["rate"] for b in bands] == [0.0, 0.0, 1.0, 1.0]
    assert bands[0]["low"] == 0.7 and bands[-1]["high"] == 1.3
    assert bands[0]["interval"] == pytest.approx(list(wilson_interval(0, 2)), abs=1e-4)
