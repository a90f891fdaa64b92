"""``--faults SPEC``: which failures every scene's twin injects, and each scene's own seed for them.

    parse_faults("vacuum=1.5,locate=0.2")  ->  Faults(vacuum_release_after=1.5, locate_miss_rate=0.2)
    scene_faults(faults, seed=3, index=4)  ->  the same faults, seeded by (3, 4): scene 4 of seed 3
                                               injects the same faults on every run and backend

The spec is comma-separated ``NAME`` or ``NAME=VALUE`` items (``SPEC_ITEMS`` says what each means).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from instructo.errors import ValidationError
from instructo.robot.twin.faults import Faults

__all__ = ["DEFAULT_RELEASE_AFTER", "SPEC_ITEMS", "parse_faults", "scene_faults"]

DEFAULT_RELEASE_AFTER = 1.0  # s: a bare ``vacuum`` lets go this long after every grasp locks
# item -> (the Faults field it sets, what the value is, its value when the item is given bare)
SPEC_ITEMS: dict[str, tuple[str, str, float | None]] = {
    "vacuum": (
        "vacuum_release_after",
        f"s after a grasp locks; bare: {DEFAULT_RELEASE_AFTER:g}",
        DEFAULT_RELEASE_AFTER,
    ),
    "grasp": ("vacuum_release_on_grasp", "only the k-th grasp of the scene lets go (needs vacuum)", None),
    "locate": ("locate_miss_rate", "probability in [0, 1] that a locate misses", None),
    "abort": ("abort_rate", "probability in [0, 1] that a move aborts part-way", None),
}


def _allowed() -> str:
    return "; ".join(f"{name}=VALUE ({what})" for name, (_, what, _) in SPEC_ITEMS.items())


def parse_faults(spec: str) -> Faults:
    """The ``Faults`` a spec such as ``vacuum``, ``vacuum=1.5,grasp=2``, ``locate=0.2,abort=0.1`` asks for."""
    fields: dict[str, Any] = {}
    items = [item.strip() for item in spec.split(",")]
    if not spec.strip() or not all(items):
        raise _refused(f"--faults takes comma-separated items, got {spec!r}")
    for item in items:
        name, sep, text = (part.strip() for part in item.partition("="))
        if name not in SPEC_ITEMS:
            raise _refused(f"unknown fault {name!r} in --faults {spec!r}")
        field_name, what, bare = SPEC_ITEMS[name]
        if field_name in fields:
            raise _refused(f"--faults names {name!r} twice: {spec!r}")
        if not sep:
            if bare is None:
                raise _refused(f"--faults item {name!r} needs a value, {name}=VALUE: {what}")
            fields[field_name] = bare
            continue
        try:
            value = float(text)
        except ValueError:
            raise _refused(f"--faults item {item!r}: {text!r} is not a number") from None
        if not math.isfinite(value):
            raise _refused(f"--faults item {item!r} is not a finite number")
        if field_name == "vacuum_release_on_grasp":
            if value != int(value):
                raise _refused(f"--faults item {item!r}: k must be a whole number >= 1")
            fields[field_name] = int(value)
        else:
            fields[field_name] = value
    try:
        return Faults(**fields)
    except ValidationError as exc:
        raise _refused(f"--faults {spec!r}: {exc}") from None


def _refused(message: str) -> ValidationError:
    return ValidationError(f"{message}; allowed: {_allowed()}")

def scene_faults(faults: Faults | None, *, seed: int, index: int) -> Faults | None:
    """``faults`` seeded for scene ``index`` of ``seed`` (its draws depend on nothing else)."""
    if faults is None:
        return None
    derived = int(np.random.SeedSequence([seed, index, faults.seed]).generate_state(1)[0])
    return replace(faults, seed=derived)
