from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import pytest

from instructo.api.commands import COMMANDS, ObjectCatalog, command
from instructo.api.spec import CommandSpec, CommandTable, Instruction, Number, Param, Shown, Unit, call_signature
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


@dataclass(frozen=True)
class World:
    catalog: ObjectCatalog
    library: Mapping[str, SkillRecord]
    commands: CommandTable = COMMANDS


WORLD = World(CATALOG, LIBRARY)


def make(name: str, *args: Any, **kwargs: Any) -> Instruction:
    """What the table makes of a call, against WORLD (the Session, parser and service all use this)."""
    spec = command(name)
    return spec.instruction(WORLD, spec.bind(args, kwargs))


def test_units_become_si_in_one_place():
    move = make("move_hand", orientation=[0, 0, -90], translation=[0, 20, 0])
    assert move.params["translation"] == [0.0, 0.2, 0.0]
    assert move.params["orientation"][2] == pytest.approx(-math.pi / 2)
    assert move.signature == "move_hand(orientation=[0, 0, -90], translation=[0, 20, 0])"
    pick = make("pickup_brick", "red", offset=3)
    assert pick.params == {"offset": 0.03} and pick.objects == (("target", "red"),)
    assert pick.signature == "pickup_brick('red', offset=3)"


def test_objects_by_name_or_color_case_insensitive():
    assert make("move_by_object", "Green", [0, 0, -5]).objects == (("reference", "brick7"),)
    assert make("move_by_object", "brick7").objects == (("reference", "brick7"),)


