from __future__ import annotations

import math

import pytest

from instructo.api import commands
from instructo.api.commands import ObjectCatalog, call_signature
from instructo.errors import ValidationError
from instructo.kg.records import ObjectRecord, SkillKind, SkillRecord

CATALOG = ObjectCatalog(
    [ObjectRecord(n, c, (0.04, 0.04, 0.05)) for n, c in [("red", "red"), ("brick7", "green"), ("blue", "blue")]]
)
ALIGN = SkillRecord(
    "AlignBrick",
    SkillKind.CUSTOM,
    "AlignBrick()",
    roles=("red", "brick7"),
    params={"role_colors": {"red": "red", "brick7": "green"}},
)
LIBRARY = {
    "AlignBrick": ALIGN,
    "pickup_brick": SkillRecord("pickup_brick", SkillKind.COMPOSITE, "pickup_brick(obj)"),
}


def test_units_become_si_in_one_place():
    move = commands.move_hand(orientation=[0, 0, -90], translation=[0, 20, 0])
    assert move.params["translation"] == [0.0, 0.2, 0.0]
    assert move.params["orientation"][2] == pytest.approx(-math.pi / 2)
    assert move.signature == "move_hand(orientation=[0, 0, -90], translation=[0, 20, 0])"
    pick = commands.pickup_brick(CATALOG, "red", offset=3)
    assert pick.params == {"offset": 0.03} and pick.objects == (("target", "red"),)
    assert pick.signature == "pickup_brick('red', offset=3)"


def test_objects_by_name_or_color_case_insensitive():
    assert commands.move_by_object(CATALOG, "Green", [0, 0, -5]).objects == (("reference", "brick7"),)
    assert commands.move_by_object(CATALOG, "brick7").objects == (("reference", "brick7"),)


@pytest.mark.parametrize(
    "call, message",
    [
        (
            lambda: commands.pickup_brick(CATALOG, "pink"),
            r"unknown object 'pink'; known: blue, brick7 \(green\), red",
        ),
        (lambda: commands.pickup_brick(CATALOG, 3), "must be an object's name or color"),
        (lambda: commands.pickup_brick(CATALOG, "red", offset=-1), "offset must be from 0 to 30 cm, got -1"),
        (lambda: commands.pickup_brick(CATALOG, "red", offset="3"), "offset must be a number of cm"),
        (lambda: commands.pickup_brick(CATALOG, "red", offset=math.nan), "offset must be a number"),
        (lambda: commands.pickup_brick(CATALOG, "red", offset=True), "offset must be a number"),
        (lambda: commands.move_hand(translation=[0, 0]), r"translation must be 3 numbers \[x, y, z\] in cm"),
        (lambda: commands.move_hand(translation=[0, 300, 0]), "from -100 to 100 cm, got 300"),
        (lambda: commands.drop_brick(orientation=[0, 0, 270]), "from -180 to 180 degrees"),
        (lambda: commands.show_last_n_tasks(0), "n must be a whole number from 1"),
        (lambda: commands.save_last_n_tasks(LIBRARY, "Align Brick", 3), "a skill name is a letter then"),
        (
            lambda: commands.save_last_n_tasks(LIBRARY, "AlignBrick", 3),
            "already has a skill named 'AlignBrick'",
        ),
        (lambda: commands.save_last_n_tasks(LIBRARY, "class", 3), "a skill name"),
    ],
)
def test_bad_arguments_say_what_is_allowed(call, message):
    with pytest.raises(ValidationError, match=message):
        call()


def test_ambiguous_color_asks_for_a_name():
    catalog = ObjectCatalog([ObjectRecord("a", "red", (1, 1, 1)), ObjectRecord("b", "red", (1, 1, 1))])
    with pytest.raises(ValidationError, match="2 objects are red: a, b; name one of them"):
        catalog.resolve("red")


def test_skill_mapping_by_role_name_or_color():
    run = commands.do_skill_from_library(CATALOG, LIBRARY, "AlignBrick", {"green": "blue"})
    assert run.skill == "AlignBrick"
    assert run.objects == (("red", "red"), ("brick7", "blue"))
    assert run.signature == "do_skill_from_library('AlignBrick', {'green': 'blue'})"


@pytest.mark.parametrize(
    "name, mapping, message",
    [
        ("Nope", {}, "no saved skill named 'Nope'; saved skills: AlignBrick"),
        ("pickup_brick", {}, "pickup_brick is a built-in composite skill: call it directly"),
        ("AlignBrick", {"yellow": "blue"}, r"no role 'yellow'; its roles are red, brick7 \(green\)"),
        ("AlignBrick", {"red": "pink"}, "unknown object for 'red' 'pink'"),
        ("AlignBrick", {"red": "green"}, "brick7 cannot play both 'red' and 'brick7'"),
        ("AlignBrick", ["red"], "the mapping must be a dict"),
    ],
)
def test_bad_skill_calls_are_refused(name, mapping, message):
    with pytest.raises(ValidationError, match=message):
        commands.do_skill_from_library(CATALOG, LIBRARY, name, mapping)


def test_call_signature_prints_literals_as_typed():
    assert call_signature("f", ["a", (1, 2.5)], {"m": {"x": "y"}}) == "f('a', [1, 2.5], m={'x': 'y'})"


def test_zero_vectors_are_left_out_of_signatures_as_the_defaults_they_are():
    assert commands.drop_brick(offset=3).signature == "drop_brick(offset=3)"
    assert commands.drop_brick([0, 0, 90], 2).signature == "drop_brick(orientation=[0, 0, 90], offset=2)"
    assert commands.move_hand(translation=[0, 0, 5]).signature == "move_hand(translation=[0, 0, 5])"
    assert commands.move_hand().signature == "move_hand()"
