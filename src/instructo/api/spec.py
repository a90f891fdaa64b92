"""What a command is: a frozen spec (name, parameters, what it returns, how it is shown and built).

Everything else about a command is derived from its spec, once: the Session method and its
help (``api/methods.py``, generated), the bare functions, argument binding and validation (units
converted to SI here, through ``instructo.units``), the text-instruction parser, the natural-language
check and the language model's prompt and schema, the service's routes and OpenAPI schema, the
built-in skills' library records, ``skills()``, the page and the docs' command tables. What is
special about a command is a field of its spec (its ``traits``, its ``answer``), never its name.
The tables of specs are ``CommandTable``s, frozen; the default one is ``instructo.api.commands``.

    CommandSpec                   Param(name, kind, default, shown, doc)
      name, doc, params  ───────►   kind: Number | Vector3 | Count | ObjectRef | NewSkillName
      kind: task | meta | query           | SavedSkillName | RemovableSkillName | RoleMapping | Choice | Flag
      returns: task | table | state      each: convert(value) -> SI value, schema() -> JSON schema,
      traits: defines a skill, ...             hint (its Python type, as text)
      answer(backend, asked): the body of a meta or query command
      build(world, values) -> Instruction (skill, signature as typed, SI params, object roles)
"""

from __future__ import annotations

import enum
import inspect
import keyword
import logging
import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

from instructo import units
from instructo.api.catalog import ObjectCatalog
from instructo.errors import ValidationError
from instructo.kg.records import SkillKind, SkillRecord
from instructo.skills.library import Control

log = logging.getLogger("instructo")

REQUIRED: Any = inspect.Parameter.empty
MAX_HISTORY = 10_000
_SKILL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,63}")
#: Color words a skill may not be named after, besides the objects' own colors (an object of that
#: color may come later, and "the pink brick" must never mean a skill).
COLOR_WORDS = frozenset({
    "red", "green", "blue", "yellow", "orange", "purple", "pink", "violet", "magenta", "cyan",
    "black", "white", "gray", "grey", "brown",
})


class World(Protocol):
    """What validation reads: the objects an instruction may name, the skill library, the commands."""

    @property
    def catalog(self) -> ObjectCatalog: ...

    @property
    def library(self) -> Mapping[str, SkillRecord]: ...

    @property
    def commands(self) -> CommandTable: ...


@dataclass(frozen=True)
class Instruction:
    """A validated instruction, ready to become a Tasked event."""

    skill: str
    signature: str
    params: Mapping[str, Any] = field(default_factory=dict)  # SI
    objects: tuple[tuple[str, str], ...] = ()  # (role, object name)


# --- parameter kinds -----------------------------------------------------------------------------


class Unit(enum.Enum):
    """An instruction unit and its conversion to SI (the only one)."""

    CM = "cm"
    DEGREES = "degrees"
    NONE = ""

    def to_si(self, value: float) -> float:
        if self is Unit.CM:
            return units.cm_to_m(value)
        if self is Unit.DEGREES:
            return units.deg_to_rad(value)
        return value


@dataclass(frozen=True)
class Number:
    """A number in ``unit`` from ``low`` to ``high``, converted to SI."""

    low: float
    high: float
    unit: Unit = Unit.NONE
    hint: str = "float"

    def convert(self, value: Any, name: str, world: World) -> float:
        return self.unit.to_si(_number(value, name, self.low, self.high, self.unit.value))

    def schema(self) -> dict[str, Any]:
        return {"type": "number", "minimum": self.low, "maximum": self.high}


