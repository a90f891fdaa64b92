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
from dataclasses import dataclass, field
from typing import Any

from instructo.api import commands
from instructo.api.text import Call, format_calls, parse
from instructo.errors import ValidationError
from instructo.nl.vocabulary import Vocabulary

#: Why a translator abstained: the text was refused outright (code, too long, not English, not
#: allowed), names something unknown, lacks an argument, could mean two things, is no
#: instruction at all, or is simply unclear.
WHY = ("refused", "unknown", "missing", "ambiguous", "chat", "unclear")


@dataclass(frozen=True)
class Translation:
    """A sentence's instruction calls, or no call with the reason and the closest candidates.

    ``calls``: API call strings, checked, in order. ``reason``: why nothing (or what was
    assumed). ``candidates``: what the user may have meant, each a string of one or more
    calls separated by "; " (checked too). ``confidence``: 0-1.
    """

    text: str
    calls: tuple[str, ...] = ()
    reason: str = ""
    candidates: tuple[str, ...] = ()
    translator: str = ""
    confidence: float = 0.0
    details: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def ok(self) -> bool:
        return bool(self.calls)

    @property
    def why(self) -> str | None:
        """For an abstention, one of ``WHY``; None when there are calls."""
        return None if self.calls else str(self.details.get("why", "unclear"))

    def to_dict(self) -> dict[str, Any]:
        return {
            "text": self.text,
            "calls": list(self.calls),
            "reason": self.reason,
            "why": self.why,
            "candidates": list(self.candidates),
            "translator": self.translator,
            "confidence": self.confidence,
        }

    def __str__(self) -> str:
        if self.calls:
            return "\n".join(self.calls)
        text = f"no instruction: {self.reason}"
        if self.candidates:
            text += "\ndid you mean: " + " | ".join(self.candidates)
        return text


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
        found = parse(text)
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
    from instructo.api.session import Session, bind_arguments

    arguments = bind_arguments(Session, call.name, call.bound())  # no unknown or missing arguments
    catalog, library = vocabulary.catalog, vocabulary.library
    match call.name:
        case "pickup_brick":
            commands.pickup_brick(catalog, **arguments)
        case "drop_brick":
            commands.drop_brick(**arguments)
        case "move_hand":
            commands.move_hand(**arguments)
        case "move_by_object":
            commands.move_by_object(catalog, **arguments)
        case "do_skill_from_library":
            commands.do_skill_from_library(catalog, library, **arguments)
        case "save_last_n_tasks":
            commands.save_last_n_tasks(library, **arguments)
            if arguments["name"] in saved:
                raise ValidationError(f"{arguments['name']!r} is saved twice")
            saved.add(arguments["name"])
        case "show_last_n_tasks":
            commands.show_last_n_tasks(**arguments)
        case "stop" | "undo":
            commands.control(call.name)
        case "skills" | "state":
            pass
        case _:  # parse() knows only the commands above
            raise ValidationError(f"unknown command {call.name!r}")


def _checked_candidates(candidates: Sequence[str], vocabulary: Vocabulary) -> list[str]:
    kept: list[str] = []
    for candidate in candidates:
        try:
            checked = "; ".join(_checked(parse(candidate), vocabulary))
        except ValidationError:
            continue
        if checked not in kept:
            kept.append(checked)
    return kept


#: Each command's defaults, as the Session methods declare them.
DEFAULTS: dict[str, dict[str, Any]] = {
    "pickup_brick": {"offset": 3},
    "drop_brick": {"orientation": [0, 0, 0], "offset": 3},
    "move_hand": {"orientation": [0, 0, 0], "translation": [0, 0, 0]},
    "move_by_object": {"translation": [0, 0, 0]},
    "do_skill_from_library": {"mapping": {}},
    "show_last_n_tasks": {"n": 10},
}


def canonical(calls: Sequence[str]) -> tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]:
    """Calls as comparable data, defaults filled in: ``drop_brick()`` equals ``drop_brick(offset=3)``."""
    out = []
    for text in calls:
        for call in parse(text):
            arguments = DEFAULTS.get(call.name, {}) | call.bound()
            out.append((call.name, tuple(sorted((k, _plain(v)) for k, v in arguments.items()))))
    return tuple(out)


def _plain(value: Any) -> Any:
    if isinstance(value, list | tuple):
        return tuple(_plain(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((str(k), _plain(v)) for k, v in value.items()))
    if isinstance(value, int | float) and not isinstance(value, bool):
        return round(float(value), 6) + 0.0
    return value


class Calls(list):
    """What ``Session.translate`` returns: the calls (a plain list of str), with the translation behind them.

    Empty when the translator abstained; then ``reason`` says why and ``candidates`` lists
    what may have been meant.
    """

    def __init__(self, translation: Translation) -> None:
        super().__init__(translation.calls)
        self.translation = translation
        self.reason = translation.reason
        self.candidates = list(translation.candidates)

    def __repr__(self) -> str:
        if self:
            return super().__repr__()
        return f"[]  # {self.translation}".replace("\n", "; ")
