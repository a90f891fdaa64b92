"""How sure an evaluation is: success rates with their 95% Wilson interval, per factor, and paired.

    wilson_interval(9, 10)              ->  (0.5958, 0.9821)   SciPy's binomtest(...).proportion_ci("wilson")
    by_factor(per_scene)                ->  {"max_move_cm": [{"low": 0.1, "high": 0.9, "scenes": 5, ...}], ...}
    paired_difference(ok_a, ok_b)       ->  {"difference": 0.2, "only_a": 3, "only_b": 1, "p_value": 0.625, ...}

A factor is something that varied from scene to scene (``FACTORS``: how far and how much the
bricks moved, friction, mass, the camera's calibration error, the faults injected). Its scenes are
split into up to ``BANDS`` bands of equal count by its value, and each band gets its success rate
and interval: with ten scenes a band's interval is wide, and the report shows it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from scipy.stats import binomtest

__all__ = ["BANDS", "FACTORS", "by_factor", "factor_values", "paired_difference", "wilson_interval"]

BANDS = 4
CONFIDENCE = 0.95


def _variation(key: str) -> Callable[[Mapping[str, Any]], float | None]:
    return lambda scene: (scene.get("variation") or {}).get(key)


#: factor -> (its label with unit, how to read it from a scene's outcome; None: not recorded)
FACTORS: dict[str, tuple[str, Callable[[Mapping[str, Any]], float | None]]] = {
    "max_move_cm": ("largest brick move (cm)", lambda s: s["perturbation"]["max_cm"]),
    "max_turn_deg": ("largest brick turn (deg)", lambda s: s["perturbation"]["max_deg"]),
    "friction_scale": ("friction scale", _variation("friction_scale")),
    "mass_scale": ("mass scale", _variation("mass_scale")),
    "camera_error_mm": ("camera calibration error (mm)", _variation("camera_error_mm")),
    "camera_error_deg": ("camera calibration error (deg)", _variation("camera_error_deg")),
    "faults_injected": ("faults injected", lambda s: float(len(s["injected"])) if "injected" in s else None),
}


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a success rate (no continuity correction); (0, 1) for no trials."""
    if trials == 0:
        return 0.0, 1.0
    interval = binomtest(successes, trials).proportion_ci(confidence_level=confidence, method="wilson")
    return float(interval.low), float(interval.high)


def factor_values(per_scene: Sequence[Mapping[str, Any]], factor: str) -> list[float] | None:
    """Each scene's value of ``factor``, or None when a scene lacks it or it never varied."""
    read = FACTORS[factor][1]
    values = [read(scene) for scene in per_scene]
    if any(v is None for v in values) or len({round(float(v), 9) for v in values if v is not None}) < 2:
        return None
    return [float(v) for v in values if v is not None]


def by_factor(per_scene: Sequence[Mapping[str, Any]], bands: int = BANDS) -> dict[str, list[dict[str, Any]]]:
    """For every factor that varied: its bands (equal counts of scenes by value), each with the
    range of values, the scenes, the successes, the rate and its Wilson interval."""
    result: dict[str, list[dict[str, Any]]] = {}
    for factor in FACTORS:
        values = factor_values(per_scene, factor)
        if values is None:
            continue
        order = sorted(range(len(values)), key=lambda i: values[i])
        count = min(bands, len(order))
        rows = []
        for k in range(count):
            members = order[k * len(order) // count : (k + 1) * len(order) // count]
            if not members:
                continue
            ok = sum(per_scene[i]["status"] == "succeeded" for i in members)
            low, high = wilson_interval(ok, len(members))
            rows.append(
                {
                    "low": round(values[members[0]], 4),
                    "high": round(values[members[-1]], 4),
                    "scenes": len(members),
                    "succeeded": ok,
                    "rate": round(ok / len(members), 4),
                    "interval": [round(low, 4), round(high, 4)],
                }
            )
        result[factor] = rows
    return result


def paired_difference(ok_a: Sequence[bool], ok_b: Sequence[bool]) -> dict[str, Any]:
    """Two skills' outcomes on the same scenes: the difference of their success rates (A - B), the
    scenes where only one succeeded, and McNemar's exact test (a two-sided binomial test on those
    discordant scenes: how likely so uneven a split is if the skills were equally good)."""
    if len(ok_a) != len(ok_b):
        raise ValueError(f"paired outcomes need the same scenes, got {len(ok_a)} and {len(ok_b)}")
    n = len(ok_a)
    only_a = sum(a and not b for a, b in zip(ok_a, ok_b, strict=True))
    only_b = sum(b and not a for a, b in zip(ok_a, ok_b, strict=True))
    both = sum(a and b for a, b in zip(ok_a, ok_b, strict=True))
    discordant = only_a + only_b
    p_value = float(binomtest(only_a, discordant, 0.5).pvalue) if discordant else 1.0
    return {
        "scenes": n,
        "difference": round((only_a - only_b) / n, 4) if n else 0.0,  # rate A - rate B
        "both": both,
        "neither": n - both - discordant,
        "only_a": only_a,
        "only_b": only_b,
        "p_value": round(p_value, 4),
        "test": "McNemar exact (two-sided binomial on the discordant scenes)",
    }