@pytest.mark.parametrize(
    "call, message",
    [
        (
            lambda: make("pickup_brick", "pink"),
            r"unknown object 'pink'; known: blue, brick7 \(green\), red",
        ),
        (lambda: make("pickup_brick", 3), "must be an object's name or color"),
        (lambda: make("pickup_brick", "red", offset=-1), "offset must be from 0 to 30 cm, got -1"),
        (lambda: make("pickup_brick", "red", offset="3"), "offset must be a number of cm"),
        (lambda: make("pickup_brick", "red", offset=math.nan), "offset must be a number"),
        (lambda: make("pickup_brick", "red", offset=True), "offset must be a number"),
        (lambda: make("move_hand", translation=[0, 0]), r"translation must be 3 numbers \[x, y, z\] in cm"),
        (lambda: make("move_hand", translation=[0, 300, 0]), "from -100 to 100 cm, got 300"),
        (lambda: make("drop_brick", orientation=[0, 0, 270]), "from -180 to 180 degrees"),
        (lambda: make("show_last_n_tasks", 0), "n must be a whole number from 1"),
        (lambda: make("save_last_n_tasks", "Align Brick", 3), "a skill name is a letter then"),
        (
            lambda: make("save_last_n_tasks", "AlignBrick", 3),
            "already has a skill named 'AlignBrick'",
        ),
        (lambda: make("save_last_n_tasks", "class", 3), "a skill name"),
        (lambda: make("show_last_n_tasks", 3, mine=1), "mine must be True or False, got 1"),
        (lambda: make("save_last_n_tasks", "Mine", 3, "yes"), "everyone must be True or False, got 'yes'"),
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
    run = make("do_skill_from_library", "AlignBrick", {"green": "blue"})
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
        make("do_skill_from_library", name, mapping)


def test_call_signature_prints_literals_as_typed():
    assert call_signature("f", ["a", (1, 2.5)], {"m": {"x": "y"}}) == "f('a', [1, 2.5], m={'x': 'y'})"


def test_zero_vectors_are_left_out_of_signatures_as_the_defaults_they_are():
    assert make("drop_brick", offset=3).signature == "drop_brick(offset=3)"
    assert make("drop_brick", [0, 0, 90], 2).signature == "drop_brick(orientation=[0, 0, 90], offset=2)"
    assert make("move_hand", translation=[0, 0, 5]).signature == "move_hand(translation=[0, 0, 5])"
    assert make("move_hand").signature == "move_hand()"


def test_the_mine_and_everyone_options_are_flags_shown_only_when_set():
    assert make("show_last_n_tasks", 5).signature == "show_last_n_tasks(5)"
    shown = make("show_last_n_tasks", 5, mine=True)
    assert shown.signature == "show_last_n_tasks(5, mine=True)" and shown.params == {"n": 5, "mine": True}
    assert make("save_last_n_tasks", "Mine", 2, everyone=False).signature == "save_last_n_tasks('Mine', 2)"
    assert command("show_last_n_tasks").body_schema()["properties"]["mine"]["type"] == "boolean"


# --- a command is declared once ------------------------------------------------------------------


def test_a_new_spec_appears_in_every_surface_with_its_type(tmp_path):
    """A throwaway command in a table of its own: one spec, and every surface knows it."""
    import inspect

    from fastapi.testclient import TestClient

    from instructo import Session
    from instructo.api.default import bare_functions
    from instructo.api.text import parse
    from instructo.nl.llm import answer_schema, system_prompt
    from instructo.nl.translation import canonical, check_calls
    from instructo.nl.vocabulary import Vocabulary
    from instructo.server.app import create_app

    from ..fakes import FakeRobot

    spec = CommandSpec(
        "wave_hand",
        "Wave the hand ``times`` times, ``height`` cm high.",
        (Param("height", Number(1, 20, Unit.CM), 5, Shown.KEYWORD, "cm"),),
    )
    table = COMMANDS.extended(spec)
    assert "wave_hand" not in COMMANDS  # the default table is frozen: a table of its own has it
    vocabulary = Vocabulary(commands=table)
    with Session(
        data_dir=tmp_path, robot=FakeRobot({"red": (0.5, 0.0, 0.025)}, ticks=1), echo=False, commands=table
    ) as s:
        assert str(inspect.signature(s.wave_hand)) == (
            "(height: 'float' = 5, *, wait: 'bool' = True, strict: 'bool' = False) -> 'TaskResult'"
        )
        assert inspect.getdoc(s.wave_hand) == spec.doc and "wave_hand" in dir(s)
        function = bare_functions(lambda: s, table)["wave_hand"]
        assert inspect.signature(function).return_annotation == "TaskResult"
        assert [c.name for c in parse("wave_hand(height=7)", table)] == ["wave_hand"]
        with pytest.raises(ValidationError, match="unknown command 'wave_hand'"):
            parse("wave_hand(height=7)", COMMANDS)  # not in the default table
        assert check_calls(["wave_hand(height=7)"], vocabulary) == ("wave_hand(height=7)",)
        assert canonical(["wave_hand()"], table) == canonical(["wave_hand(height=5)"], table)
        with pytest.raises(ValidationError, match="height must be from 1 to 20 cm, got 50"):
            check_calls(["wave_hand(height=50)"], vocabulary)
        assert "- wave_hand(height=5): Wave the hand ``times`` times, ``height`` cm high." in system_prompt(table)
        options = answer_schema(vocabulary)["properties"]["calls"]["items"]["anyOf"]
        assert any(o["properties"]["command"] == {"type": "string", "enum": ["wave_hand"]} for o in options)
        s.local.store.add_skill(SkillRecord("wave_hand", SkillKind.COMPOSITE, "wave_hand()"))  # its skill
        listed = {row["name"]: row for row in s.skills()}
        assert listed["wave_hand"]["signature"] == "wave_hand(height=5)"  # the spec's, not the record's
        assert listed["wave_hand"]["description"] == spec.summary
        queued = s.wave_hand(height=7, wait=False)
        assert queued.signature == "wave_hand(height=7)"
        assert s.local.store.task(queued.element_id).params == {"height": 0.07}
        client = TestClient(create_app(s, token="t" * 32), base_url="http://localhost")
        headers = {"Authorization": "Bearer " + "t" * 32}
        document = client.get("/openapi.json", headers=headers).json()
        info = client.get("/api/info", headers=headers).json()
    assert {"name": "wave_hand", "params": ["height"], "signature": "wave_hand(height=5)"}.items() <= next(
        c for c in info["commands"] if c["name"] == "wave_hand"
    ).items()
    body = document["paths"]["/api/commands/wave_hand"]["post"]["requestBody"]["content"]["application/json"]
    assert body["schema"]["properties"]["height"] == {
        "type": "number",
        "minimum": 1,
        "maximum": 20,
        "description": "cm",
        "default": 5,
    }
    assert body["schema"]["additionalProperties"] is False


def test_a_table_refuses_a_command_declared_twice_and_names_that_are_not_python():
    with pytest.raises(ValidationError, match="a command named 'stop' is declared twice"):
        COMMANDS.extended(CommandSpec("stop", "again"))
    with pytest.raises(ValidationError, match="a command name is a public Python name, got '_hidden'"):
        CommandSpec("_hidden", "no")
    assert isinstance(COMMANDS, CommandTable) and not hasattr(COMMANDS, "register")


def test_the_generated_session_methods_are_the_tables():
    """api/methods.py is what the generator writes now (run python -m instructo.api.methodgen after a change)."""
    from instructo.api import methodgen
    from instructo.api.session import Session

    assert methodgen.TARGET.read_text() == methodgen.formatted(methodgen.render()), (
        "api/methods.py is stale: run python -m instructo.api.methodgen"
    )
    import inspect

    assert str(inspect.signature(Session.pickup_brick)) == (
        "(self, obj: 'str', offset: 'float' = 3, *, wait: 'bool' = True, strict: 'bool' = False) -> 'TaskResult'"
    )
    for name, spec in COMMANDS.items():
        method = getattr(Session, name)
        assert inspect.getdoc(method) == inspect.cleandoc(spec.doc)
        assert [p for p in inspect.signature(method).parameters][1:] == [p.name for p in spec.python_parameters()]


def test_the_openapi_bodies_are_exact():
    schema = command("pickup_brick").body_schema()
    assert schema["required"] == ["obj"] and schema["additionalProperties"] is False
    assert schema["properties"]["offset"] | {} == {
        "type": "number",
        "minimum": 0.0,
        "maximum": 30.0,
        "description": schema["properties"]["offset"]["description"],
        "default": 3,
    }
    translation = command("move_hand").body_schema()["properties"]["translation"]
    assert translation["items"] == {"type": "number", "minimum": -100.0, "maximum": 100.0}
    assert translation["minItems"] == translation["maxItems"] == 3
    assert command("show_last_n_tasks").body_schema()["properties"]["n"]["maximum"] == 10_000


def test_the_base_skill_instructions_are_tasks_of_their_own_skills():
    assert make("grasp") == Instruction("grasp", "grasp()", {}, ())
    assert make("release") == Instruction("release", "release()", {}, ())
    assert make("locate", "Green") == Instruction("locate", "locate('Green')", {}, (("target", "brick7"),))
    with pytest.raises(ValidationError, match="unknown object 'pink'; known: blue, brick7 \\(green\\), red"):
        make("locate", "pink")
    with pytest.raises(ValidationError, match="grasp takes at most 0 positional arguments"):
        make("grasp", "red")


@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("blue", "the name of an object \\(blue\\)"),
        ("Brick7", "the name of an object \\(brick7\\)"),
        ("green", "a color \\(of brick7\\)"),
        ("pink", "a color"),
        ("grasp", "a command \\(grasp\\)"),
        ("Move_Hand", "a command \\(move_hand\\)"),
    ],
)
def test_a_skill_may_not_be_named_like_an_object_a_color_or_a_command(name: str, why: str):
    with pytest.raises(ValidationError, match=f"a skill may not be named '{name}': that is {why}, and instructions"):
        make("save_last_n_tasks", name, 1)
    assert make("save_last_n_tasks", "BlueTower", 1).params == {"name": "BlueTower", "n": 1, "everyone": False}


