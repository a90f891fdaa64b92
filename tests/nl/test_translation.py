"""The check every call passes: the typed instructions' own parse and validation, writing nothing."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from instructo.errors import ValidationError
from instructo.nl import canonical, check_calls
from instructo.nl.retrieval import BANK_COLORS, load_bank
from instructo.nl.slots import split_words

from .conftest import scene

BENCH = Path(__file__).parents[2] / "bench"


def test_good_calls_come_back_in_the_api_syntax():
    assert check_calls(["pickup_brick('red')", "move_hand(translation=[0, 0, 5.0])"], scene()) == (
        "pickup_brick('red')",
        "move_hand(translation=[0, 0, 5.0])",
    )


@pytest.mark.parametrize(
    ("call", "message"),
    [
        ("pickup_brick('pink')", "unknown object 'pink'"),
        ("move_hand(translation=[0, 0, 500])", "from -100 to 100 cm"),
        ("drop_brick(offset=-1)", "offset must be from 0 to 30 cm"),
        ("do_skill_from_library('Ghost', {})", "no saved skill named 'Ghost'"),
        ("do_skill_from_library('AlignBrick', {'green': 'blue'})", "has no role 'green'"),
        ("save_last_n_tasks('AlignBrick', 3)", "already has a skill named 'AlignBrick'"),
        ("__import__('os')", "unknown command '__import__'"),
        ("pickup_brick('red'); pickup_brick('blue')", "one call per entry"),
    ],
)
def test_what_a_typed_instruction_may_not_do_no_translator_may(call: str, message: str):
    with pytest.raises(ValidationError, match=message):
        check_calls([call], scene())


def test_saving_one_name_twice_in_one_go_is_refused():
    with pytest.raises(ValidationError, match="saved twice"):
        check_calls(["save_last_n_tasks('Twice', 1)", "save_last_n_tasks('Twice', 2)"], scene())


def test_canonical_fills_in_defaults():
    assert canonical(["drop_brick()"]) == canonical(["drop_brick(orientation=[0, 0, 0], offset=3.0)"])
    assert canonical(["show_last_n_tasks()"]) == canonical(["show_last_n_tasks(10)"])
    assert canonical(["pickup_brick('red', offset=4)"]) != canonical(["pickup_brick('red')"])


def _shape(sentence: str) -> str:
    words = [w.lower() for w in split_words(sentence)]
    return " ".join("C" if w in BANK_COLORS else "N" if w[0].isdigit() else w for w in words)


def test_the_bench_is_kept_apart_from_the_example_bank():
    """No bench sentence is a bank sentence with other colors or numbers (one-word commands aside)."""
    bank = {_shape(p) for phrasings in load_bank().values() for p in phrasings}
    for name in ("nl_cases.yaml", "nl_holdout.yaml"):
        cases = yaml.safe_load((BENCH / name).read_text())
        same = [c["text"] for c in cases if _shape(c["text"]) in bank and len(c["text"].split()) > 1]
        assert not same, f"{name} repeats the bank's wording: {same}"


def test_code_missing_a_required_argument_is_refused_not_crashed():
    with pytest.raises(ValidationError, match="pickup_brick needs obj"):
        check_calls(["pickup_brick(offset='pink')"], scene())


def test_an_unknown_sentence_says_what_can_be_said_and_each_example_is_understood():
    import re

    from instructo.nl import translate

    vocabulary = scene()
    answer = translate("more of the same please", vocabulary)
    assert not answer.calls and "say, for example:" in answer.reason
    examples = re.findall(r"'([^']+)'", answer.reason.split("say, for example:")[1])
    assert len(examples) >= 5
    for example in examples:
        assert translate(example, vocabulary).calls, f"the example {example!r} is not understood"