@dataclass(frozen=True)
class Vector3:
    """Three numbers [x, y, z] in ``unit``, each within +-``limit``, converted to SI."""

    limit: float
    unit: Unit
    hint: str = "Sequence[float]"

    def convert(self, value: Any, name: str, world: World) -> list[float]:
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise ValidationError(f"{name} must be 3 numbers [x, y, z] in {self.unit.value}, got {value!r}")
        numbers = [_number(v, f"each {name} value", -self.limit, self.limit, self.unit.value) for v in value]
        if self.unit is Unit.CM and any(numbers) and all(abs(v) < 1 for v in numbers):
            log.warning(
                "%s=%s is in cm: under 1 cm on every axis; if you meant metres, that is %s",
                name,
                literal(list(value)),
                literal([round(v * 100, 6) for v in numbers]),
            )
        return [self.unit.to_si(v) for v in numbers]

    def schema(self) -> dict[str, Any]:
        item = {"type": "number", "minimum": -self.limit, "maximum": self.limit}
        return {"type": "array", "items": item, "minItems": 3, "maxItems": 3}


@dataclass(frozen=True)
class Count:
    """A whole number from 1 to ``high``."""

    high: int = MAX_HISTORY
    hint: str = "int"

    def convert(self, value: Any, name: str, world: World) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= self.high:
            raise ValidationError(f"{name} must be a whole number from 1 to {self.high}, got {value!r}")
        return value

    def schema(self) -> dict[str, Any]:
        return {"type": "integer", "minimum": 1, "maximum": self.high}


@dataclass(frozen=True)
class ObjectRef:
    """An object by name or color; the task acts on it in ``role``. With ``places``, a place
    (``"tray.slot1"``: an object's name, a dot, the place's name) as well."""

    role: str
    places: bool = False
    hint: str = "str"

    def convert(self, value: Any, name: str, world: World) -> str:
        if self.places:
            return world.catalog.reference(value).name
        return world.catalog.resolve(value).name

    def schema(self) -> dict[str, Any]:
        what = "an object's name or color" + (", or a place ('tray.slot1')" if self.places else "")
        return {"type": "string", "minLength": 1, "description": what}


@dataclass(frozen=True)
class NewSkillName:
    """A name for a new skill: a letter then letters, digits or _, not taken in the library."""

    hint: str = "str"

    def convert(self, value: Any, name: str, world: World) -> str:
        if not isinstance(value, str) or not _SKILL_NAME.fullmatch(value) or keyword.iskeyword(value):
            if isinstance(value, str):
                self._refuse_confusable(value, world)  # "tray.slot1" is a place before it is a bad name
            raise ValidationError(
                f"a skill name is a letter then letters, digits or _ (at most 64), like 'AlignBrick'; got {value!r}"
            )
        library = world.library
        if value in library:
            raise ValidationError(
                f"the library already has a skill named {value!r} ({library[value].kind.value}); choose another name"
            )
        self._refuse_confusable(value, world)
        return value

    @staticmethod
    def _refuse_confusable(value: str, world: World) -> None:
        confused = confusable(value, world)
        if confused:
            raise ValidationError(
                f"a skill may not be named {value!r}: that is {confused}, and instructions naming it "
                "would be ambiguous; choose another name, like 'AlignBrick'"
            )

    def schema(self) -> dict[str, Any]:
        return {"type": "string", "pattern": f"^{_SKILL_NAME.pattern}$"}


def confusable(name: str, world: World) -> str | None:
    """What ``name`` would be confused with (an object, a place, a color or a command), in words; None
    if nothing.

    Compared case-insensitively: plain English does not tell 'Blue' from 'blue'."""
    key = name.lower()
    for obj in world.catalog.objects.values():
        if obj.name.lower() == key:
            return f"the name of an object ({obj.name})"
        place = next((p for p in obj.place_names if key in (p.lower(), f"{obj.name}.{p}".lower())), None)
        if place is not None:
            return f"the name of a place ({obj.name}.{place})"
    colors = {o.color.lower(): o.name for o in world.catalog.objects.values()}
    if key in colors:
        return f"a color (of {colors[key]})"
    if key in COLOR_WORDS:
        return "a color"
    commands = {c.lower(): c for c in world.commands}
    if key in commands:
        return f"a command ({commands[key]})"
    return None


