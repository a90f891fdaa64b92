"""Facts from the world model: fast cases on made-up records, and one stack on the real twin."""

from __future__ import annotations

import math

import pytest

from instructo.errors import ValidationError
from instructo.kg.records import ObjectRecord, ObservationRecord
from instructo.skills.facts import HAND_EMPTY, Fact, FactTolerances, facts_of

SHORT = (0.04, 0.04, 0.05)
TRAY = ObjectRecord(
    "tray",
    "gray",
    (0.30, 0.20, 0.02),
    fixed=True,
    places=(("slot1", (-0.10, 0.05, 0.01)), ("slot2", (0.0, 0.05, 0.01))),
)
PUCK = ObjectRecord("puck_red", "red", (0.04, 0.04, 0.03), shape="cylinder")
BRICKS = [ObjectRecord(n, n, SHORT) for n in ("red", "blue", "green")]


def seen(entity: str, x: float, y: float, z: float, *, yaw_deg: float = 0.0, **kw: object) -> ObservationRecord:
    half = math.radians(yaw_deg) / 2
    q = (0.0, 0.0, math.sin(half), math.cos(half))
    return ObservationRecord(entity, 0.0, 0.0, (x, y, z), q, **kw)  # type: ignore[arg-type]


def hand(held: str | None = None) -> ObservationRecord:
    return seen("panda", 0.45, 0.0, 0.3, suction=held is not None, held_object=held)


def test_a_stack_on_the_table():
    latest = {
        "panda": hand(),
        "blue": seen("blue", 0.55, -0.2, 0.025),
        "red": seen("red", 0.552, -0.198, 0.0755, yaw_deg=30),  # a little off, turned
        "green": seen("green", 0.55, 0.0, 0.025),
    }
    facts = facts_of(BRICKS, latest, "panda")
    assert {str(f) for f in facts} == {
        "hand_empty",
        "on(red, blue)",
        "on_table(blue)",
        "on_table(green)",
        "clear(red)",
        "clear(green)",
    }


def test_a_held_brick_is_on_nothing_and_not_clear():
    latest = {
        "panda": hand("red"),
        "red": seen("red", 0.5, 0.0, 0.2, held=True),
        "blue": seen("blue", 0.55, -0.2, 0.025),
    }
    facts = facts_of(BRICKS, latest, "panda")
    assert Fact("holding", ("red",)) in facts and HAND_EMPTY not in facts
    assert not {f for f in facts if "red" in f.args} - {Fact("holding", ("red",))}
    assert Fact("clear", ("blue",)) in facts and Fact("on_table", ("blue",)) in facts


def test_beside_or_floating_is_not_on():
    latest = {
        "blue": seen("blue", 0.55, -0.2, 0.025),
        "red": seen("red", 0.55, -0.15, 0.075),  # high enough, but 5 cm to the side
        "green": seen("green", 0.55, -0.2, 0.11),  # over blue, but 3.5 cm above its top
    }
    facts = facts_of(BRICKS, latest, "panda")
    assert not {f for f in facts if f.predicate == "on"}
    assert Fact("clear", ("blue",)) in facts and Fact("on_table", ("red",)) not in facts
    assert HAND_EMPTY in facts  # no agent observation: nothing is held


def test_tolerances_are_one_place():
    latest = {"blue": seen("blue", 0.55, -0.2, 0.025), "red": seen("red", 0.55, -0.2, 0.068)}  # 7 mm low
    assert Fact("on", ("red", "blue")) in facts_of(BRICKS, latest, "panda")
    tight = FactTolerances(vertical=0.005)
    assert Fact("on", ("red", "blue")) not in facts_of(BRICKS, latest, "panda", tight)
    with pytest.raises(ValidationError, match="vertical"):
        FactTolerances(vertical=-1)


def test_a_puck_at_a_place_of_a_fixture_which_is_never_a_subject():
    latest = {"tray": seen("tray", 0.50, -0.15, 0.01), "puck_red": seen("puck_red", 0.402, -0.099, 0.035)}
    facts = facts_of([TRAY, PUCK], latest, "panda")
    assert Fact("at", ("puck_red", "tray.slot1")) in facts
    assert Fact("at", ("puck_red", "tray.slot2")) not in facts
    assert Fact("on", ("puck_red", "tray")) in facts and Fact("clear", ("puck_red",)) in facts
    assert not {f for f in facts if f.args[:1] == ("tray",)}


def test_facts_print_and_parse():
    assert str(Fact("on", ("red", "blue"))) == "on(red, blue)" and str(HAND_EMPTY) == "hand_empty"
    assert str(Fact("at", ("puck_red", "tray.slot1"))) == "at(puck_red, tray.slot1)"
    for text in ("on(red, blue)", "on_table(red)", "clear(red)", "holding(red)", "hand_empty", "at(p, tray.slot1)"):
        assert str(Fact.parse(text)) == text
    assert Fact("on", ("a", "b")).bind({"a": "red"}) == Fact("on", ("red", "b"))
    with pytest.raises(ValidationError, match="not a fact"):
        Fact.parse("on(red blue")
