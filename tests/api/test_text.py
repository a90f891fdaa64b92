from __future__ import annotations

import re

import pytest

from instructo.api.commands import COMMANDS
from instructo.api.text import Call, format_calls, parse
from instructo.errors import ValidationError


def test_calls_with_literal_arguments_are_parsed():
    calls = parse("pickup_brick('red', offset=3); move_by_object('blue', translation=[0, 0, -5])\nstop()", COMMANDS)
    assert calls == [
        Call("pickup_brick", ("red",), {"offset": 3}),
        Call("move_by_object", ("blue",), {"translation": [0, 0, -5]}),
        Call("stop"),
    ]
    assert parse("do_skill_from_library('AlignBrick', {'yellow': 'orange'})", COMMANDS)[0].bound() == {
        "name": "AlignBrick",
        "mapping": {"yellow": "orange"},
    }
    assert format_calls(calls)[1] == "move_by_object('blue', translation=[0, 0, -5])"


@pytest.mark.parametrize(
    "text, message",
    [
        ("import os", "import statements are not instructions"),
        ("__import__('os').system('ls')", "only plain command names"),
        ("os.system('rm -rf /')", "only plain command names"),
        ("eval('1')", "unknown command 'eval'"),
        ("pickup_brick(color)", "arguments must be literals"),
        ("pickup_brick('red', offset=3 * 1000)", "arguments must be literals"),
        ("for i in range(3): stop()", "for statements are not instructions"),
        ("x = stop()", "assign statements"),
        ("pickup_brick(*['red'])", "*args are not allowed"),
        ("pickup_brick(**{'obj': 'red'})", "**kwargs are not allowed"),
        ("pickup_brick('red', speed=3)", "pickup_brick has no argument 'speed'; its arguments: obj, offset"),
        ("stop(1)", "stop takes at most 0 positional arguments"),
        ("pickup_brick({1, 2})", "numbers, strings, lists or dicts"),
        ("pickup_brick('red'", "not a valid instruction"),
        ("", "an empty instruction"),
        ("stop();" * 500, "at most 2000 characters"),
        ("lambda: stop()", "expr statements are not instructions"),
        ("pickup_brick(" + "-" * 1900 + "1)", "not an expression nested too deeply to show"),
        ("stop()\x00", "not a valid instruction"),
    ],
)
def test_anything_but_a_command_call_is_refused(text: str, message: str):
    with pytest.raises(ValidationError, match=re.escape(message)):
        parse(text, COMMANDS)


@pytest.mark.parametrize("text", ["import os", "os.system('x')", "pickup_brick(color)", "for i in x: stop()"])
def test_refusals_name_the_allowed_commands(text: str):
    with pytest.raises(ValidationError, match=re.escape("allowed: pickup_brick(obj, offset), drop_brick(")):
        parse(text, COMMANDS)


def test_negative_numbers_are_literals():
    assert parse("move_hand(translation=[0, -10, 0])", COMMANDS)[0].kwargs == {"translation": [0, -10, 0]}