@dataclass(frozen=True)
class SavedSkillName:
    """The name of a saved (custom) skill."""

    hint: str = "str"

    def convert(self, value: Any, name: str, world: World) -> SkillRecord:
        library = world.library
        skill = library.get(value) if isinstance(value, str) else None
        saved = sorted(s.name for s in library.values() if s.kind is SkillKind.CUSTOM)
        if skill is None:
            raise ValidationError(f"no saved skill named {value!r}; saved skills: {', '.join(saved) or 'none yet'}")
        if skill.kind is not SkillKind.CUSTOM:
            raise ValidationError(self.built_in(skill, ", ".join(saved) or "none yet"))
        return skill

    def built_in(self, skill: SkillRecord, saved: str) -> str:
        """Why a built-in skill is refused here, naming the saved ones."""
        return (
            f"{skill.name} is a built-in {skill.kind.value} skill: call it directly, e.g. {skill.signature}; "
            f"do_skill_from_library runs saved skills ({saved})"
        )

    def schema(self) -> dict[str, Any]:
        return {"type": "string", "minLength": 1}


@dataclass(frozen=True)
class SteppedSkillName:
    """The name of a skill the controller runs step by step: a built-in composite (``pickup_brick``) or a
    saved one."""

    hint: str = "str"

    def convert(self, value: Any, name: str, world: World) -> SkillRecord:
        library = world.library
        skill = library.get(value) if isinstance(value, str) else None
        stepped = (SkillKind.COMPOSITE, SkillKind.CUSTOM)
        if skill is None or skill.kind not in stepped or not skill.children:
            names = ", ".join(sorted(s.name for s in library.values() if s.kind in stepped and s.children))
            raise ValidationError(f"no skill named {value!r} that runs in steps; skills that do: {names or 'none'}")
        return skill

    def schema(self) -> dict[str, Any]:
        return {"type": "string", "minLength": 1}


@dataclass(frozen=True)
class RemovableSkillName(SavedSkillName):
    """The name of a saved (custom) skill to remove; built-in skills cannot be removed."""

    def built_in(self, skill: SkillRecord, saved: str) -> str:
        return (
            f"{skill.name} is a built-in {skill.kind.value} skill and cannot be removed; "
            f"forget_skill removes saved skills ({saved})"
        )


@dataclass(frozen=True)
class RoleMapping:
    """``{old: new}``: objects (by name or color) to put in a saved skill's roles."""

    hint: str = "Mapping[str, str] | None"

    def convert(self, value: Any, name: str, world: World) -> dict[Any, Any]:
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            raise ValidationError(f"the mapping must be a dict {{old: new}}, got {type(value).__name__}")
        return dict(value)

    def schema(self) -> dict[str, Any]:
        return {"type": ["object", "null"], "additionalProperties": {"type": "string"}}


@dataclass(frozen=True)
class Choice:
    """One of a few words."""

    values: tuple[str, ...]
    hint: str = "str"

    def convert(self, value: Any, name: str, world: World) -> str:
        if value not in self.values:
            raise ValidationError(f"{name} must be one of {', '.join(map(repr, self.values))}, got {value!r}")
        return str(value)

    def schema(self) -> dict[str, Any]:
        return {"type": "string", "enum": list(self.values)}


@dataclass(frozen=True)
class Text:
    """Plain text of 1 to ``longest`` characters (a goal: ``"red on blue, green on yellow"``)."""

    longest: int = 500
    hint: str = "str"

    def convert(self, value: Any, name: str, world: World) -> str:
        if not isinstance(value, str) or not value.strip() or len(value) > self.longest:
            raise ValidationError(f"{name} must be text of 1 to {self.longest} characters, got {value!r}")
        return value.strip()

    def schema(self) -> dict[str, Any]:
        return {"type": "string", "minLength": 1, "maxLength": self.longest}


@dataclass(frozen=True)
class Flag:
    """True or False (nothing else: not 0, 1 or a word)."""

    hint: str = "bool"

    def convert(self, value: Any, name: str, world: World) -> bool:
        if not isinstance(value, bool):
            raise ValidationError(f"{name} must be True or False, got {value!r}")
        return value

    def schema(self) -> dict[str, Any]:
        return {"type": "boolean"}


