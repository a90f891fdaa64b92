"""The slot parser on its own: numbers and units, directions, objects and what it cannot place."""

from __future__ import annotations

import pytest

from instructo.nl.slots import parse_slots

from .conftest import custom_skill, scene, tray_cell


@pytest.mark.parametrize(
    ("text", "translation"),
    [
        ("5 cm to the left", (0, 5, 0)),
        ("left 5 cm", (0, 5, 0)),
        ("left by 5cm", (0, 5, 0)),
        ("7 mm right", (0, -0.7, 0)),
        ("0.25 m forward", (25, 0, 0)),
        ("ahead 1 metre", (100, 0, 0)),
        ("3 cm back", (-3, 0, 0)),
        ("4 cm toward the robot", (-4, 0, 0)),
        ("up twenty five centimetres", (0, 0, 25)),
        ("6 cm down and 2 cm left", (0, 2, -6)),
        ("raise it 4 cm", (0, 0, 4)),
        ("lower it 4 cm", (0, 0, -4)),
        ("5 cm along -z", (0, 0, -5)),
    ],
)
def test_distances_pair_with_directions(text: str, translation):
    slots = parse_slots(text, scene())
    assert slots.translation == pytest.approx(translation) and slots.moves >= 1


def test_a_direction_without_a_distance_is_kept_apart():
    slots = parse_slots("move a bit to the left", scene())
    assert slots.moves == 0 and slots.bare_directions == ("left",)
    assert parse_slots("pick the red brick up", scene()).bare_directions == ()  # "pick ... up" is no direction


def test_angles_signs_and_axes():
    assert parse_slots("rotate 30 degrees clockwise", scene()).rotation == (0, 0, -30)
    assert parse_slots("rotate 30 degrees counter-clockwise", scene()).rotation == (0, 0, 30)
    assert parse_slots("turn 15 degrees about the y axis", scene()).rotation == (0, 15, 0)
    assert parse_slots("pitch the hand 10 degrees", scene()).rotation == (0, 10, 0)
    assert parse_slots("rotate it 90", scene()).rotation == (0, 0, 90)  # the API's unit: degrees
    assert parse_slots("a half turn", scene()).rotation == (0, 0, 180)


def test_objects_with_the_relation_they_stand_in():
    slots = parse_slots("put the yellow brick on top of the red one", scene())
    assert [(m.name, m.relation) for m in slots.objects] == [("yellow", "direct"), ("red", "on")]
    slots = parse_slots("move 5 cm to the left of the blue brick", scene())
    assert [(m.name, m.relation) for m in slots.objects] == [("blue", "ref")]


def test_what_cannot_be_placed_is_reported():
    assert parse_slots("grab the magenta block", scene()).unknown_objects == ("magenta",)
    assert parse_slots("do FlipItOver now", scene()).unknown_skills == ("FlipItOver",)
    assert parse_slots("do AlignBrick", scene()).skills == ("AlignBrick",)
    assert parse_slots("lift the red brick", scene(skills=(custom_skill("Lift", "red"),))).skills == ()


def test_pronouns_counts_and_new_names():
    assert parse_slots("pick it up", scene()).pronoun
    assert parse_slots("move 5 cm above that brick", scene()).pronoun_relation
    assert parse_slots("the brick you are holding", scene()).held_reference
    slots = parse_slots("save the last seven tasks as stack two", scene())
    assert (slots.count, slots.skill_name) == (7, "StackTwo")
    assert parse_slots("save it under the name 'Tower'", scene()).skill_name == "Tower"


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("pick up the crate", "crate"),  # by name first
        ("pick up the red puck", "puck_red"),  # colour and shape word
        ("pick up the blue one", "puck_blue"),  # colour alone, where one object has it
        ("pick up the tall cylinder", "column"),  # shape word and size
        ("pick up the tall one", "column"),  # size alone: the tallest of the movable objects
        ("pick up the box", "crate"),  # among several shapes a box word is a shape; the tray is a fixture
        ("grab the red brick", "puck_red"),  # a shape no red object has is a loose word, not a refusal
    ],
)
def test_objects_are_grounded_by_name_colour_shape_word_and_size(text: str, name: str):
    slots = parse_slots(text, tray_cell())
    assert [m.name for m in slots.objects] == [name] and not slots.ambiguous_objects and not slots.pronoun


@pytest.mark.parametrize(
    ("text", "names", "described"),
    [
        ("pick up the puck", ("column", "puck_blue", "puck_red"), "cylinders"),
        ("pick up the short cylinder", ("puck_blue", "puck_red"), "shortest cylinders"),
    ],
)
def test_two_objects_that_fit_are_asked_about(text: str, names: tuple[str, ...], described: str):
    slots = parse_slots(text, tray_cell())
    assert not slots.objects
    assert [(a.names, a.described) for a in slots.ambiguous_objects] == [(names, described)]


def test_among_boxes_alone_a_box_word_is_the_brick_named_before_and_the_tall_one_is_asked_about():
    slots = parse_slots("put it on the brick", scene())
    assert not slots.objects and slots.pronoun
    tall = parse_slots("pick up the tall one", scene())  # the paper's bricks: three are 10 cm tall
    assert [(a.names, a.described) for a in tall.ambiguous_objects] == [(("orange", "purple", "yellow"), "the tallest")]
