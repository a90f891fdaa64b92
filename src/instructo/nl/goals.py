"""Goals in English: a sentence that says how the world should end up becomes one ``achieve`` call.

    "stack red on blue on yellow"                      -> achieve('red on blue on yellow')
    "put every short brick on the tall brick behind it" -> achieve('red on yellow, green on orange, ...')

A tower is a stacking verb ("stack", "build", "pile", "tower") with three or more objects joined by
"on", top first ("stack x on y" alone stays the move it was: pick x, carry it over y, drop it; "build
a tower of x on y" is a goal). "every" (or "each", "all") with a size word grounds a group over the objects'
heights ("short": the lowest, "tall": the highest) and pairs each with the object of the other group
"behind" it (nearer the robot: the back row, as the paper's scene says) or "in front of" it, in the
same row (the nearest across). The planner then finds the order; these only say what is wanted.
"""

from __future__ import annotations

from collections.abc import Sequence

from instructo.api.spec import call_signature
from instructo.nl.slots import Slots
from instructo.nl.vocabulary import Vocabulary

STACKING = frozenset({"stack", "build", "pile", "tower"})
TOWER = frozenset({"build", "tower"})
QUANTIFIERS = frozenset({"every", "each", "all"})
LOW = frozenset({"short", "small", "low", "lower"})
HIGH = frozenset({"tall", "big", "high", "higher", "large"})


def goal_call(slots: Slots, vocabulary: Vocabulary) -> str | None:
    """The ``achieve`` call the clause's goal makes, or None when it states no goal."""
    words = [w.lower() for w in slots.words]
    if QUANTIFIERS & set(words):
        goal = _every(words, vocabulary)
    elif STACKING & set(words) and "on" in words:
        names = [m.name for m in slots.objects]
        tower = len(names) >= 3 or bool(TOWER & set(words))  # "stack x on y" alone stays a move: pick, carry, drop
        goal = " on ".join(names) if tower and len(names) >= 2 and len(set(names)) == len(names) else None
    else:
        goal = None
    return call_signature("achieve", [goal], {}) if goal else None


def _every(words: Sequence[str], vocabulary: Vocabulary) -> str | None:
    """'every short brick on the tall brick behind it': each of one group on its partner in the other."""
    sizes = [w for w in words if w in LOW or w in HIGH]
    if len(sizes) != 2 or "on" not in words or (sizes[0] in LOW) == (sizes[1] in LOW):
        return None
    side = -1.0 if "behind" in words else 1.0 if "front" in words else 0.0
    movable = [o for o in vocabulary.objects if not o.fixed and o.name in vocabulary.positions]
    heights = sorted({round(o.size[2], 3) for o in movable})
    if len(heights) < 2:
        return None
    group = {h: [o.name for o in movable if round(o.size[2], 3) == h] for h in (heights[0], heights[-1])}
    subjects = group[heights[0]] if sizes[0] in LOW else group[heights[-1]]
    partners = group[heights[-1]] if sizes[0] in LOW else group[heights[0]]
    at = vocabulary.positions
    pairs: list[str] = []
    free = list(partners)
    for subject in sorted(subjects, key=lambda n: -at[n][1]):
        x, y = at[subject]
        fitting = [p for p in free if side == 0.0 or (at[p][0] - x) * side > 0.0]
        if not fitting:
            return None
        partner = min(fitting, key=lambda p: (abs(at[p][1] - y), abs(at[p][0] - x)))
        free.remove(partner)
        pairs.append(f"{subject} on {partner}")
    return ", ".join(pairs) or None
