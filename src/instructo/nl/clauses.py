"""Sentences to clauses: one clause per instruction the user strung together.

"pick up the red brick and put it on the blue one" -> ["pick up the red brick",
"put it on the blue one"]. Splits at sentence ends, at "then" / "after that", and at
"and" or a comma when a command verb follows (so "5 cm up and 2 cm left" stays whole).
"""

from __future__ import annotations

import re

#: Verbs that start a new instruction after "and" or a comma.
COMMAND_VERBS = frozenset(
    {
        *("pick", "grab", "take", "grasp", "seize", "get", "fetch", "collect", "lift", "raise", "lower"),
        *("put", "place", "set", "drop", "release", "let", "move", "go", "shift", "slide", "nudge", "push"),
        *("carry", "bring", "hover", "position", "turn", "rotate", "spin", "twist", "stack", "pile"),
        *("show", "list", "display", "print", "save", "store", "remember", "record", "undo", "revert"),
        *("stop", "halt", "freeze", "do", "run", "execute", "apply", "repeat", "perform", "use"),
        *("hold", "approach", "transfer", "relocate", "lay", "leave", "pause", "resume", "continue"),
    }
)
_SENTENCE_END = re.compile(r"(?<=[a-z0-9\)\]'\"])\s*[.!?;]+(?=\s|$)|\n+", re.IGNORECASE)
_THEN = re.compile(r",?\s*\b(?:and\s+then|and\s+after\s+that|then|after\s+that|afterwards)\b,?\s*", re.IGNORECASE)
_AND = re.compile(r"\s*(?:,\s*and\b|,|\band\b)\s*", re.IGNORECASE)
_POLITE = re.compile(r"^(?:(?:please|now|ok|okay|so|and|also|robot|hey)\b[\s,]*)+", re.IGNORECASE)


def split_clauses(text: str) -> list[str]:
    """The clauses of ``text``, in order, stripped; empty ones dropped."""
    clauses: list[str] = []
    for sentence in _SENTENCE_END.split(text):
        for part in _THEN.split(sentence):
            clauses.extend(_split_and(part))
    return [c for c in (_tidy(c) for c in clauses) if c]


def _split_and(part: str) -> list[str]:
    pieces: list[str] = []
    start = 0
    for match in _AND.finditer(part):
        following = part[match.end() :].split(maxsplit=1)
        if following and _first_word(following[0]) in COMMAND_VERBS:
            pieces.append(part[start : match.start()])
            start = match.end()
    pieces.append(part[start:])
    return pieces


def _first_word(word: str) -> str:
    return re.sub(r"[^a-z]", "", word.lower())


def _tidy(clause: str) -> str:
    clause = clause.strip(" ,.!?;:\t")
    return _POLITE.sub("", clause).strip(" ,")
