"""Natural language in, instruction calls out, checked before anything moves.

    from instructo.nl import translate, vocabulary_of
    t = translate("pick up the red brick and put it on the blue one", vocabulary_of(session))
    t.calls       # ("pickup_brick('red', offset=3)", "move_by_object('blue', translation=[0, 0, 8])", ...)
    t.reason      # why there is no call, when there is none; t.candidates: what may have been meant

Translators (``make_translator``): ``"minilm"``, the default, offline (a sentence-embedding
model from a PyPI package plus a slot parser); ``"llm"``, a language model behind an
OpenAI-compatible endpoint (``INSTRUCTO_LLM_URL``); ``"local"``, a tiny local model
(llama-cpp-python) choosing among the default translator's candidates. Every call any of
them returns has passed the typed instructions' validation.
"""

from __future__ import annotations

import os
import threading
from typing import Any

from instructo.nl.encoder import ModelUnavailableError, SentenceEncoder, load_encoder
from instructo.nl.retrieval import EmbeddingTranslator
from instructo.nl.translation import Translation, Translator, canonical, check_calls
from instructo.nl.vocabulary import Vocabulary, vocabulary_of

__all__ = [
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
]

TRANSLATORS = ("minilm", "llm", "local")
_default: Translator | None = None
_lock = threading.Lock()


def make_translator(name: str = "minilm", **options: Any) -> Translator:
    """A new translator by name: "minilm" (default, offline), "llm" (OpenAI-compatible endpoint), "local".

    The default keeps its example bank's vectors in ``<data dir>/cache`` unless ``cache_dir`` is given."""
    if name == "minilm":
        if "cache_dir" not in options:
            from instructo.kg.connect import default_data_dir

            options["cache_dir"] = default_data_dir() / "cache"
        return EmbeddingTranslator(**options)
    if name == "llm":
        from instructo.nl.llm import EndpointTranslator

        return EndpointTranslator(**options)
    if name == "local":
        from instructo.nl.local import LocalChooser

        return LocalChooser(**options)
    from instructo.errors import ValidationError

    raise ValidationError(f"unknown translator {name!r}; translators: {', '.join(TRANSLATORS)}")


def default_translator() -> Translator:
    """The process-wide translator (``$INSTRUCTO_TRANSLATOR`` or "minilm"), made on first use."""
    global _default
    with _lock:
        if _default is None:
            _default = make_translator(os.environ.get("INSTRUCTO_TRANSLATOR", "minilm"))
        return _default


def translate(text: str, vocabulary: Vocabulary, translator: Translator | None = None) -> Translation:
    """The calls ``text`` means in this vocabulary, or no call with a reason (never raises for bad text)."""
    return (translator or default_translator()).translate(text, vocabulary)


def translate_for(world: Any, text: str, translator: Translator | None = None) -> Translation:
    """``translate`` against a local session's graph as it is now (objects, skills, last task, what it holds).

    ``world``: a ``Session`` on this machine, or its ``LocalBackend``."""
    return translate(text, vocabulary_of(getattr(world, "local", world)), translator)


class SessionTranslator:
    """What a ``Session`` translates with (``api.translation.Translator``): a translator read against its graph.

    ``translator``: one of ``make_translator``'s; default: the process-wide one, made on first use."""

    def __init__(self, translator: Translator | None = None) -> None:
        self.translator = translator

    def __call__(self, text: str, world: Any) -> Translation:
        return translate_for(world, text, self.translator)
