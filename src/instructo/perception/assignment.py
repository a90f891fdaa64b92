"""Telling apart objects that look alike (one colour, one shape and size): by where each was last seen.

The camera finds one region (a group of regions) per object that looks like the one wanted; which is
which it cannot see. Each region goes to the object whose last sighting (from the knowledge graph,
passed in as data: perception stays a leaf) is nearest, as one assignment of all of them at the least
total distance on the table plane (``scipy.optimize.linear_sum_assignment``). The answer must be
clear: if giving the wanted object another region (or none) costs less than ``margin`` more in
total, the call fails, naming the two objects it cannot tell apart.

    regions' centres ──┐
                       ├─► distances (xy) ─► least total ─► the wanted object's region
    last sightings ────┘                    └─ any other choice within margin ─► PerceptionError
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from instructo.errors import PerceptionError
from instructo.geometry import Vector3

__all__ = ["assign"]


def assign(name: str, centres_W: Sequence[np.ndarray], last_seen: Mapping[str, Vector3 | None], margin: float) -> int:
    """The index in ``centres_W`` (each region's centre, W) of object ``name``'s region.

    ``last_seen``: where the graph last saw ``name`` and each object that looks like it (None: never
    seen). Raises PerceptionError "ambiguous" naming the two objects when the last sightings do not
    tell them apart by ``margin`` (m), or "not_visible" when every region is another object's."""
    names = list(last_seen)
    if name not in last_seen:
        names.insert(0, name)
    unseen = [n for n in names if last_seen.get(n) is None]
    if unseen:
        other = next((n for n in names if n != name), None)
        blame = ", ".join(repr(n) for n in unseen)
        raise PerceptionError(
            f"{name!r} is ambiguous: cannot tell {name!r} and {other!r} apart: {len(centres_W)} regions of their "
            f"colour and shape and no sighting of {blame} in the graph to tell which is which",
            kind="ambiguous",
        )
    last = np.array([[float(last_seen[n][0]), float(last_seen[n][1])] for n in names])  # type: ignore[index]
    centres = np.array([[float(c[0]), float(c[1])] for c in centres_W])
    cost = np.linalg.norm(last[:, None, :] - centres[None, :, :], axis=2)
    target = names.index(name)
    best, owner = _least(cost)
    chosen = owner.get(target)
    alternatives: list[tuple[float, int | None]] = []
    for j in range(len(centres)):
        if j != chosen:  # the wanted one takes region j, the others the rest as best they can
            rest = np.delete(np.delete(cost, target, axis=0), j, axis=1)
            alternatives.append((float(cost[target, j]) + _least(rest)[0], j))
    if chosen is not None and len(names) > len(centres):  # the wanted one might be the one not seen
        alternatives.append((_least(np.delete(cost, target, axis=0))[0], None))
    if alternatives:
        total, region = min(alternatives, key=lambda a: a[0])
        if total - best < margin:
            rival = _rival(names, owner, target, chosen if region is None else region, last, centres)
            where = f"({last[target][0]:.3f}, {last[target][1]:.3f})"
            raise PerceptionError(
                f"{name!r} is ambiguous: cannot tell {name!r} and {rival!r} apart: they look alike and where the "
                f"graph last saw them ({name!r} at {where} m) does not say which region is which (the other "
                f"choice is within {margin * 100:.0f} cm)",
                kind="ambiguous",
            )
    if chosen is None:
        holders = ", ".join(repr(names[i]) for i in sorted(owner))
        raise PerceptionError(
            f"{name!r} is not visible: the {len(centres)} region(s) of its colour and shape are nearer where the "
            f"graph last saw {holders}",
            kind="not_visible",
        )
    return chosen


def _least(cost: np.ndarray) -> tuple[float, dict[int, int]]:
    """The least total cost and which column each row takes (rows beyond the columns take none)."""
    if cost.size == 0:
        return 0.0, {}
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].sum()), {int(r): int(c) for r, c in zip(rows, cols, strict=True)}


def _rival(
    names: list[str], owner: dict[int, int], target: int, region: int | None, last: np.ndarray, centres: np.ndarray
) -> str:
    """The object the wanted one would swap with: the one given ``region``, else the nearest other."""
    for i, j in owner.items():
        if j == region and i != target:
            return names[i]
    others = [i for i in range(len(names)) if i != target]
    if region is None:
        return names[min(others, key=lambda i: float(np.linalg.norm(last[i] - last[target])))]
    return names[min(others, key=lambda i: float(np.linalg.norm(last[i] - centres[region])))]
