"""Facts from the world model: the graph's latest poses as blocks-world facts a planner reads.

    Object nodes (size, fixed, places) ─┐
    latest Observed event of each ──────┼─► facts_of ─► {on(red, blue), clear(red), hand_empty, ...}
    the agent's (held_object, suction) ─┘        ▲
                                     FactTolerances (the one place the tolerances are)

Every pose is the world frame W (m, z up, the table top at z = 0). An object's extent is its
bounding box in its own frame O (a mesh object's points, else ``centroid ± size / 2``) turned into W:

- ``on(x, y)``: x's bottom is within ``vertical`` of y's top, and x's centre (x, y in W) is over
  y's top face (its footprint in W, grown by ``footprint_margin``);
- ``on_table(x)``: x's bottom is within ``vertical`` of the table (``table_z``), and x is on nothing;
- ``clear(x)``: nothing is on x, and x is not held;
- ``holding(x)``: the agent holds x (its ``held_object``, suction on); ``hand_empty`` otherwise;
- ``at(x, place)``: x's bottom centre is within ``place_horizontal`` (x, y) and ``place_vertical``
  (z) of a fixture's place point ("tray.slot1").

Fixtures (``fixed``: never moved) are never the subject of on, on_table or clear (they can be the y
of on(x, y)); held objects are on nothing; an object with no observation has no facts.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from instructo.errors import ValidationError
from instructo.geometry import Quaternion, Vector3
from instructo.kg.records import PLACE_SEPARATOR, ObjectRecord, ObservationRecord

__all__ = ["DEFAULT_TOLERANCES", "HAND_EMPTY", "Fact", "FactTolerances", "facts_of"]

_NAME = r"[A-Za-z_][\w.]*"
_FACT = re.compile(rf"^\s*({_NAME})\s*(?:\(\s*({_NAME}(?:\s*,\s*{_NAME})*)?\s*\))?\s*$")


@dataclass(frozen=True, order=True)
class Fact:
    """A ground (or, over role names, lifted) fact: ``on(red, blue)``, ``hand_empty``."""

    predicate: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.predicate}({', '.join(self.args)})" if self.args else self.predicate

    @classmethod
    def parse(cls, text: str) -> Fact:
        """The fact ``str`` shows: "on(red, blue)" -> Fact("on", ("red", "blue")); "hand_empty"."""
        match = _FACT.match(text)
        if match is None:
            raise ValidationError(f"{text!r} is not a fact; write one as on(red, blue), clear(red) or hand_empty")
        args = tuple(a.strip() for a in match.group(2).split(",")) if match.group(2) else ()
        return cls(match.group(1), args)

    def bind(self, mapping: Mapping[str, str]) -> Fact:
        """This fact with each argument ``mapping`` names replaced: on(a, b) {a: red} -> on(red, b)."""
        return Fact(self.predicate, tuple(mapping.get(a, a) for a in self.args))


HAND_EMPTY = Fact("hand_empty")


@dataclass(frozen=True)
class FactTolerances:
    """How near counts as touching, m. The defaults suit the twin's bricks and pucks: a resting brick's
    pose settles within a millimetre or two, a dropped one may sit a few millimetres off."""

    vertical: float = 0.01  # x's bottom to y's top (on), or to the table (on_table)
    footprint_margin: float = 0.005  # how far x's centre may lie outside y's top face (on)
    table_z: float = 0.0  # the table top in W
    place_horizontal: float = 0.015  # x's bottom centre to the place point, in x and y (at)
    place_vertical: float = 0.01  # x's bottom to the place point, in z (at)

    def __post_init__(self) -> None:
        for name in ("vertical", "footprint_margin", "place_horizontal", "place_vertical"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValidationError(f"tolerance {name} must be a finite number of m >= 0, got {value!r}")


#: The tolerances facts are judged by unless a caller gives others.
DEFAULT_TOLERANCES = FactTolerances()


@dataclass(frozen=True)
class _Extent:
    """An object's bounding box in W (m)."""

    low: Vector3
    high: Vector3
    centre: Vector3  # of the box

    @property
    def bottom(self) -> float:
        return self.low[2]

    @property
    def top(self) -> float:
        return self.high[2]


