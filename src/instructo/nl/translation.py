"""What every translator returns, and the check every call passes before it is returned.

    Translation(text, calls=("pickup_brick('red', offset=3)",), ...)     # understood
    Translation(text, reason="no object called 'pink' ...", candidates=(...))   # abstained

``check_calls`` runs the calls through ``api.text.parse`` and the same argument validation
as typed instructions (``api.commands``), against the vocabulary, writing nothing: a call
that would be refused when typed is never offered.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from typing import Any

from instructo.api.commands import COMMANDS
from instructo.api.spec import CommandTable, Trait
from instructo.api.text import Call, format_calls, parse
from instructo.api.translation import WHY, Calls, Translation
from instructo.errors import ValidationError
from instructo.nl.vocabulary import Vocabulary

__all__ = ["WHY", "Calls", "Translation", "Translator", "canonical", "check_calls"]


class Translator(abc.ABC):
    """Sentences to instruction calls. Implementations return only calls that ``check_calls`` passed."""

    name: str = "translator"

    @abc.abstractmethod
    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        """The calls ``text`` means, or an abstention with a reason; never raises for bad text."""

    def abstain(
        self,
        text: str,
        reason: str,
        candidates: Sequence[str] = (),
        vocabulary: Vocabulary | None = None,
        *,
        why: str = "unclear",
    ) -> Translation:
        """No call: ``reason``, with those ``candidates`` that pass the check; ``why`` is one of ``WHY``."""
        kept = tuple(_checked_candidates(candidates, vocabulary)) if vocabulary is not None else tuple(candidates)
        return Translation(text, (), reason, kept, self.name, 0.0, {"why": why})


def check_calls(calls: Sequence[str], vocabulary: Vocabulary) -> tuple[str, ...]:
    """The calls in the API's canonical text, after the checks typed instructions get; raises ValidationError."""
    if not calls:
        raise ValidationError("no calls to check")
    parsed: list[Call] = []
    for text in calls:
        found = parse(text, vocabulary.commands)
        if len(found) != 1:
            raise ValidationError(f"one call per entry, got {len(found)} in {text!r}")
        parsed.extend(found)
    return _checked(parsed, vocabulary)


def _checked(parsed: Sequence[Call], vocabulary: Vocabulary) -> tuple[str, ...]:
    saved: set[str] = set()
    for call in parsed:
        _validate(call, vocabulary, saved)
    return tuple(format_calls(parsed))


def _validate(call: Call, vocabulary: Vocabulary, saved: set[str]) -> None:
    """The command table's own validation (as typed instructions get), writing nothing."""
    spec = call.command
    arguments = spec.complete(call.bound())  # no unknown or missing arguments
    spec.instruction(vocabulary, arguments)
    if spec.has(Trait.DEFINES_SKILL):  # two saves under one name in one sentence
        if arguments["name"] in saved:
            raise ValidationError(f"{arguments['name']!r} is saved twice")
        saved.add(arguments["name"])


def _checked_candidates(candidates: Sequence[str], vocabulary: Vocabulary) -> list[str]:
    kept: list[str] = []
    for candidate in candidates:
        try:
            checked = "; ".join(_checked(parse(candidate, vocabulary.commands), vocabulary))
        except ValidationError:
            continue
        if checked not in kept:
            kept.append(checked)
    return kept


def canonical(
    calls: Sequence[str], commands: CommandTable = COMMANDS
) -> tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]:
    """Calls as comparable data, defaults filled in: ``drop_brick()`` equals ``drop_brick(offset=3)``."""
    out = []
    for text in calls:
        for call in parse(text, commands):
            spec = call.command
            arguments = {p.name: p.default for p in spec.params if not p.required} | call.bound()
            out.append((call.name, tuple(sorted((k, _plain(v)) for k, v in arguments.items()))))
    return tuple(out)


def _plain(value: Any) -> Any:
    if value is None:  # do_skill_from_library's mapping left out: no substitution, as {}
        return ()
    if isinstance(value, list | tuple):
        return tuple(_plain(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((str(k), _plain(v)) for k, v in value.items()))
    if isinstance(value, int | float) and not isinstance(value, bool):
        return round(float(value), 6) + 0.0
    return value
