"""The bodies of the meta and query commands: each is attached to its spec (``answer=``) in the table.

A meta command (save, forget, show) is answered here and recorded in the graph as a done task (the
paper's Table III); a query (skills, state) writes nothing. Each takes the local backend (the graph,
the robot, the library as validation reads it) and what was asked (``spec.Asked``).
"""

from __future__ import annotations

import dataclasses
import logging
from datetime import datetime
from typing import TYPE_CHECKING, Any

from instructo.api.results import Table, TaskResult
from instructo.api.spec import Asked, Instruction
from instructo.errors import ValidationError
from instructo.kg.records import SkillKind, SkillRecord, TaskStatus
from instructo.skills.custom import skill_from_tasks
from instructo.skills.facts import facts_of
from instructo.skills.models import SkillModel, learn_model, taught_facts

if TYPE_CHECKING:
    from instructo.api.local import LocalBackend

log = logging.getLogger("instructo")

HISTORY_COLUMNS = ["seq", "time", "session", "signature", "status", "undone", "duration", "reason"]
SESSION_SHOWN = 8  # characters of a session's id in the history table: enough to tell sessions apart


def save_last_n_tasks(backend: LocalBackend, asked: Asked) -> TaskResult:
    """Save the skill from the caller's own tasks (``everyone``: every session's)."""
    params = asked.instruction.params
    name, n, everyone = params["name"], params["n"], params.get("everyone", False)
    session = None if everyone else asked.caller
    tasks = backend.store.last_tasks(n, include_meta=False, session=session, include_undone=False)
    if len(tasks) < n:
        whose = "" if everyone else "this session's "
        raise ValidationError(
            f"{whose}history holds only {len(tasks)} robot tasks that were not undone; cannot save {n}"
            + ("" if everyone else " (everyone=True saves from every session's tasks)")
        )
    colors = {o.name: o.color for o in backend.catalog.objects.values()}
    skill = skill_from_tasks(name, tasks, backend.library, colors=colors)
    stored = backend.store.add_skill(skill)
    stored = _with_model(backend, stored)
    backend.learned(stored)
    roles = ", ".join(stored.roles)
    reason = f"saved {name} from tasks {', '.join(f'#{t.seq}' for t in tasks)}; roles {roles}"
    record = backend.result(backend.insert(asked.instruction, asked, TaskStatus.SUCCEEDED, reason))
    log.info("saved skill %s (%d tasks, roles %s)", name, len(stored.children), roles)
    return record


def _with_model(backend: LocalBackend, skill: SkillRecord) -> SkillRecord:
    """The saved skill with its model learned from the graph's observations around its teaching and kept
    on its node; as it was when the graph cannot say (an object never observed), which the log says."""
    try:
        before, after = taught_facts(backend.store, skill, backend.agent)
        model = learn_model(skill, before, after).as_dict()
        backend.store.record_model(skill.name, model)
    except ValidationError as exc:
        log.warning("saved %s without a model: %s", skill.name, exc)
        return skill
    return dataclasses.replace(skill, model=model)


def forget_skill(backend: LocalBackend, asked: Asked) -> TaskResult:
    """Take a saved skill out of the library; the tasks that used it keep it (see GraphStore.forget_skill)."""
    instruction = asked.instruction
    skill: SkillRecord = instruction.params["name"]
    backend.store.forget_skill(skill.name)
    backend.forgot(skill.name)
    reason = f"forgot {skill.name}; the tasks that ran it keep their history"
    plain = Instruction(instruction.skill, instruction.signature, {"name": skill.name})
    record = backend.insert(plain, asked, TaskStatus.SUCCEEDED, reason)
    log.info("forgot skill %s", skill.name)
    return backend.result(record)