def facts_of(
    objects: Sequence[ObjectRecord],
    latest: Mapping[str, ObservationRecord],
    agent: str,
    tolerances: FactTolerances = DEFAULT_TOLERANCES,
) -> frozenset[Fact]:
    """The facts that hold of ``objects`` at their ``latest`` observations (``store.observations.latest()``,
    entity name -> record) and of the hand of ``agent`` (hand_empty when it has no observation)."""
    tol = tolerances
    hand = latest.get(agent)
    held_by_hand = hand.held_object if hand is not None and hand.suction is not False else None
    extents = {o.name: _extent(o, latest[o.name]) for o in objects if o.name in latest}
    records = {o.name: o for o in objects}
    held = {n for n in extents if n == held_by_hand or latest[n].held}
    facts: set[Fact] = set()
    if held_by_hand is not None:
        facts.add(Fact("holding", (held_by_hand,)))
    else:
        facts.add(HAND_EMPTY)
    supports: dict[str, str] = {}  # x -> the y it is on
    for x, ex in extents.items():
        if records[x].fixed or x in held:
            continue
        below = [
            y
            for y, ey in extents.items()
            if y != x and y not in held and abs(ex.bottom - ey.top) <= tol.vertical and _over(ex.centre, ey, tol)
        ]
        if below:  # the highest top it could rest on
            y = max(below, key=lambda b: extents[b].top)
            supports[x] = y
            facts.add(Fact("on", (x, y)))
        elif abs(ex.bottom - tol.table_z) <= tol.vertical:
            facts.add(Fact("on_table", (x,)))
    covered = set(supports.values())
    for x in extents:
        if not records[x].fixed and x not in held and x not in covered:
            facts.add(Fact("clear", (x,)))
    for fixture in objects:
        if not fixture.fixed or not fixture.places or fixture.name not in latest:
            continue
        pose = latest[fixture.name]
        for place, p_O in fixture.places:
            p_W = _to_world(pose.translation, pose.orientation, p_O)
            for x, ex in extents.items():
                if records[x].fixed or x in held:
                    continue
                horizontal = max(abs(ex.centre[0] - p_W[0]), abs(ex.centre[1] - p_W[1]))
                if horizontal <= tol.place_horizontal and abs(ex.bottom - p_W[2]) <= tol.place_vertical:
                    facts.add(Fact("at", (x, f"{fixture.name}{PLACE_SEPARATOR}{place}")))
    return frozenset(facts)


def _over(point: Vector3, below: _Extent, tol: FactTolerances) -> bool:
    m = tol.footprint_margin
    return below.low[0] - m <= point[0] <= below.high[0] + m and below.low[1] - m <= point[1] <= below.high[1] + m


def _extent(obj: ObjectRecord, pose: ObservationRecord) -> _Extent:
    """``obj``'s bounding box (a mesh's points, else centroid ± size / 2, in O) turned into W."""
    if obj.shape == "mesh" and obj.mesh:  # a box's or cylinder's mesh is a few surface points
        corners_O: list[Vector3] = list(obj.mesh)
    else:
        half = [s / 2.0 for s in obj.size]
        cx, cy, cz = obj.centroid
        corners_O = [
            (cx + sx * half[0], cy + sy * half[1], cz + sz * half[2])
            for sx in (-1, 1)
            for sy in (-1, 1)
            for sz in (-1, 1)
        ]
    points = [_to_world(pose.translation, pose.orientation, p) for p in corners_O]
    low = (min(p[0] for p in points), min(p[1] for p in points), min(p[2] for p in points))
    high = (max(p[0] for p in points), max(p[1] for p in points), max(p[2] for p in points))
    centre = ((low[0] + high[0]) / 2.0, (low[1] + high[1]) / 2.0, (low[2] + high[2]) / 2.0)
    return _Extent(low, high, centre)


def _to_world(p_WO: Vector3, q_WO: Quaternion, p_O: Vector3) -> Vector3:
    """p_W = X_WO * p_O, the quaternion (x, y, z, w) normalised (plain maths: no Drake for facts)."""
    x, y, z, w = q_WO
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    px, py, pz = p_O
    # v' = v + 2w (u × v) + 2 u × (u × v), u = (x, y, z)
    cx, cy, cz = y * pz - z * py, z * px - x * pz, x * py - y * px
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (
        p_WO[0] + px + 2 * (w * cx + ccx),
        p_WO[1] + py + 2 * (w * cy + ccy),
        p_WO[2] + pz + 2 * (w * cz + ccz),
    )
