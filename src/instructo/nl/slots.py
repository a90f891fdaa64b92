"""The slot parser: what a clause names and how much, in the API's units and the world frame.

A clause ("move 10 cm to the left of the red brick") becomes a ``Slots``: objects with the
relation they stand in ("on", "ref" for "of/to/near", "direct" for a verb's object),
pronouns, distances paired with directions (cm, world axes: left +y, right -y,
forward/away +x, back/towards the robot -x, up +z, down -z), angles (degrees about world
axes), counts, skill names, and whatever it could not place (an unknown color, an
unknown skill, a direction without a distance), so the translator can refuse rather than
guess. Objects, colors and skills come from the vocabulary, so new ones are known at once.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from instructo.nl.vocabulary import Vocabulary
from instructo.nl.words import (
    AXES,
    CLOCKWISE,
    COUNTED_NOUNS,
    DIRECTIONS,
    FILLER_WORDS,
    HELD_PHRASES,
    NAME_MARKERS,
    NOT_A_NAME,
    NOUNS,
    NUMBER_WORDS,
    ON_WORDS,
    PRONOUNS,
    REFERENCE_WORDS,
    ROTATION_VERBS,
    SHAPE_WORDS,
    SIZE_WORDS,
    TURNS,
    UNITS,
    VERB_DIRECTIONS,
    Vector,
)

_WORD = re.compile(r"[A-Za-z][A-Za-z0-9_]*(?:'[a-z]+)?|\d+(?:\.\d+)?|\.\d+|°|->|[^\sA-Za-z\d]")

_CAMEL = re.compile(r"[A-Z][a-z0-9]+(?:[A-Z][a-z0-9]*)+|[A-Z][a-z0-9]*(?:_[A-Za-z0-9]+)+")


@dataclass(frozen=True)
class Mention:
    """An object named in a clause: ``relation`` is "direct" (the verb's object), "on" or "ref"."""

    name: str
    position: int
    relation: str
    words: str
    span: tuple[int, int] = (0, 0)  # the words it covers, [start, end): "the tall red puck" all but "the"

    def covers(self, k: int) -> bool:
        return k == self.position or self.span[0] <= k < self.span[1]


@dataclass(frozen=True)
class Ambiguity:
    """Words of a clause that fit several objects: ``said`` (as the clause says them), the ``names``
    that fit, and how they are called (``described``: "red", "cylinders", "the tallest")."""

    said: str
    names: tuple[str, ...]
    described: str


@dataclass(frozen=True)
class Slots:
    """Everything a clause says, already in cm, degrees and world axes."""

    words: tuple[str, ...]
    objects: tuple[Mention, ...] = ()
    pronoun: bool = False
    pronoun_relation: bool = False  # "above it", "to the left of that brick"
    held_reference: bool = False
    translation: Vector = (0.0, 0.0, 0.0)
    moves: int = 0  # distance-direction pairs found
    bare_directions: tuple[str, ...] = ()  # directions with no distance (e.g. "a bit to the left")
    distances: tuple[float, ...] = ()  # cm, not paired with a direction (offsets)
    rotation: Vector = (0.0, 0.0, 0.0)
    rotations: int = 0
    count: int | None = None
    skills: tuple[str, ...] = ()
    skill_name: str | None = None  # a new name (save_last_n_tasks)
    unknown_objects: tuple[str, ...] = ()
    unknown_skills: tuple[str, ...] = ()
    ambiguous_objects: tuple[Ambiguity, ...] = ()
    vague: tuple[str, ...] = ()  # words that make a place unclear ("in front of", "next to")
    unknown_words: tuple[str, ...] = field(default=(), compare=False)

    def has(self, *words: str) -> bool:
        return any(w in self.words for w in words)

    def relation_objects(self) -> list[Mention]:
        return [m for m in self.objects if m.relation != "direct"]

    def direct_objects(self) -> list[Mention]:
        return [m for m in self.objects if m.relation == "direct"]


def split_words(text: str) -> list[str]:
    """Words, numbers and punctuation, with "5cm" split into "5" "cm"."""
    return _WORD.findall(text)


def parse_slots(text: str, vocabulary: Vocabulary) -> Slots:
    """The slots of one clause (see the module docstring)."""
    original = split_words(text)
    words = [w.lower() for w in original]
    used = [False] * len(words)
    skills, skill_name, unknown_skills = _skills(original, words, used, vocabulary)
    objects, unknown_objects, ambiguous = _objects(words, used, vocabulary)
    held_reference = _mark_held(words, used)
    quantities = _quantities(words, used)
    directions = _directions(words, used)
    translation, moves, bare, unpaired = _pair(words, quantities, directions)
    rotation, rotations, leftover = _rotation(words, unpaired)
    distances = tuple(q.value for q in leftover if q.kind in ("length", "bare"))
    counts = [q.value for q in quantities if q.kind == "bare" and float(q.value).is_integer()]
    count = int(counts[0]) if counts else None
    pronoun = any(w in PRONOUNS for w in words) or _definite_noun(words, objects)
    pronoun_relation = _pronoun_relation(words)
    vague = tuple(p for p in ("front", "behind", "next", "beside", "near", "bit", "little", "somewhere") if p in words)
    return Slots(
        words=tuple(words),
        objects=tuple(objects),
        pronoun=pronoun,
        pronoun_relation=pronoun_relation,
        held_reference=held_reference,
        translation=translation,
        moves=moves,
        bare_directions=tuple(bare),
        distances=distances,
        rotation=rotation,
        rotations=rotations,
        count=count,
        skills=tuple(skills),
        skill_name=skill_name,
        unknown_objects=tuple(unknown_objects),
        unknown_skills=tuple(unknown_skills),
        ambiguous_objects=tuple(ambiguous),
        vague=vague,
    )


# --- skills and names ----------------------------------------------------------------------


def _squash(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower())


def _skills(
    original: list[str], words: list[str], used: list[bool], vocabulary: Vocabulary
) -> tuple[list[str], str | None, list[str]]:
    known = {_squash(s.name): s.name for s in vocabulary.custom_skills}
    found: list[str] = []
    i = 0
    while i < len(words):
        for n in range(min(5, len(words) - i), 0, -1):
            key = _squash("".join(words[i : i + n]))
            if key and key in known and _names_skill(original, words, i, n, known[key]):
                found.append(known[key])
                for j in range(i, i + n):
                    used[j] = True
                i += n
                break
        else:
            i += 1
    new_name = _new_name(original, words, used)
    camel = [w for k, w in enumerate(original) if not used[k] and _CAMEL.fullmatch(w)]
    unknown = [w for w in camel if w != new_name]
    return found, new_name, unknown


def _names_skill(original: list[str], words: list[str], i: int, n: int, skill: str) -> bool:
    """ "AlignBrick", "align brick", "the lift skill" name a skill; a lone "lift" is a verb."""
    if not all(w.isalnum() or "_" in w for w in words[i : i + n]):
        return False
    if n > 1 or original[i] == skill:
        return True
    return "skill" in words[max(0, i - 2) : i + 3]


def _new_name(original: list[str], words: list[str], used: list[bool]) -> str | None:
    """A skill name to save under: a quoted word, or the words after "as", "called", "named"."""
    for k, w in enumerate(original):
        if w in ("'", '"') and k + 2 < len(original) and original[k + 2] == w:
            used[k + 1] = True
            return original[k + 1]
    marks = [k for k, w in enumerate(words) if w in NAME_MARKERS]
    if not marks:
        return None
    tail = [
        (k, original[k])
        for k in range(marks[-1] + 1, len(words))
        if words[k] not in ("a", "an", "the", "new", "skill", "called", "named", "name", ".", "!")
    ]
    tail = [(k, w) for k, w in tail if re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", w)]
    if not tail:
        return None
    if len(tail) == 1 and not tail[0][1].islower():
        return tail[0][1]
    return "".join(w[:1].upper() + w[1:] for _, w in tail)


# --- objects -------------------------------------------------------------------------------


def _objects(
    words: list[str], used: list[bool], vocabulary: Vocabulary
) -> tuple[list[Mention], list[str], list[Ambiguity]]:
    """Objects by name first; else a phrase of colour, shape word ("the cylinder", "the puck") and size
    word ("the tall one") that must fit one object; when several fit, they are asked about."""
    names = {o.name.lower(): o.name for o in vocabulary.objects}
    colors = {o.color.lower() for o in vocabulary.objects}
    shapes = {o.shape for o in vocabulary.objects}
    found: list[Mention] = []
    unknown: list[str] = []
    ambiguous: list[Ambiguity] = []
    for k, w in enumerate(words):
        if used[k]:
            continue
        if w in names:
            used[k] = True
            found.append(Mention(names[w], k, _relation(words, k), w))
            continue
        phrase = _phrase(words, k, colors, shapes)
        if phrase is None:
            if _looks_like_an_object(words, k):
                unknown.append(w)
                used[k] = True
            continue
        start, end, color, shape, size = phrase
        fitting = _fitting(vocabulary, color, shape, size)
        if not fitting:
            continue  # a shape word no object has ("the cylinder" among boxes): not a reference
        for j in range(start, end):
            used[j] = True
        said = " ".join(words[start:end])
        if len(fitting) > 1:
            ambiguous.append(Ambiguity(said, tuple(sorted(fitting)), _describe(color, shape, size)))
            continue
        found.append(Mention(fitting[0], k, _relation(words, start), said, (start, end)))
    return found, unknown, ambiguous


def _phrase(
    words: list[str], k: int, colors: set[str], shapes: set[str]
) -> tuple[int, int, str | None, str | None, int] | None:
    """The object phrase starting at ``k``: (start, end, colour, shape, size sign) or None.

    A size word stands up to two words before a colour or shape word ("the tall red puck"), or
    before "one" ("the tall one"). Box words (brick, block, ...) name a shape only in a cell of
    several shapes: among boxes alone "the brick" means the one named before."""
    w = words[k]
    size = next((SIZE_WORDS[x] for x in words[max(0, k - 2) : k] if x in SIZE_WORDS), 0)
    if w in SIZE_WORDS and k + 1 < len(words) and words[k + 1] == "one":
        return k, k + 2, None, None, SIZE_WORDS[w]
    color = w if w in colors else None
    shape_at = k + 1 if color is not None else k
    shape = _shape_of(words[shape_at], shapes) if shape_at < len(words) else None
    if color is None and shape is None:
        return None
    start = next((j for j in range(max(0, k - 2), k) if words[j] in SIZE_WORDS), k)
    return start, (shape_at + 1 if shape is not None else k + 1), color, shape, size


def _shape_of(word: str, shapes: set[str]) -> str | None:
    shape = SHAPE_WORDS.get(word)
    if shape == "box" and len(shapes) < 2:
        return None
    return shape


def _fitting(vocabulary: Vocabulary, color: str | None, shape: str | None, size: int) -> list[str]:
    """The objects of ``color`` and ``shape`` (a shape no object of that colour has is a loose word,
    "the red brick" for a red puck), the tallest or the shortest of them with ``size``; movable ones
    before fixtures when a phrase without a colour fits both."""
    objects = list(vocabulary.objects)
    if color is not None:
        objects = [o for o in objects if o.color.lower() == color]
    if shape is not None:
        shaped = [o for o in objects if o.shape == shape]
        objects = shaped if shaped or color is None else objects
    if color is None and any(not o.fixed for o in objects):
        objects = [o for o in objects if not o.fixed]
    if size and len(objects) > 1:
        best = max(o.size[2] * size for o in objects)
        objects = [o for o in objects if abs(o.size[2] * size - best) < 1e-9]
    return [o.name for o in objects]


def _describe(color: str | None, shape: str | None, size: int) -> str:
    """How objects that fit a phrase are called: "red", "tall cylinders", "the tallest"."""
    size_word = "" if not size else ("tallest" if size > 0 else "shortest")
    if color is None and shape is None:
        return f"the {size_word}"
    parts = [*([size_word] if size_word else []), *([color] if color else []), *([f"{shape}s"] if shape else [])]
    return " ".join(parts)


def _looks_like_an_object(words: list[str], k: int) -> bool:
    w = words[k]
    if w in NOT_A_NAME or w in NOUNS or w in NUMBER_WORDS or w in UNITS or not w.isalpha():
        return False
    following = words[k + 1] if k + 1 < len(words) else ""
    return (following in NOUNS and following != "one") or (following == "one" and k > 0 and words[k - 1] == "the")


def _relation(words: list[str], k: int) -> str:
    start = max(0, k - 4)
    for j in range(k - 1, start - 1, -1):
        w = words[j]
        if w in ON_WORDS or (w == "of" and j > 0 and words[j - 1] == "top"):
            return "on"
        if w in REFERENCE_WORDS:
            return "ref"
        if w in ("the", "a", "an", "tall", "short", "small", "big", "large", "little"):
            continue
        break
    return "direct"


def _mark_held(words: list[str], used: list[bool]) -> bool:
    text = " ".join(words)
    return any(" ".join(p) in text for p in HELD_PHRASES)


def _pronoun_relation(words: list[str]) -> bool:
    for k, w in enumerate(words):
        if w in ("it", "that", "this") or (w in NOUNS and k > 0 and words[k - 1] in ("that", "this", "same")):
            start = k - 1 if w in NOUNS else k
            if _relation(words, start) != "direct":
                return True
    return False


def _definite_noun(words: list[str], objects: list[Mention]) -> bool:
    """ "the brick", "that block", "the same one": a reference to a brick named before."""
    def named(k: int) -> bool:
        return any(m.covers(k) for m in objects)

    for k, w in enumerate(words):
        if named(k):
            continue  # "the brick" that names a box among other shapes
        if w in NOUNS - {"one"} or (w == "one" and k > 0 and words[k - 1] in ("same", "that", "this")):
            before = k - 1
            if before >= 0 and not named(before) and words[before] in ("the", "that", "this", "same"):
                return True
    return False


# --- numbers, directions, rotations --------------------------------------------------------


@dataclass
class _Quantity:
    value: float
    kind: str  # "length" (cm) | "angle" (degrees) | "bare"
    position: int
    end: int
    paired: bool = False


def _quantities(words: list[str], used: list[bool]) -> list[_Quantity]:
    found: list[_Quantity] = []
    k = 0
    while k < len(words):
        for phrase, degrees in TURNS.items():
            if tuple(words[k : k + len(phrase)]) == phrase:
                found.append(_Quantity(degrees, "angle", k, k + len(phrase)))
                k += len(phrase)
                break
        else:
            value, end = _number(words, k)
            if value is None or used[k]:
                k += 1
                continue
            kind = "bare"
            if end < len(words) and words[end] in UNITS:
                kind, factor = UNITS[words[end]]
                value *= factor
                end += 1
            found.append(_Quantity(round(value, 6), kind, k, end))
            k = end
    return found


def _number(words: list[str], k: int) -> tuple[float | None, int]:
    sign = 1.0
    start = k
    if words[k] in ("-", "minus") and k + 1 < len(words):
        sign, k = -1.0, k + 1
    w = words[k]
    if re.fullmatch(r"\d+(?:\.\d+)?|\.\d+", w):
        return sign * float(w), k + 1
    following = words[k + 1] if k + 1 < len(words) else ""
    if w in NUMBER_WORDS and (w != "one" or following in UNITS or following in COUNTED_NOUNS):
        value = float(NUMBER_WORDS[w])
        k += 1
        if value >= 20 and k < len(words) and words[k] in NUMBER_WORDS and NUMBER_WORDS[words[k]] < 10:
            value += NUMBER_WORDS[words[k]]
            k += 1
        return sign * value, k
    if start != k:
        return None, start
    return None, k


@dataclass
class _Direction:
    vector: Vector
    position: int
    end: int
    text: str
    paired: bool = False


def _directions(words: list[str], used: list[bool]) -> list[_Direction]:
    found: list[_Direction] = []
    phrases = sorted(DIRECTIONS, key=len, reverse=True)
    picking = [k for k, w in enumerate(words) if w in ("pick", "picks", "picking", "picked")]
    k = 0
    while k < len(words):
        if words[k] == "up" and picking and picking[0] < k:  # "pick it up" is no direction
            k += 1
            continue
        for phrase in phrases:
            if tuple(words[k : k + len(phrase)]) == phrase and not any(used[k : k + len(phrase)]):
                found.append(_Direction(DIRECTIONS[phrase], k, k + len(phrase), " ".join(phrase)))
                k += len(phrase)
                break
        else:
            if words[k] in ("x", "y", "z") and not _rotation_axis_context(words, k):
                signed = k > 0 and words[k - 1] in ("-", "minus", "negative")
                vector = tuple((-1.0 if signed else 1.0) if i == AXES[words[k]] else 0.0 for i in range(3))
                found.append(_Direction(vector, k - signed, k + 1, words[k]))  # type: ignore[arg-type]
            k += 1
    return found


def _rotation_axis_context(words: list[str], k: int) -> bool:
    return any(w in ("about", "around", "axis") for w in words[max(0, k - 3) : k + 2]) and any(
        w in ROTATION_VERBS or w in CLOCKWISE for w in words
    )


def _pair(
    words: list[str], quantities: list[_Quantity], directions: list[_Direction]
) -> tuple[Vector, int, list[str], list[_Quantity]]:
    """Each distance with its direction: "5 cm to the left", "left 5 cm", "left by 5 cm"."""
    total = [0.0, 0.0, 0.0]
    moves = 0
    lengths = [q for q in quantities if q.kind in ("length", "bare")]
    for q in lengths:
        after = _next_direction(words, q.end, directions)
        if after is None:
            after = _previous_direction(words, q.position, directions)
        if after is None:
            continue
        q.paired = after.paired = True
        for i in range(3):
            total[i] += after.vector[i] * q.value
        moves += 1
    verb = next((VERB_DIRECTIONS[w] for w in words if w in VERB_DIRECTIONS), None)
    if verb is not None:
        for q in lengths:
            if not q.paired and not moves:
                q.paired = True
                for i in range(3):
                    total[i] += verb[i] * q.value
                moves += 1
    covered = {i for d in directions if d.paired for i in range(3) if d.vector[i]}
    bare = [d.text for d in directions if not d.paired and not any(d.vector[i] for i in covered)]
    unpaired = [q for q in quantities if not q.paired]
    return (total[0], total[1], total[2]), moves, bare, unpaired


def _next_direction(words: list[str], k: int, directions: list[_Direction]) -> _Direction | None:
    while k < len(words) and words[k] in FILLER_WORDS:
        k += 1
    return next((d for d in directions if d.position == k and not d.paired), None)


def _previous_direction(words: list[str], k: int, directions: list[_Direction]) -> _Direction | None:
    k -= 1
    while k >= 0 and words[k] in ("by", "of", "about", "another", "extra"):
        k -= 1
    return next((d for d in directions if d.end == k + 1 and not d.paired), None)


def _rotation(words: list[str], unpaired: list[_Quantity]) -> tuple[Vector, int, list[_Quantity]]:
    rotating = any(w in ROTATION_VERBS for w in words) or any(w in CLOCKWISE for w in words)
    angles = [q for q in unpaired if q.kind == "angle" or (q.kind == "bare" and rotating and not _has_length(words))]
    leftover = [q for q in unpaired if q not in angles]
    if not angles:
        return (0.0, 0.0, 0.0), 0, leftover
    total = [0.0, 0.0, 0.0]
    axis = _axis(words)
    sign = 1.0
    for k, w in enumerate(words):
        if w in CLOCKWISE:
            sign = CLOCKWISE[w]
            if w in ("counter", "anti") and k + 1 < len(words) and words[k + 1] != "clockwise":
                sign = 1.0
            break
    for q in angles:
        total[axis] += sign * q.value
    return (total[0], total[1], total[2]), len(angles), leftover


def _has_length(words: list[str]) -> bool:
    return any(w in UNITS and UNITS[w][0] == "length" for w in words)


def _axis(words: list[str]) -> int:
    for k, w in enumerate(words):
        if w in ("roll", "pitch", "yaw"):
            return AXES[w]
        if w in ("x", "y", "z") and _rotation_axis_context(words, k):
            return AXES[w]
    return 2


def numbers_in(text: str) -> list[float]:
    """Every quantity in ``text``, converted to cm or degrees (bare numbers as they are)."""
    words = [w.lower() for w in split_words(text)]
    return [q.value for q in _quantities(words, [False] * len(words))]
