"""Model-made calls must be grounded in the sentence; the labelled calls of both bench sets are."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from instructo.nl.grounding import ungrounded

from .conftest import scene

BENCH = Path(__file__).parents[2] / "bench"


@pytest.mark.parametrize("name", ["nl_cases.yaml", "nl_holdout.yaml"])
def test_every_labelled_call_is_grounded(name: str):
    for case in yaml.safe_load((BENCH / name).read_text()):
        if case["expect"]:
            vocabulary = scene(held=case.get("held"), last=tuple(case.get("last", ())))
            assert ungrounded(case["text"], case["expect"], vocabulary) is None, case["text"]


@pytest.mark.parametrize(
    ("text", "calls", "why"),
    [
        ("tell me a joke", ["pickup_brick('red', offset=3)"], "acts on 'red', which the sentence does not name"),
        ("pick up the pink brick", ["pickup_brick('purple', offset=3)"], "does not name"),
        ("move the hand up a bit", ["move_hand(translation=[0, 0, 7])"], "uses 7"),
        ("what is the capital of France", ["save_last_n_tasks('AlignBrick2', 5)"], "names 'AlignBrick2'"),
        ("run it", ["do_skill_from_library('AlignBrick', {})"], "names 'AlignBrick'"),
    ],
)
def test_made_up_objects_skills_and_numbers_are_caught(text: str, calls: list[str], why: str):
    assert why in (ungrounded(text, calls, scene()) or "")


def test_it_may_mean_the_held_brick():
    assert ungrounded("put it down", ["drop_brick(offset=3)"], scene(held="red")) is None
    assert ungrounded("pick it up again", ["pickup_brick('green', offset=3)"], scene(last=("green",))) is None
    assert ungrounded("pick it up again", ["pickup_brick('red', offset=3)"], scene(last=("green",))) is not None
