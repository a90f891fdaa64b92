"""What a sentence may name, read from the knowledge graph at the moment it is translated.

Objects (names, colors, heights), the skill library (custom skills with their roles) and
the recent history (what "it" refers to, what the robot holds). Nothing is learned or
cached: a skill saved a moment ago, or a new object, is known at the next sentence.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from instructo.api.catalog import ObjectCatalog
from instructo.api.commands import COMMANDS
from instructo.api.spec import CommandTable
from instructo.kg.records import ObjectRecord, SkillKind, SkillRecord

RECENT_TASKS = 5


@dataclass(frozen=True)
class Vocabulary:
    """Plain data a translator reads: objects, skills, and the context of the last tasks.

    ``last_objects``: the objects the latest robot task acted on, in role order (what "it"
    means); ``held``: the object the robot holds now, if known.
    """

    objects: tuple[ObjectRecord, ...] = ()
    skills: tuple[SkillRecord, ...] = ()
    last_objects: tuple[str, ...] = ()
    held: str | None = None
    commands: CommandTable = COMMANDS
    positions: Mapping[str, tuple[float, float]] = field(default_factory=dict)  # where each object is, (x, y) m
    _catalog: ObjectCatalog | None = field(default=None, compare=False, repr=False)

    @property
    def catalog(self) -> ObjectCatalog:
        """The same object resolver typed instructions use."""
        if self._catalog is None:
            object.__setattr__(self, "_catalog", ObjectCatalog(self.objects))
        assert self._catalog is not None
        return self._catalog

    @property
    def library(self) -> Mapping[str, SkillRecord]:
        return {s.name: s for s in self.skills}

    @property
    def custom_skills(self) -> tuple[SkillRecord, ...]:
        return tuple(s for s in self.skills if s.kind is SkillKind.CUSTOM)

    def object(self, name: str) -> ObjectRecord | None:
        return next((o for o in self.objects if o.name == name), None)

    def height_cm(self, name: str) -> float | None:
        """The object's height (its size along z), cm."""
        record = self.object(name)
        return None if record is None else round(record.size[2] * 100.0, 6)


def vocabulary_of(session: Any) -> Vocabulary:
    """The vocabulary of a ``Session`` now: its graph's objects and skills, its last task, what it holds."""
    store = session.store
    objects = tuple(store.objects())
    skills = tuple(store.library())
    recent = store.last_tasks(RECENT_TASKS, include_meta=False)
    last = next((t.objects for t in reversed(recent) if t.objects), ())
    return Vocabulary(
        objects=objects,
        skills=skills,
        last_objects=tuple(name for _, name in last),
        held=_held(session),
        commands=session.commands,
        positions={
            name: (r.translation[0], r.translation[1])
            for name, r in session.store.observations.latest().items()
            if name in {o.name for o in objects}
        },
    )


def _held(session: Any) -> str | None:
    robot = getattr(session, "robot", None)
    if robot is not None:
        held = robot.observe().held_object
        return str(held) if held else None
    latest = session.store.observations.latest().get(session.agent)
    return latest.held_object if latest is not None and latest.held_object else None


def object_names(objects: Iterable[ObjectRecord]) -> list[str]:
    return sorted(o.name for o in objects)
