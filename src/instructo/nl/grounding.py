"""Whether proposed calls are grounded in the sentence: a guard for model-made calls.

A language model held to a schema of the graph's names can still answer "tell me a joke"
with ``pickup_brick('red')``: the schema lets it name only known objects, so it names one.
Calls are grounded when every object they act on is named in the sentence (by name, color,
shape word or size) or is what "it" means there, every saved skill and new skill name is in the
sentence, and every number is one the sentence says (in cm or degrees), a default, or a
stacking height from the objects' sizes.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

from instructo.api.spec import Trait
from instructo.api.text import parse
from instructo.nl.compose import DEFAULT_OFFSET_CM, DEFAULT_SHOW
from instructo.nl.slots import numbers_in, parse_slots, split_words
from instructo.nl.vocabulary import Vocabulary
from instructo.nl.words import PRONOUNS


def ungrounded(text: str, calls: Sequence[str], vocabulary: Vocabulary) -> str | None:
    """Why the calls are not grounded in ``text``; None when they are."""
    words = {w.lower() for w in split_words(text)}
    squashed = re.sub(r"[^a-z0-9]", "", text.lower())
    referable = {vocabulary.held, *vocabulary.last_objects[:1]} - {None} if words & (PRONOUNS | {"brick"}) else set()
    named: set[str] = {o.name for o in vocabulary.objects if o.name.lower() in words or o.color.lower() in words}
    named |= {m.name for m in parse_slots(text, vocabulary).objects}  # by shape and size: "the tall cylinder"
    allowed = _numbers(text, vocabulary) | (
        {1.0} if words & {"last", "previous", "latest"} else set()
    )  # "the last task"
    for call in (c for entry in calls for c in parse(entry, vocabulary.commands)):
        arguments = call.bound()
        objects = [arguments["obj"]] if "obj" in arguments else []
        if call.command.has(Trait.RUNS_SKILL):
            objects += [str(v) for v in (arguments.get("mapping") or {}).values()]
        if call.command.has(Trait.RUNS_SKILL) or call.command.has(Trait.DEFINES_SKILL):
            name = str(arguments["name"])
            if re.sub(r"[^a-z0-9]", "", name.lower()) not in squashed:
                return f"{call.name} names {name!r}, which the sentence does not"
        for obj in objects:
            if obj not in named and obj not in referable:
                return f"{call.name} acts on {obj!r}, which the sentence does not name"
        for value in _values(arguments):
            if not any(abs(abs(value) - a) < 1e-6 for a in allowed):
                return f"{call.name} uses {value:g}, a number the sentence does not give"
    return None


def _numbers(text: str, vocabulary: Vocabulary) -> set[float]:
    said = {abs(v) for v in numbers_in(text)}
    heights = [h for h in (vocabulary.height_cm(o.name) for o in vocabulary.objects) if h is not None]
    stacking = {h + DEFAULT_OFFSET_CM for h in heights} | {
        abs(a - b + DEFAULT_OFFSET_CM) for a in heights for b in heights
    }
    return said | stacking | {0.0, float(DEFAULT_OFFSET_CM), float(DEFAULT_SHOW)}


def _values(arguments: Mapping[str, Any]) -> list[float]:
    values: list[float] = []
    for key in ("offset", "n", "orientation", "translation"):
        value = arguments.get(key)
        if isinstance(value, list | tuple):
            values += [float(v) for v in value if isinstance(v, int | float)]
        elif isinstance(value, int | float) and not isinstance(value, bool):
            values.append(float(value))
    return values
