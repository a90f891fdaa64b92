"""English through a real Session: the real graph and controller, a kinematic fake robot for speed.

``translate`` changes nothing; ``say`` shows the calls and runs them like typed instructions;
a skill saved a moment ago is understood at once."""

from __future__ import annotations

from pathlib import Path

import pytest

import instructo
from instructo import Session, ValidationError
from instructo.nl import translate_for

from ..fakes import FakeRobot

OBJECTS = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025), "yellow": (0.38, 0.2, 0.05)}


@pytest.fixture
def session(tmp_path: Path, default_is_shared: None):
    with Session(data_dir=tmp_path, robot=FakeRobot(OBJECTS, ticks=1)) as s:
        yield s


def test_translate_runs_nothing(session: Session):
    before, looked = session.local.store.count_tasks(), len(session.local.robot.perception.goals)
    calls = session.translate("pick up the red brick and put it on the blue one")
    assert calls == [
        "pickup_brick('red', offset=3)",
        "move_by_object('blue', translation=[0, 0, 8])",
        "drop_brick(offset=3)",
    ]
    assert session.local.store.count_tasks() == before
    assert len(session.local.robot.perception.goals) == looked  # no goal since the controller's survey


@pytest.mark.parametrize(
    "sentence", ["pick up the red brick and put it on the blue one", "put the red brick on the blue one"]
)
def test_say_shows_and_runs_the_calls(session: Session, capsys: pytest.CaptureFixture[str], sentence: str):
    results = session.say(sentence)
    assert [r.status for r in results] == ["succeeded"] * 3, [r.reason for r in results]
    out = capsys.readouterr().out
    assert ">>> pickup_brick('red', offset=3)" in out and ">>> drop_brick(offset=3)" in out
    assert [t.signature for t in session.local.store.last_tasks(3)] == [
        "pickup_brick('red', offset=3)",
        "move_by_object('blue', translation=[0, 0, 8])",
        "drop_brick(offset=3)",
    ]


def test_it_means_the_brick_of_the_last_task(session: Session):
    session.local.robot.graspable = {"yellow"}  # the fake grasps any graspable brick; make it the one asked for
    session.pickup_brick("yellow")
    assert session.translate("put it on the red brick") == [
        "move_by_object('red', translation=[0, 0, 8])",  # the fake robot's bricks are all 5 cm tall
        "drop_brick(offset=3)",
    ]
    session.drop_brick()
    assert session.translate("pick it up again") == ["pickup_brick('yellow', offset=3)"]


def test_a_skill_saved_during_the_session_is_understood(session: Session):
    session.local.robot.graspable = {"yellow", "blue"}  # (the fake grasps the one nearest its tip)
    session.say("pick up the yellow brick")
    session.say("move the hand 10 cm to the right")
    session.say("drop it")
    saved = session.say("save the last 3 tasks as ShiftRight")
    assert saved[0].ok, saved[0].reason
    assert session.translate("do ShiftRight with the red brick instead of the yellow one") == [
        "do_skill_from_library('ShiftRight', {'yellow': 'red'})"
    ]
    assert session.say("run shift right on the blue brick")[0].ok


def test_say_refuses_with_the_reason_and_writes_nothing(session: Session):
    before = session.local.store.count_tasks()
    with pytest.raises(ValidationError, match=r"no object called 'pink'.*did you mean: pickup_brick"):
        session.say("pick up the pink brick")
    with pytest.raises(ValidationError, match="looks like code"):
        session.say("__import__('os').system('echo hi')")
    assert session.local.store.count_tasks() == before
    refused = session.translate("move the hand 3 metres up")
    assert refused == [] and "not allowed" in refused.reason
    assert "not allowed" in repr(refused)


def test_the_web_console_gets_calls_or_an_abstention(session: Session):
    understood = translate_for(session, "stop")
    assert understood.to_dict()["calls"] == ["stop()"]
    refused = translate_for(session, "tell me a joke").to_dict()
    assert refused["calls"] == [] and refused["reason"]


def test_from_instructo_import_star_brings_translate_and_say():
    assert {"translate", "say"} <= set(instructo.__all__)
    assert instructo.translate.__wrapped__ is Session.translate and instructo.say.__wrapped__ is Session.say
