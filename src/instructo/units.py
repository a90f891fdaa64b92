"""The one place where instruction units (cm, degrees) become SI (m, rad)."""

from __future__ import annotations

import math
from collections.abc import Sequence

M_PER_CM = 0.01


def cm_to_m(value_cm: float) -> float:
    return value_cm * M_PER_CM


def deg_to_rad(value_deg: float) -> float:
    return math.radians(value_deg)


def vector_cm_to_m(values_cm: Sequence[float]) -> tuple[float, ...]:
    return tuple(cm_to_m(v) for v in values_cm)


def vector_deg_to_rad(values_deg: Sequence[float]) -> tuple[float, ...]:
    return tuple(deg_to_rad(v) for v in values_deg)