def test_forget_skill_takes_a_saved_skill_and_refuses_a_built_in_one():
    forget = make("forget_skill", "AlignBrick")
    assert forget.skill == "forget_skill" and forget.signature == "forget_skill('AlignBrick')"
    assert forget.params["name"] is ALIGN
    with pytest.raises(ValidationError, match="pickup_brick is a built-in composite skill and cannot be removed"):
        make("forget_skill", "pickup_brick")
    with pytest.raises(ValidationError, match="no saved skill named 'Nope'; saved skills: AlignBrick"):
        make("forget_skill", "Nope")


def test_a_translation_under_a_centimetre_on_every_axis_warns_in_cm(caplog: pytest.LogCaptureFixture):
    with caplog.at_level("WARNING", logger="instructo"):
        assert make("move_hand", translation=[0, 0, 0.08]).params["translation"] == [0.0, 0.0, 0.0008]
    assert "translation=[0, 0, 0.08] is in cm" in caplog.text and "that is [0.0, 0.0, 8.0]" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="instructo"):
        make("move_hand", translation=[0, 0, 0.5])  # half a centimetre on purpose: still said, once
        make("move_hand", translation=[0, 0, 3])
        make("move_hand", translation=[0, 0, 0])
        make("drop_brick", orientation=[0, 0, 0.5])  # degrees: no such mistake to suspect
    assert caplog.text.count("is in cm") == 1
