"""The local tiny model settling ties; runs where llama-cpp-python and the GGUF work, skips otherwise."""

from __future__ import annotations

import pytest

from instructo.nl import check_calls

from .conftest import scene
from .llama import llama_runs


@pytest.fixture(scope="module")
def chooser(encoder, tmp_path_factory):
    ok, why = llama_runs()
    if not ok:
        pytest.skip(why)
    from instructo.nl.local import LocalChooser

    chooser = LocalChooser(encoder=encoder, cache_dir=tmp_path_factory.mktemp("nl-cache"))
    yield chooser
    chooser.close()


def test_it_settles_a_tie_with_one_of_the_candidates(chooser):
    vocabulary = scene()
    text = "rotate it 45 degrees"
    default = chooser.base.translate(text, vocabulary)
    chosen = chooser.translate(text, vocabulary)
    asked = chooser.choices[-1]
    assert asked["answer"] in {str(i) for i in range(len(asked["candidates"]) + 1)}
    if chosen.calls:
        assert "; ".join(chosen.calls) in asked["candidates"]
        assert check_calls(chosen.calls, vocabulary) == chosen.calls
    assert default.calls == () or default.calls == chosen.calls


def test_it_never_chooses_where_the_default_refused(chooser):
    for text in ("pick up the pink brick", "move the hand 3 metres up", "__import__('os')", "tell me a joke"):
        assert chooser.translate(text, scene()).calls == ()


def test_what_the_default_understands_it_leaves_alone(chooser):
    assert chooser.translate("pick up the red brick", scene()).calls == ("pickup_brick('red', offset=3)",)