ParamKind = (
    Number
    | Vector3
    | Count
    | ObjectRef
    | NewSkillName
    | SavedSkillName
    | SteppedSkillName
    | RemovableSkillName
    | RoleMapping
    | Choice
    | Text
    | Flag
)


class Shown(enum.Enum):
    """How a parameter appears in the call's signature, as a user would type it."""

    POSITIONAL = "positional"
    KEYWORD = "keyword"
    UNLESS_ZERO = "unless zero"  # a keyword, left out while it is all zeros (its default)
    UNLESS_DEFAULT = "unless default"  # a keyword, left out while it equals its default


@dataclass(frozen=True)
class Param:
    name: str
    kind: ParamKind
    default: Any = REQUIRED
    shown: Shown = Shown.KEYWORD
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def schema(self) -> dict[str, Any]:
        schema = self.kind.schema() | ({"description": self.doc} if self.doc else {})
        if not self.required and self.default is not None:
            schema["default"] = list(self.default) if isinstance(self.default, tuple) else self.default
        return schema


# --- commands ------------------------------------------------------------------------------------


class CommandKind(enum.Enum):
    TASK = "task"  # a robot (or controller) task: queued in the graph, run by the controller, waited for
    META = "meta"  # answered by the session and recorded in the graph as done (the paper's Table III)
    QUERY = "query"  # answered by the session; writes nothing


class Trait(enum.Enum):
    """What is special about a command, for the parts that must know (never its name)."""

    DEFINES_SKILL = "defines_skill"  # its ``name`` argument names a new skill (save_last_n_tasks)
    RUNS_SKILL = "runs_skill"  # its ``name`` argument names a saved skill it runs (do_skill_from_library)
    CHANGES_LIBRARY = "changes_library"  # the skill library is different after it (save, forget)
    PRINTS = "prints"  # a script shows its table as it answers (show_last_n_tasks)
    STOPS = "stops"  # interrupts the robot: what Ctrl-C sends while a call waits (stop)
    STEPPING = "stepping"  # holds the running task or moves it on through its steps (pause, resume, step)


Returns = Literal["task", "table", "state"]
Builder = Callable[["CommandSpec", World, Mapping[str, Any], Mapping[str, Any]], Instruction]


@dataclass(frozen=True)
class Asked:
    """A meta or query instruction being answered: what its ``answer`` gets besides the backend.

    ``record``: whether to write it to the graph (False for a retry of one already recorded)."""

    instruction: Instruction
    request_id: str | None
    caller: str
    record: bool


#: The body of a meta or query command: (the local backend, what was asked) -> its result.
Answer = Callable[[Any, Asked], Any]


