"""What translating plain English gives (``Translation``, ``Calls``) and how a session gets its translator.

The translators live in ``instructo.nl``; the instruction API knows only this protocol, so it
imports nothing from ``nl``. The default translator is wired where the parts are composed
(``instructo/__init__.py``), and made on first use: a remote session never loads a model.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from instructo.errors import ValidationError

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


class Translator(Protocol):
    """Plain English to checked calls, against a local session's world (its graph and robot)."""

    def __call__(self, text: str, world: Any) -> Translation: ...


_default_factory: Callable[[], Translator] | None = None
_default: Translator | None = None
_lock = threading.Lock()


def set_default_translator(factory: Callable[[], Translator]) -> None:
    """Wire the translator sessions use when given none (made on first use)."""
    global _default_factory, _default
    with _lock:
        _default_factory, _default = factory, None


def default_translator() -> Translator:
    global _default
    with _lock:
        if _default is None:
            if _default_factory is None:
                raise ValidationError("no translator is wired: import instructo (it wires instructo.nl's)")
            _default = _default_factory()
        return _default


class Calls(list[str]):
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