def show_last_n_tasks(backend: LocalBackend, asked: Asked) -> Table:
    """The history as a table, every session's with a session column (``mine``: the caller's own);
    recorded unless ``asked.record`` is false (a retry of a recorded one)."""
    params = asked.instruction.params
    mine = params.get("mine", False)
    tasks = backend.store.last_tasks(params["n"], session=asked.caller if mine else None)
    rows = [
        {
            "seq": t.seq,
            "time": datetime.fromtimestamp(t.timestamp).strftime("%H:%M:%S"),
            "session": "you" if t.session == asked.caller else (t.session or "")[:SESSION_SHOWN] or None,
            "signature": t.signature,
            "status": t.status.value,
            "undone": f"by #{t.undone_by}" if t.undone else None,
            "duration": t.duration,
            "reason": t.reason,
            "timestamp": t.timestamp,
            "undone_by": t.undone_by,
            "session_id": t.session,
            "warnings": "; ".join(t.warnings),
        }
        for t in tasks
    ]
    if asked.record:
        backend.insert(asked.instruction, asked, TaskStatus.SUCCEEDED, f"showed {len(rows)} tasks")
    columns = [c for c in HISTORY_COLUMNS if c != "session"] if mine else list(HISTORY_COLUMNS)
    if any(t.warnings for t in tasks):
        columns.append("warnings")
    title = "your tasks" if mine else "every session's tasks (you: this session)"
    return Table(rows, columns, title=title)


def skills(backend: LocalBackend, asked: Asked) -> Table:
    """The skill library with signatures; a built-in command's signature and description are its spec's."""
    backend.refresh()
    rows = []
    for skill in backend.library.values():
        if skill.kind is SkillKind.BASE:  # the controller's, not the user's
            continue
        spec = backend.commands.get(skill.name) if skill.kind is not SkillKind.CUSTOM else None
        rows.append(
            {
                "name": skill.name,
                "kind": skill.kind.value,
                "signature": spec.shown_signature() if spec is not None else skill.signature,
                "description": spec.summary if spec is not None else skill.description,
                "roles": list(skill.roles),
                "success_rate": skill.evaluation.get("success_rate") if skill.evaluation else None,
                "evaluated_scenes": skill.evaluation.get("scenes") if skill.evaluation else None,
                "model": SkillModel.from_dict(skill.model).describe() if skill.model else None,
            }
        )
    return Table(rows, ["name", "kind", "signature", "description", "model", "success_rate"])


def facts(backend: LocalBackend, asked: Asked) -> Table:
    """The facts that hold now, from the graph's latest poses (``skills.facts``), sorted."""
    found = facts_of(backend.store.objects(), backend.store.observations.latest(), backend.agent)
    rows = [{"fact": str(f), "predicate": f.predicate, "args": list(f.args)} for f in sorted(found)]
    return Table(rows, ["fact"], title="facts (from the graph's latest poses)")


def state(backend: LocalBackend, asked: Asked) -> dict[str, Any]:
    """The robot and every object, as plain data in metres, world frame (from the robot when it is
    here, else from the graph's latest records)."""
    if backend.robot is not None:
        observation = backend.robot.observe()
        robot = {
            "tip_translation": list(observation.tip.translation),
            "tip_orientation": list(observation.tip.orientation),
            "vacuum": observation.suction,
            "held_object": observation.held_object,
            "joint_positions": list(observation.joint_positions),
            "time": observation.time,
        }
        poses = {s.name: (s.pose.translation, s.pose.orientation, s.held) for s in observation.objects}
    else:
        latest = backend.store.observations.latest()
        agent = latest.get(backend.agent)
        robot = {
            "tip_translation": list(agent.translation) if agent else None,
            "tip_orientation": list(agent.orientation) if agent else None,
            "vacuum": bool(agent.suction) if agent else None,
            "held_object": agent.held_object if agent else None,
            "joint_positions": list(agent.joint_positions) if agent else None,
            "time": agent.robot_time if agent else None,
        }
        poses = {n: (o.translation, o.orientation, bool(o.held)) for n, o in latest.items() if n != backend.agent}
    colors = {name: o.color for name, o in backend.catalog.objects.items()}
    return {
        "robot": robot,
        "objects": {
            name: {
                "color": colors.get(name, name),
                "centroid": list(translation),
                "orientation": list(orientation),
                "held": held,
            }
            for name, (translation, orientation, held) in poses.items()
        },
    }




RECORDING_COLUMNS = ["index", "time", "step", "kind", "name", "status", "message"]


def recording(backend: LocalBackend, asked: Asked) -> Table:
    """Task ``seq``'s recorded node status changes, oldest first, each a ``NodeEvent.to_dict()``
    (``time`` epoch s; the table shows it as seconds since the task's first event)."""
    task = backend.store.task_by_seq(asked.instruction.params["seq"])
    events = [e.to_dict() for e in backend.store.recordings.events(task.element_id)]
    title = f"task #{task.seq} {task.signature}, {task.status.value}: {len(events)} status changes"
    return Table(events, RECORDING_COLUMNS, title=title)