@dataclass(frozen=True)
class CommandSpec:
    """One instruction of the API, declared once.

    ``strict``: a task command takes ``strict=`` (a failure raises). ``build``: a custom way to
    make its Instruction from the converted values (and the raw ones, for the signature); the
    default makes a task of skill ``name`` with the object parameters as roles. ``answer``: the
    body of a meta or query command (``api/answers.py``). ``skill_kind``: its record in the skill
    library (None: not in the library, as queries are)."""

    name: str
    doc: str
    params: tuple[Param, ...] = ()
    kind: CommandKind = CommandKind.TASK
    returns: Returns = "task"
    strict: bool = True
    build: Builder | None = None
    traits: frozenset[Trait] = frozenset()
    answer: Answer | None = None
    skill_kind: SkillKind | None = SkillKind.COMPOSITE
    control: Control | None = None  # a control skill's: what the controller does for it

    def __post_init__(self) -> None:
        if not self.name.isidentifier() or self.name.startswith("_") or keyword.iskeyword(self.name):
            raise ValidationError(f"a command name is a public Python name, got {self.name!r}")
        if (self.answer is None) != (self.kind is CommandKind.TASK):
            raise ValidationError(f"{self.name}: a meta or query command has an answer, a task command none")
        if (self.control is not None) != (self.skill_kind is SkillKind.CONTROL):
            raise ValidationError(f"{self.name}: a control skill's command says which control it is, others none")

    def has(self, trait: Trait) -> bool:
        return trait in self.traits

    @property
    def summary(self) -> str:
        """The doc's first paragraph on one line: what lists of commands show."""
        return " ".join(self.doc.split("\n\n")[0].split())

    def shown_signature(self) -> str:
        """How it is called, defaults shown: ``show_last_n_tasks(n=10, mine=False)``."""
        shown = [p.name if p.required else f"{p.name}={literal(p.default)}" for p in self.params]
        return f"{self.name}({', '.join(shown)})"

    @property
    def waits(self) -> bool:
        """Whether the call takes ``wait=`` (it becomes a task the controller runs)."""
        return self.kind is CommandKind.TASK

    @property
    def takes_strict(self) -> bool:
        return self.waits and self.strict

    @property
    def tasked(self) -> bool:
        """Whether it writes a Tasked event (so a retried request id can find it)."""
        return self.kind is not CommandKind.QUERY

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise ValidationError(f"{self.name} has no argument {name!r}; its arguments: {self._names()}")

    def default(self, name: str) -> Any:
        return self.param(name).default

    def usage(self) -> str:
        return f"{self.name}({', '.join(self.param_names)})"

    # --- binding and validation

    def bind(self, args: Sequence[Any] = (), kwargs: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The arguments by parameter name; refuses too many, unknown or repeated ones."""
        names = self.param_names
        if len(args) > len(names):
            raise ValidationError(
                f"{self.name} takes at most {len(names)} positional arguments ({self._names()}), got {len(args)}"
            )
        bound = dict(zip(names, args, strict=False))
        for key, value in (kwargs or {}).items():
            if key not in names:
                raise ValidationError(f"{self.name} has no argument {key!r}; its arguments: {self._names()}")
            if key in bound:
                raise ValidationError(f"{self.name} got {key!r} twice")
            bound[key] = value
        return bound

    def complete(self, bound: Mapping[str, Any]) -> dict[str, Any]:
        """Every argument, defaults filled in; refuses missing required ones."""
        missing = [p.name for p in self.params if p.required and p.name not in bound]
        if missing:
            raise ValidationError(f"{self.name} needs {', '.join(missing)}; call it like {self.usage()}")
        return {p.name: bound.get(p.name, p.default) for p in self.params}

    def instruction(self, world: World, bound: Mapping[str, Any]) -> Instruction:
        """Validate ``bound`` arguments against ``world`` and make the Instruction; writes nothing."""
        raw = self.complete(bound)
        values = {p.name: p.kind.convert(raw[p.name], p.name, world) for p in self.params}
        if self.build is not None:
            return self.build(self, world, values, raw)
        roles = tuple((p.kind.role, str(values[p.name])) for p in self.params if isinstance(p.kind, ObjectRef))
        params = {p.name: values[p.name] for p in self.params if not isinstance(p.kind, ObjectRef)}
        return Instruction(self.name, self.signature(raw), params, roles)

    def signature(self, raw: Mapping[str, Any]) -> str:
        """The call as the user would type it: ``pickup_brick('red', offset=3)``."""
        args: list[Any] = []
        kwargs: dict[str, Any] = {}
        for p in self.params:
            value = raw.get(p.name, p.default)
            if p.shown is Shown.POSITIONAL:
                args.append({} if value is None and isinstance(p.kind, RoleMapping) else value)
            elif p.shown is Shown.UNLESS_DEFAULT:
                if value != p.default:
                    kwargs[p.name] = value
            elif p.shown is Shown.KEYWORD or any(x != 0 for x in value):
                kwargs[p.name] = value
        return call_signature(self.name, args, kwargs)

    # --- derived surfaces

    @property
    def result_hint(self) -> str:
        """What the Session method returns, as a Python type in text."""
        return {"task": "TaskResult", "table": "Table", "state": "dict[str, Any]"}[self.returns]

    def python_parameters(self) -> list[inspect.Parameter]:
        """The Session method's parameters (no ``self``): the command's, then ``wait=`` and
        ``strict=`` if it takes them; annotations are the kinds' hints, as text."""
        positional, keyword_only = inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY
        parameters = [
            inspect.Parameter(p.name, positional, default=p.default, annotation=p.kind.hint) for p in self.params
        ]
        if self.waits:
            parameters.append(inspect.Parameter("wait", keyword_only, default=True, annotation="bool"))
        if self.takes_strict:
            parameters.append(inspect.Parameter("strict", keyword_only, default=False, annotation="bool"))
        return parameters

    def python_signature(self) -> inspect.Signature:
        """The bare function's signature (the method's without ``self``)."""
        return inspect.Signature(self.python_parameters(), return_annotation=self.result_hint)

    def body_schema(self) -> dict[str, Any]:
        """The JSON schema of the command's request body, exact: ranges, required names, nothing else."""
        schema: dict[str, Any] = {
            "type": "object",
            "title": f"{self.name} arguments",
            "properties": {p.name: p.schema() for p in self.params},
            "additionalProperties": False,
        }
        required = [p.name for p in self.params if p.required]
        if required:
            schema["required"] = required
        return schema

    def _names(self) -> str:
        return ", ".join(self.param_names) or "none"


class CommandTable(Mapping[str, CommandSpec]):
    """Commands by name, in declaration order; frozen (``extended`` makes a new table)."""

    def __init__(self, specs: Sequence[CommandSpec]) -> None:
        table: dict[str, CommandSpec] = {}
        for spec in specs:
            if spec.name in table:
                raise ValidationError(f"a command named {spec.name!r} is declared twice")
            table[spec.name] = spec
        self._specs = table

    def __getitem__(self, name: str) -> CommandSpec:
        return self._specs[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def __repr__(self) -> str:
        return f"CommandTable({', '.join(self._specs)})"

    def __hash__(self) -> int:  # frozen: a default for frozen dataclasses' fields (equal tables share names)
        return hash(tuple(self._specs))

    def extended(self, *specs: CommandSpec) -> CommandTable:
        """This table with ``specs`` added (a new table: a session of its own can run on it)."""
        return CommandTable([*self._specs.values(), *specs])

    def allowed(self) -> str:
        """The commands as they are called, for messages: ``pickup_brick(obj, offset), ...``."""
        return ", ".join(s.usage() for s in self._specs.values())

    def command(self, name: Any) -> CommandSpec:
        """The spec of command ``name``; refuses an unknown one, naming those allowed."""
        spec = self._specs.get(name) if isinstance(name, str) else None
        if spec is None:
            raise ValidationError(f"unknown command {name!r}; allowed: {self.allowed()}")
        return spec

    def with_trait(self, trait: Trait) -> list[CommandSpec]:
        return [s for s in self._specs.values() if trait in s.traits]


# --- signatures as typed ---------------------------------------------------------------------------


def call_signature(name: str, args: Sequence[Any], kwargs: Mapping[str, Any]) -> str:
    """The call as the user would type it: ``pickup_brick('red', offset=3)``."""
    parts = [literal(a) for a in args] + [f"{k}={literal(v)}" for k, v in kwargs.items()]
    return f"{name}({', '.join(parts)})"


def literal(value: Any) -> str:
    if isinstance(value, tuple):
        value = list(value)
    if isinstance(value, list):
        return "[" + ", ".join(literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{literal(k)}: {literal(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _number(value: Any, name: str, low: float, high: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValidationError(f"{name} must be a number of {unit} from {low:g} to {high:g}, got {value!r}")
    if not low <= value <= high:
        raise ValidationError(f"{name} must be from {low:g} to {high:g} {unit}, got {value!r}")
    return float(value)
