"""parse_goal: the forms a goal may take, and what it refuses."""

from __future__ import annotations

import pytest

from instructo.errors import PlanningError
from instructo.plan import FORMS, parse_goal
from tests.plan.blocks import facts

OBJECTS = ("red", "green", "blue", "yellow")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("red on blue, green on yellow", ("on(red, blue)", "on(green, yellow)")),
        ("red on blue on yellow", ("on(red, blue)", "on(blue, yellow)")),
        ("red on blue and green on yellow", ("on(red, blue)", "on(green, yellow)")),
        ("the red on the blue", ("on(red, blue)",)),
        ("red on the table, blue on red", ("on_table(red)", "on(blue, red)")),
        ("green on red on table", ("on(green, red)", "on_table(red)")),
        ("on(red, blue), on(blue, yellow)", ("on(red, blue)", "on(blue, yellow)")),
        ("on(red,blue) and hand_empty", ("on(red, blue)", "hand_empty")),
        ("clear(red), hand_empty()", ("clear(red)", "hand_empty")),
        (["on(red, blue)", "green on yellow"], ("on(red, blue)", "on(green, yellow)")),
        ("  red  on  blue ,  ", ("on(red, blue)",)),
    ],
)
def test_a_goal_reads_as_facts(text: str | list[str], expected: tuple[str, ...]):
    assert parse_goal(text, OBJECTS) == facts(*expected)


def test_an_object_named_table_is_an_object():
    assert parse_goal("red on table", ("red", "table")) == facts("on(red, table)")


@pytest.mark.parametrize(
    "text",
    ["red over blue", "red on", "on blue", "red blue", "on(red, blue", "red on blue on", "on(red, 3)", "red"],
)
def test_text_that_is_no_fact_is_refused_with_the_forms_allowed(text: str):
    with pytest.raises(PlanningError) as refused:
        parse_goal(text, OBJECTS)
    assert refused.value.kind == "unreadable"
    assert "cannot read" in str(refused.value) and all(form in str(refused.value) for form in FORMS)


def test_an_empty_goal_is_refused():
    for text in ("", " , ", []):
        with pytest.raises(PlanningError, match="the goal is empty; write facts as"):
            parse_goal(text, OBJECTS)


def test_an_unknown_object_is_refused_with_the_known_ones():
    with pytest.raises(PlanningError) as refused:
        parse_goal("pink on blue", OBJECTS)
    assert str(refused.value) == "unknown object 'pink' in on(pink, blue); known: blue, green, red, yellow"
    assert refused.value.facts == ("on(pink, blue)",)
    with pytest.raises(PlanningError, match="unknown object 'pink' in at\\(red, pink\\)"):
        parse_goal(["at(red, pink)"], OBJECTS)
