"""Custom skills learned from the instruction history (save_last_n_tasks).

The last n robot tasks become one skill: each task's tree, bound to the
parameters it was called with, with the objects it acted on turned into roles
(named after those objects). The steps keep their object-relative targets, so
running the skill on other objects recomputes every target from perception.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from instructo.errors import ValidationError
from instructo.kg.records import SkillKind, SkillNode, SkillRecord, TaskRecord, TaskStatus
from instructo.skills.steps import bind_tree, flatten, validate_step

RUNNABLE_KINDS = (SkillKind.BASE, SkillKind.COMPOSITE, SkillKind.CUSTOM)


def skill_from_tasks(
    name: str,
    tasks: Sequence[TaskRecord],
    library: Mapping[str, SkillRecord],
    *,
    colors: Mapping[str, str] | None = None,
) -> SkillRecord:
    """A custom skill that repeats ``tasks`` (oldest first) on whatever objects fill its roles.

    ``colors`` (object name -> color) is stored so calls may map roles by color.
    """
    if not tasks:
        raise ValidationError("there are no tasks to save; run some instructions first")
    unfinished = [t for t in tasks if t.status is not TaskStatus.SUCCEEDED]
    if unfinished:
        listed = "; ".join(f"#{t.seq} {t.signature} is {t.status.value}" for t in unfinished)
        raise ValidationError(f"only succeeded tasks can become a skill, and {listed}; save fewer tasks or redo them")
    children: list[SkillNode] = []
    roles: list[str] = []
    for task in tasks:
        skill = library.get(task.skill)
        if skill is None or skill.kind not in RUNNABLE_KINDS:
            raise ValidationError(f"task #{task.seq} {task.signature} has no robot steps to save")
        # each object the task acted on becomes a role named after it
        renames = {role: obj for role, obj in task.objects}
        for obj in renames.values():
            if obj not in roles:
                roles.append(obj)
        if skill.kind is SkillKind.BASE:
            body: tuple[SkillNode, ...] = (SkillNode("step", skill.name, skill.name, dict(task.params)),)
        else:
            body = bind_tree(skill.children, {**skill.params, **task.params}, renames)
        children.append(SkillNode("sequence", task.signature, data={"task": task.seq}, children=body))
    record = SkillRecord(
        name=name,
        kind=SkillKind.CUSTOM,
        signature=f"do_skill_from_library({name!r}, {{{', '.join(f'{r!r}: ...' for r in roles)}}})",
        description="Learned from: " + "; ".join(t.signature for t in tasks),
        params={"role_colors": {r: (colors or {}).get(r, r) for r in roles}},
        roles=tuple(roles),
        children=tuple(children),
        learned_from=tuple(t.element_id for t in tasks),
    )
    for step in flatten(record.children):
        validate_step(step)
    return record
