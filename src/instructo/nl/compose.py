"""Intents plus slots to instruction calls, or a ``MissingError`` naming what the sentence left out.

Placing a held brick on another needs the tip ``h + d`` above the lower brick's key point
(its top), where ``h`` is the held brick's height and ``d`` the drop offset: the tip holds
the brick by its top, and drop_brick lowers it ``d`` before letting go. Beside another brick,
on the table, the tip goes ``h - h_ref + d`` above that brick's key point. Heights come from
the graph (``ObjectRecord.size``), so a tall brick on a short one is right too.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

from instructo.api.commands import COMMANDS
from instructo.api.spec import call_signature
from instructo.nl.slots import Slots
from instructo.nl.vocabulary import Vocabulary
from instructo.nl.words import Vector

DEFAULT_OFFSET_CM: float = COMMANDS["pickup_brick"].default("offset")  # drop_brick's too
DEFAULT_SHOW: int = COMMANDS["show_last_n_tasks"].default("n")

#: The intents the example bank knows, each to its composer below.
INTENTS = (
    "pickup",
    "drop",
    "move_hand",
    "move_by_object",
    "place",
    "carry",
    "grasp",
    "release",
    "locate",
    "do_skill",
    "save",
    "show",
    "stop",
    "undo",
    "pause",
    "resume",
    "step",
    "clear_breaks",
    "skills",
    "state",
    "chat",
)
_SINGULAR = {"task", "step", "instruction", "move", "action", "command", "one"}


class MissingError(Exception):
    """The clause lacks something the intent needs; ``reason`` says what, in words for the user."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class Context:
    """What "it" means and what the robot holds, as the clauses of one sentence go by."""

    held: str | None = None
    last: str | None = None


