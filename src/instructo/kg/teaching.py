"""When a saved skill was taught, and where its entities were then, read from the graph.

A skill saved with ``save_last_n_tasks`` names the tasks it was ``learned_from``. Its teaching is the
window from the first of those tasks' start to the next task's start after the last one (nothing the
skill did moves after it), or now:

    Tasked #first ──started──► ... Tasked #last ──► next Tasked started (or now)
         before_at ◄──────── teaching window ────────► after_at

``observed_at`` is an entity's newest Observed event at a time; the evaluation (its taught relation)
and the learned models (``skills.models``) both read the world through these two.
"""

from __future__ import annotations

import time

from instructo.errors import ValidationError
from instructo.kg.records import ObservationRecord, SkillRecord
from instructo.kg.store import GraphStore

__all__ = ["observed_at", "teaching_window"]


def teaching_window(store: GraphStore, skill: SkillRecord) -> tuple[float, float]:
    """(before_at, after_at), epoch s: just before the skill's first task and after its last one."""
    if not skill.learned_from:
        raise ValidationError(f"{skill.name} was not saved from tasks (no learned_from)")
    tasks = store.tasks_by_id(skill.learned_from)
    if not tasks:
        raise ValidationError(f"the tasks {skill.name} was saved from are not in the graph at {store.location}")
    first, last = min(tasks, key=lambda t: t.seq), max(tasks, key=lambda t: t.seq)
    before_at = first.started if first.started is not None else first.timestamp
    later = store.poll_tasks(last.element_id, limit=1)
    if later and later[0].started is not None:
        return before_at, later[0].started
    return before_at, max(last.finished or 0.0, time.time())


def observed_at(store: GraphStore, entity: str, at: float, when: str) -> ObservationRecord:
    """The entity's newest observation at ``at`` (epoch s); ``when`` is "before" or "after" the teaching.

    Before it, an entity observed only later (nothing was written before the robot first moved) is
    given its first observation, which a resting object had all along."""
    record = store.observations.at(entity, at)
    if record is None and when == "before":
        first = store.observations.history(entity, limit=1)
        record = first[0] if first else None
    if record is None:
        raise ValidationError(f"the graph has no observation of {entity!r} {when} the skill's teaching")
    return record
