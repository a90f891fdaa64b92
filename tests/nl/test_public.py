"""instructo.nl's public surface is exactly what its __all__ says."""

from __future__ import annotations

import pytest

import instructo.nl as nl
from instructo.errors import ValidationError


def test_the_exported_names():
    assert set(nl.__all__) == {
        "EmbeddingTranslator",
        "ModelUnavailableError",
        "SentenceEncoder",
        "SessionTranslator",
        "Translation",
        "Translator",
        "Vocabulary",
        "canonical",
        "check_calls",
        "default_translator",
        "load_encoder",
        "make_translator",
        "translate",
        "translate_for",
        "vocabulary_of",
    }
    assert all(hasattr(nl, name) for name in nl.__all__)


def test_an_unknown_translator_lists_the_known_ones():
    with pytest.raises(ValidationError, match="translators: minilm, llm, local"):
        nl.make_translator("gpt-17")