def compose(intent: str, slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    """The calls for ``intent``; updates ``context`` only when it succeeds. Raises MissingError."""
    trial = Context(context.held, context.last)
    calls = _COMPOSERS[intent](slots, trial, vocabulary)
    context.held, context.last = trial.held, trial.last
    return calls


# --- the robot's commands ------------------------------------------------------------------


def _pickup(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    named = sorted({m.name for m in slots.objects})
    if len(named) > 1:
        raise MissingError(f"the gripper holds one brick at a time; which of {', '.join(named)}?")
    target = _the_object(slots, context, prefer="direct")
    offset = _offset(slots)
    context.held = context.last = target
    return [call_signature("pickup_brick", [target], {"offset": offset})]


def _drop(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    if slots.relation_objects():
        raise MissingError("to put the brick on or beside another, say e.g. 'put it on the blue brick'")
    if any(slots.translation[:2]):
        raise MissingError("drop_brick only lowers the brick; move it first, then drop it")
    named = [m.name for m in slots.direct_objects()]
    if named and context.held is not None and named[0] != context.held:
        raise MissingError(f"the robot holds the {context.held} brick, not the {named[0]} one")
    context.held = None
    return [_drop_call(_offset(slots), slots.rotation)]


def _grasp(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    if slots.objects or slots.pronoun:
        raise MissingError("grasp() takes what is under the cup; to pick up a brick, say 'pick up the red brick'")
    if slots.has("off", "release", "stop"):
        raise MissingError("suction on or off?")
    return ["grasp()"]


def _release(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    if slots.objects or slots.pronoun or slots.distances or any(slots.rotation):
        raise MissingError("to put a brick down, say e.g. 'drop the brick'")
    if slots.has("on") and not slots.has("off"):
        raise MissingError("suction on or off?")
    context.held = None
    return ["release()"]


def _locate(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    if not slots.has("where", "locate", "position", "located"):  # "go to the blue brick" is a move
        raise MissingError("to locate a brick, ask e.g. 'where is the red brick'")
    named = sorted({m.name for m in slots.objects})
    if len(named) > 1:
        raise MissingError(f"one brick at a time: which of {', '.join(named)}?")
    target = _the_object(slots, context, prefer="direct")
    context.last = target
    return [call_signature("locate", [target], {})]


def _move_hand(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    if slots.relation_objects() or slots.pronoun_relation:
        raise MissingError("a move relative to an object is move_by_object; say how far from it, e.g. '5 cm above it'")
    _exact(slots)
    if not slots.moves and not slots.rotations:
        if slots.distances:
            raise MissingError("which way? say e.g. '5 cm to the left', 'up 5 cm', 'forward 10 cm'")
        raise MissingError("how far, and which way? e.g. 'move the hand 5 cm to the left' or 'rotate it 90 degrees'")
    kwargs: dict[str, object] = {}
    if slots.rotations:
        kwargs["orientation"] = _numbers(slots.rotation)
    if slots.moves:
        kwargs["translation"] = _numbers(slots.translation)
    return [call_signature("move_hand", [], kwargs)]


def _move_by_object(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    references = sorted({m.name for m in slots.objects})
    if len(references) > 1:
        raise MissingError(f"relative to one brick at a time; which of {', '.join(references)}?")
    if slots.relation_objects():
        reference = slots.relation_objects()[0].name
    elif slots.pronoun_relation and context.last:
        reference = context.last
    elif slots.pronoun_relation:
        raise MissingError("relative to which brick? nothing has been named yet")
    else:
        raise MissingError("relative to which brick? e.g. '5 cm above the red brick'")
    _exact(slots, allow_vague=bool(slots.moves))
    if slots.rotations:
        raise MissingError("move_by_object keeps the tip's orientation; rotate with a separate instruction")
    context.last = reference
    return [call_signature("move_by_object", [reference], {"translation": _numbers(slots.translation)})]


def _place(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    held = context.held
    named = [m.name for m in slots.direct_objects() if m.name != held]
    if named and not slots.held_reference:  # "put the yellow brick on the red one": not the held brick
        return _carry_object(named[0], slots, context, vocabulary)
    if held is None:
        if slots.pronoun and context.last is not None and not slots.held_reference:
            return _carry_object(context.last, slots, context, vocabulary)
        raise MissingError("the robot holds no brick that I know of; pick one up first, e.g. 'pick up the red brick'")
    return _put(held, slots, context, vocabulary)


def _carry(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    direct = slots.direct_objects()
    if direct:
        moved = direct[0].name
    elif slots.pronoun and (context.held or context.last):
        moved = context.held or context.last  # type: ignore[assignment]
    elif slots.pronoun:
        raise MissingError("which brick is 'it'? the robot holds no brick that I know of; name it by its color")
    else:
        raise MissingError("which brick should I move? e.g. 'put the red brick on the blue one'")
    return _carry_object(moved, slots, context, vocabulary)


def _carry_object(moved: str, slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    calls = [] if context.held == moved else [call_signature("pickup_brick", [moved], {"offset": DEFAULT_OFFSET_CM})]
    context.held = context.last = moved
    if _base(slots, moved) is not None:
        return calls + _put(moved, slots, context, vocabulary)
    _exact(slots)
    if not slots.moves:
        raise MissingError(f"where should the {moved} brick go? e.g. 'on the blue brick' or '10 cm to the left'")
    context.held = None
    return [
        *calls,
        call_signature("move_hand", [], {"translation": _numbers(slots.translation)}),
        _drop_call(DEFAULT_OFFSET_CM, slots.rotation),
    ]


def _put(held: str, slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    base = _base(slots, held)
    if base is None:
        raise MissingError(
            "onto or beside which brick? e.g. 'on the blue brick' or '10 cm to the left of the blue brick'"
        )
    h_held, h_base = vocabulary.height_cm(held), vocabulary.height_cm(base)
    if h_held is None or h_base is None:
        raise MissingError(f"the graph has no size for {held if h_held is None else base}")
    x, y, z = slots.translation
    if z:
        raise MissingError(f"say 'on the {base} brick' or 'N cm to the left of the {base} brick'")
    if x or y:
        height = h_held - h_base + DEFAULT_OFFSET_CM  # on the table beside the base brick
    else:
        if slots.vague:
            raise MissingError(
                f"where exactly, relative to the {base} brick? e.g. '10 cm to the left of the {base} brick'"
            )
        height = h_held + DEFAULT_OFFSET_CM  # on top of it
    context.held = None
    context.last = held
    return [
        call_signature("move_by_object", [base], {"translation": _numbers((x, y, height))}),
        _drop_call(DEFAULT_OFFSET_CM, slots.rotation),
    ]


def _base(slots: Slots, moved: str) -> str | None:
    return next((m.name for m in slots.relation_objects() if m.name != moved), None)


# --- skills and history --------------------------------------------------------------------


def _do_skill(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    if not slots.skills:
        saved = ", ".join(s.name for s in vocabulary.custom_skills) or "none yet"
        raise MissingError(f"which saved skill? saved skills: {saved}")
    if len(set(slots.skills)) > 1:
        raise MissingError(f"one skill at a time, please: {', '.join(slots.skills)}")
    skill = vocabulary.library[slots.skills[0]]
    mapping = _mapping(slots, skill.roles)
    context.held = None
    return [call_signature("do_skill_from_library", [skill.name, mapping], {})]


def _mapping(slots: Slots, roles: tuple[str, ...]) -> dict[str, str]:
    """{role: new object} from "orange instead of yellow", "replace yellow with orange", "to purple"."""
    words, mentions = slots.words, list(slots.objects)
    swapping = any(w in ("replace", "swap", "exchange", "map", "substitute") for w in words)
    mapping: dict[str, str] = {}
    paired: set[int] = set()
    for a, b in itertools.pairwise(mentions):
        if a.position in paired or b.position in paired:
            continue
        between = " ".join(words[a.position + 1 : b.position])
        if any(p in between for p in ("instead of", "in place of", "rather than")) or (
            between.split()[-1:] == ["for"] and not swapping
        ):
            old, new = b.name, a.name
        elif swapping or any(w in between.split() for w in ("with", "to", "->", "becomes", "by", "into", "as", "for")):
            old, new = a.name, b.name
        else:
            continue
        mapping[old] = new
        paired |= {a.position, b.position}
    free = [r for r in roles if r not in mapping]
    for mention in (m for m in mentions if m.position not in paired):
        if not free:
            raise MissingError(f"the skill has roles {', '.join(roles)}; which does {mention.name} replace?")
        role = free.pop(0)
        if mention.name != role:
            mapping[role] = mention.name
    return mapping


def _save(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    if slots.skill_name is None:
        raise MissingError("under what name? e.g. 'save the last 3 tasks as AlignBrick'")
    count = slots.count if slots.count is not None else _singular_count(slots)
    if count is None:
        raise MissingError(f"how many of the last tasks? e.g. 'save the last 3 tasks as {slots.skill_name}'")
    return [call_signature("save_last_n_tasks", [slots.skill_name, count], {})]


def _show(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    count = slots.count if slots.count is not None else _singular_count(slots) or DEFAULT_SHOW
    return [call_signature("show_last_n_tasks", [count], {})]


def _singular_count(slots: Slots) -> int | None:
    words = slots.words
    for k, w in enumerate(words[:-1]):
        if w in ("last", "previous", "latest") and words[k + 1] in _SINGULAR:
            return 1
    return None


def _bare(name: str) -> Callable[[Slots, Context, Vocabulary], list[str]]:
    def make(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
        return [f"{name}()"]

    return make


def _chat(slots: Slots, context: Context, vocabulary: Vocabulary) -> list[str]:
    raise MissingError("that is not an instruction for the robot")


# --- helpers -------------------------------------------------------------------------------


def _the_object(slots: Slots, context: Context, prefer: str) -> str:
    ordered = slots.relation_objects() + slots.direct_objects()
    if prefer == "direct":
        ordered = slots.direct_objects() + slots.relation_objects()
    if ordered:
        return ordered[0].name
    if slots.held_reference and context.held:
        return context.held
    if slots.pronoun and context.last:
        return context.last
    if slots.pronoun:
        raise MissingError("which brick do you mean? nothing has been named yet")
    raise MissingError("which brick? name it by its color, e.g. 'the red brick'")


def _offset(slots: Slots) -> float:
    if slots.distances:
        return _number(abs(slots.distances[0]))
    x, y, z = slots.translation
    if slots.moves and not x and not y:
        return _number(abs(z))
    return DEFAULT_OFFSET_CM


def _exact(slots: Slots, *, allow_vague: bool = False) -> None:
    if slots.bare_directions:
        raise MissingError(
            f"how far {slots.bare_directions[0]}? give a distance, e.g. '5 cm {slots.bare_directions[0]}'"
        )
    vague = [w for w in slots.vague if w in ("bit", "little", "somewhere")]
    if vague or (slots.vague and not allow_vague):
        raise MissingError("where exactly? give distances and directions, e.g. '10 cm to the left of the blue brick'")


def _drop_call(offset: float, rotation: Vector) -> str:
    if any(rotation):
        return call_signature("drop_brick", [], {"orientation": _numbers(rotation), "offset": offset})
    return call_signature("drop_brick", [], {"offset": offset})


def _number(value: float) -> float:
    rounded = round(float(value), 4)
    return int(rounded) if rounded.is_integer() else rounded


def _numbers(vector: Vector) -> list[float]:
    return [_number(v) + 0 for v in vector]  # + 0 turns -0.0 into 0.0


_COMPOSERS: dict[str, Callable[[Slots, Context, Vocabulary], list[str]]] = {
    "pickup": _pickup,
    "drop": _drop,
    "move_hand": _move_hand,
    "move_by_object": _move_by_object,
    "place": _place,
    "carry": _carry,
    "grasp": _grasp,
    "release": _release,
    "locate": _locate,
    "do_skill": _do_skill,
    "save": _save,
    "show": _show,
    "stop": _bare("stop"),
    "undo": _bare("undo"),
    "pause": _bare("pause"),
    "resume": _bare("resume"),
    "step": _bare("step"),
    "clear_breaks": _bare("clear_breaks"),
    "skills": _bare("skills"),
    "state": _bare("state"),
    "chat": _chat,
}
