"""Goals as people write them, read into facts.

    "red on blue, green on yellow"        -> on(red, blue), on(green, yellow)
    "red on blue on yellow"               -> on(red, blue), on(blue, yellow)     (a tower, top first)
    "red on the table and blue on red"    -> on_table(red), on(blue, red)
    ["on(red, blue)", "hand_empty"]       -> on(red, blue), hand_empty

Clauses are separated by commas (outside parentheses) or "and"; a list gives one or more clauses per item.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Collection, Sequence

from instructo.errors import PlanningError
from instructo.plan.problem import Fact, show

FORMS = (
    "'a on b' (on(a, b))",
    "'a on b on c' (a tower, top first)",
    "'a on the table' (on_table(a))",
    "'predicate(a, b)'",
    "'predicate' (no arguments, like hand_empty)",
)

_NAME = r"[A-Za-z_][\w-]*"
_CALL = re.compile(rf"({_NAME})\s*\(\s*((?:{_NAME}\s*(?:,\s*{_NAME}\s*)*)?)\)")
_BARE = re.compile(_NAME)
_AND = re.compile(r"\s+and\s+", re.IGNORECASE)


def parse_goal(text: str | Sequence[str], objects: Collection[str]) -> frozenset[Fact]:
    """The facts ``text`` asks for, over ``objects``; ``PlanningError`` (kind ``unreadable`` or
    ``unknown_object``) for text that is none of ``FORMS`` or names an object not in ``objects``."""
    items = [text] if isinstance(text, str) else list(text)
    clauses = [clause for item in items for clause in _clauses(item)]
    if not clauses:
        raise PlanningError(f"the goal is empty; write facts as {'; '.join(FORMS)}", kind="unreadable")
    known = set(objects)
    facts = [fact for clause in clauses for fact in _clause(clause, known)]
    for fact in facts:
        unknown = [arg for arg in fact.args if arg not in known]
        if unknown:
            raise PlanningError(
                f"unknown object {unknown[0]!r} in {show(fact)}; known: {', '.join(sorted(known))}",
                kind="unknown_object",
                facts=(show(fact),),
            )
    return frozenset(facts)


def _clauses(text: str) -> list[str]:
    """``text`` cut at commas outside parentheses and at "and"; empty pieces dropped."""
    pieces: list[str] = []
    current: list[str] = []
    depth = 0
    for char in text:
        depth += {"(": 1, ")": -1}.get(char, 0)
        if char == "," and depth == 0:
            pieces.append("".join(current))
            current = []
        else:
            current.append(char)
    pieces.append("".join(current))
    return [part.strip() for piece in pieces for part in _AND.split(piece) if part.strip()]


def _clause(clause: str, known: Collection[str]) -> list[Fact]:
    if call := _CALL.fullmatch(clause):
        args = tuple(arg.strip() for arg in call.group(2).split(",")) if call.group(2).strip() else ()
        return [Fact(call.group(1), args)]
    words = [word for word in clause.split() if word.lower() != "the"]
    if len(words) == 1 and _BARE.fullmatch(words[0]) and words[0] not in known:
        return [Fact(words[0])]
    if len(words) >= 3 and len(words) % 2 == 1 and all(w.lower() == "on" for w in words[1::2]):
        names = words[0::2]
        if all(_BARE.fullmatch(name) for name in names):
            facts = [Fact("on", (upper, lower)) for upper, lower in itertools.pairwise(names)]
            if names[-1].lower() == "table" and names[-1] not in known:
                facts[-1] = Fact("on_table", (names[-2],))
            return facts
    raise PlanningError(f"cannot read {clause!r} as a fact; write one of {'; '.join(FORMS)}", kind="unreadable")
