"""Fast Downward kept warm: its translator's process serves many plans, prints nothing, and comes back."""

from __future__ import annotations

import os
import signal

import pytest

from instructo.errors import PlanningError
from instructo.plan import fast_downward, plan
from tests.plan.blocks import ACTIONS, on_table, tower

BRICKS = ("red", "green", "blue")


def translator_pid() -> int:
    process = fast_downward._translator()._process
    assert process is not None and process.poll() is None
    return process.pid


def test_one_translator_process_serves_every_plan():
    plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)
    first = translator_pid()
    for size in (2, 3):
        plan(BRICKS[:size], on_table(*BRICKS[:size]), tower(*BRICKS[:size]), ACTIONS)
    assert translator_pid() == first


def test_the_translators_progress_does_not_reach_the_users_terminal(capfd: pytest.CaptureFixture[str]):
    fast_downward.stop_translator()  # the start, too, prints nothing
    plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)
    out, err = capfd.readouterr()
    assert out == ""
    assert "Translating" not in err and "Done!" not in err


def test_a_killed_translator_is_started_again_by_the_next_plan():
    plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)
    killed = translator_pid()
    os.kill(killed, signal.SIGKILL)
    os.waitpid(killed, 0)
    assert len(plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)) == 4
    assert translator_pid() != killed


def test_a_translator_that_dies_during_a_plan_fails_that_plan_with_a_reason(monkeypatch: pytest.MonkeyPatch):
    plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)
    translator = fast_downward._translator()
    dying = translator._process
    assert dying is not None
    monkeypatch.setattr(translator, "_running", lambda deadline: dying)
    os.kill(dying.pid, signal.SIGKILL)
    dying.wait()
    with pytest.raises(PlanningError, match="translator stopped") as refused:
        plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)
    assert refused.value.kind == "planner"
    monkeypatch.undo()
    assert len(plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)) == 4


def test_stopping_the_translator_ends_its_process():
    plan(BRICKS, on_table(*BRICKS), tower(*BRICKS), ACTIONS)
    process = fast_downward._translator()._process
    assert process is not None
    fast_downward.stop_translator()
    assert process.poll() is not None
    assert fast_downward._translator()._process is None
