"""The command table: every instruction of the API, declared once (``CommandSpec``s).

This is where instruction units (cm, degrees) meet the rest of instructo: offsets and
translations in cm, angles in degrees, all world-frame (x forward, y left, z up; "right" is
-y), converted to SI by the parameter kinds of ``api.spec``. Nothing here touches the graph:
a refused call has written nothing.

Adding a command is one ``CommandSpec(...)`` in this table plus its skill (or its ``answer``),
then ``python -m instructo.api.methods`` to write its typed Session method: the bare function,
the text parser, the natural-language check, the language model's prompt, the service's route
and OpenAPI schema, the library's record, ``skills()`` and the docs' tables all follow from the
spec. ``COMMANDS.extended(spec)`` makes a table with one more, for a session of its own.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from instructo.api import answers, goals
from instructo.api.catalog import ObjectCatalog
from instructo.api.spec import (
    MAX_HISTORY,
    Choice,
    CommandKind,
    CommandSpec,
    CommandTable,
    Count,
    Flag,
    Instruction,
    NewSkillName,
    Number,
    ObjectRef,
    Param,
    RemovableSkillName,
    RoleMapping,
    SavedSkillName,
    Shown,
    SteppedSkillName,
    Text,
    Trait,
    Unit,
    Vector3,
    World,
)
from instructo.errors import ValidationError
from instructo.kg.records import SkillKind, SkillRecord, reference_parts
from instructo.skills.library import Control, Described, built_in
from instructo.skills.steps import step_names

MAX_OFFSET_CM = 30.0
MAX_TRANSLATION_CM = 100.0
MAX_ANGLE_DEG = 180.0

__all__ = [
    "COMMANDS",
    "MAX_ANGLE_DEG",
    "MAX_HISTORY",
    "MAX_OFFSET_CM",
    "MAX_TRANSLATION_CM",
    "CommandTable",
    "Instruction",
    "ObjectCatalog",
    "command",
]

OFFSET = Number(0.0, MAX_OFFSET_CM, Unit.CM)
ANGLES = Vector3(MAX_ANGLE_DEG, Unit.DEGREES)
TRANSLATION = Vector3(MAX_TRANSLATION_CM, Unit.CM)
ZERO = (0, 0, 0)
EVERYONE = Flag()
TRAVEL = Param(
    "travel",
    Choice(("clear", "direct")),
    "clear",
    Shown.UNLESS_DEFAULT,
    "'clear': rise over obstacles on the way when the straight path would hit one; 'direct': straight, "
    "refused if it would hit something",
)


def _run_saved_skill(spec: CommandSpec, world: World, values: Mapping[str, Any], raw: Mapping[str, Any]) -> Instruction:
    """do_skill_from_library: the saved skill's roles filled by the mapped objects (by name or color)
    and places (a role saved from a place, "tray.slot1", takes a place)."""
    skill: SkillRecord = values["name"]
    mapping: dict[Any, Any] = values["mapping"]
    colors = skill.params.get("role_colors", {})
    fill = {role: role for role in skill.roles}
    for old, new in mapping.items():
        role = _role_for(skill, colors, old)
        fill[role] = _filler(world, skill, role, new, f"{old!r}")
    for role, obj in fill.items():
        if obj == role:
            _filler(world, skill, role, obj, f"role {role!r}")
    taken: dict[str, str] = {}
    for role, obj in fill.items():
        if obj in taken:
            raise ValidationError(
                f"{obj} cannot play both {taken[obj]!r} and {role!r} in {skill.name}; map them to different objects"
            )
        taken[obj] = role
    plain = {str(k): str(v) for k, v in mapping.items()}
    signature = spec.signature({"name": raw["name"], "mapping": plain})
    return Instruction(skill.name, signature, {"mapping": plain}, tuple(fill.items()))


def _break_before(spec: CommandSpec, world: World, values: Mapping[str, Any], raw: Mapping[str, Any]) -> Instruction:
    """break_before: the skill by name and one of its steps (1-based, as ``instructo tree`` numbers them)."""
    skill: SkillRecord = values["skill"]
    step: int = values["step"]
    names = step_names(skill.children)
    if step > len(names):
        listed = ", ".join(f"{i} {n!r}" for i, n in enumerate(names, 1))
        raise ValidationError(f"{skill.name} has {len(names)} steps ({listed}); step must be from 1 to {len(names)}")
    signature = spec.signature({"skill": skill.name, "step": step})
    return Instruction(spec.name, signature, {"skill": skill.name, "step": step, "step_name": names[step - 1]})


def _filler(world: World, skill: SkillRecord, role: str, new: Any, what: str) -> str:
    """What plays ``role``: a place if the role was saved from one, else an object."""
    if reference_parts(role)[1] is None:
        return world.catalog.resolve(new, f"object for {what}").name
    found = world.catalog.reference(new, f"place for {what}")
    if found.place is None:
        places = world.catalog.places()
        shown = ", ".join(places[:4]) + (", ..." if len(places) > 4 else "") if places else "none"
        raise ValidationError(
            f"{role!r} is a place in {skill.name}: map it to a place, not {found.name!r}; places: {shown}"
        )
    return found.name


def _role_for(skill: SkillRecord, colors: Mapping[str, str], old: Any) -> str:
    if isinstance(old, str):
        key = old.strip().lower()
        for role in skill.roles:
            if role.lower() == key:
                return role
        by_color = [role for role in skill.roles if str(colors.get(role, "")).lower() == key]
        if len(by_color) == 1:
            return by_color[0]
    described = ", ".join(
        role if colors.get(role, role) == role else f"{role} ({colors[role]})" for role in skill.roles
    )
    raise ValidationError(f"{skill.name} has no role {old!r}; its roles are {described}")


# --- the table -----------------------------------------------------------------------------------

PAPER_COMMANDS = (
    CommandSpec(
        "pickup_brick",
        "Pick up a brick (by color or name): approach ``offset`` cm above its key point, descend with\n"
        "suction on until grasped, rise ``offset`` cm. Succeeds only if holding.",
        (
            Param("obj", ObjectRef("target"), shown=Shown.POSITIONAL, doc="the brick's name or color"),
            Param("offset", OFFSET, 3, doc="cm above the brick's key point to approach from and rise to"),
        ),
    ),
    CommandSpec(
        "drop_brick",
        "Rotate the held brick by ``orientation`` (degrees, roll-pitch-yaw about world axes through\n"
        "the tip), lower it ``offset`` cm, release it, rise ``offset`` cm.",
        (
            Param("orientation", ANGLES, ZERO, Shown.UNLESS_ZERO, "degrees, roll-pitch-yaw"),
            Param("offset", OFFSET, 3, doc="cm to lower the brick before releasing it"),
        ),
    ),
    CommandSpec(
        "move_hand",
        "Move the tip by ``translation`` (cm, world axes: x forward, y left, z up) and rotate it by\n"
        "``orientation`` (degrees, roll-pitch-yaw about world axes through the tip).",
        (
            Param("orientation", ANGLES, ZERO, Shown.UNLESS_ZERO, "degrees, roll-pitch-yaw"),
            Param("translation", TRANSLATION, ZERO, Shown.UNLESS_ZERO, "cm, world x forward, y left, z up"),
            TRAVEL,
        ),
    ),
    CommandSpec(
        "move_by_object",
        "Put the tip at the object's key point plus ``translation`` (cm, world axes), keeping the\n"
        "tip's orientation.\n\n"
        "``obj`` may be a place (an object's name, a dot, the place's name):\n"
        "``move_by_object('tray.slot2', translation=[0, 0, 5])`` goes 5 cm over the tray's point slot2.",
        (
            Param(
                "obj",
                ObjectRef("reference", places=True),
                shown=Shown.POSITIONAL,
                doc="the reference object's name or color, or a place ('tray.slot1')",
            ),
            Param("translation", TRANSLATION, ZERO, doc="cm from its key point or place"),
            TRAVEL,
        ),
    ),
    CommandSpec(
        "grasp",
        "The Gripper base skill, suction on: succeeds once the vacuum holds an object (the tip within\n"
        "2 mm of its surface for 0.1 s); fails, naming the nearest object and its distance, when nothing\n"
        "locks within the skill's timeout (2 s).",
    ),
    CommandSpec("release", "The Gripper base skill, suction off: succeeds once the held object is released."),
    CommandSpec(
        "locate",
        "The Perception base skill: the result's ``value`` is the object's pose as ``state()`` gives it\n"
        "(metres: ``centroid``, ``orientation`` x y z w, ``held``) plus its ``key_point``,\n"
        "``affordances`` and ``source`` (camera, simulator or grasp); the sighting is written to the\n"
        "graph as an observation.",
        (Param("obj", ObjectRef("target"), shown=Shown.POSITIONAL, doc="the object's name or color"),),
    ),
    CommandSpec(
        "save_last_n_tasks",
        "Save this session's last ``n`` robot tasks (undone ones skipped) as the object-centric skill\n"
        "``name``; ``everyone=True`` takes them from every session on the robot.",
        (
            Param("name", NewSkillName(), shown=Shown.POSITIONAL, doc="the new skill's name"),
            Param("n", Count(), shown=Shown.POSITIONAL, doc="how many of the last robot tasks it is made of"),
            Param("everyone", EVERYONE, False, Shown.UNLESS_DEFAULT, "from every session's tasks, not only this one's"),
        ),
        kind=CommandKind.META,
        traits=frozenset({Trait.DEFINES_SKILL, Trait.CHANGES_LIBRARY}),
        answer=answers.save_last_n_tasks,
        skill_kind=SkillKind.META,
    ),
    CommandSpec(
        "do_skill_from_library",
        "Run a saved skill with its objects substituted: ``{'yellow': 'orange', 'red': 'green'}``.\n\n"
        "Places too, a place for a place: ``{'puck_red': 'puck_blue', 'tray.slot1': 'tray.slot4'}``.",
        (
            Param("name", SavedSkillName(), shown=Shown.POSITIONAL, doc="a saved skill"),
            Param("mapping", RoleMapping(), None, Shown.POSITIONAL, "objects and places to substitute, {old: new}"),
        ),
        build=_run_saved_skill,
        traits=frozenset({Trait.RUNS_SKILL}),
        skill_kind=None,  # its tasks are the saved skill's
    ),
    CommandSpec(
        "forget_skill",
        "Remove a saved skill from the library (built-in skills cannot be removed); the tasks that\n"
        "used it keep their history.",
        (Param("name", RemovableSkillName(), shown=Shown.POSITIONAL, doc="a saved skill"),),
        kind=CommandKind.META,
        traits=frozenset({Trait.CHANGES_LIBRARY}),
        answer=answers.forget_skill,
        skill_kind=SkillKind.META,
    ),
    CommandSpec(
        "show_last_n_tasks",
        "Show the robot's last ``n`` tasks, every session's with a session column (``mine=True``: this\n"
        "session's own), and return them as dicts, oldest first; an undone task says by which undo.",
        (
            Param("n", Count(), 10, Shown.POSITIONAL, "how many tasks"),
            Param("mine", Flag(), False, Shown.UNLESS_DEFAULT, "only this session's tasks, not every session's"),
        ),
        kind=CommandKind.META,
        returns="table",
        traits=frozenset({Trait.PRINTS}),
        answer=answers.show_last_n_tasks,
        skill_kind=SkillKind.META,
    ),
)
GOAL_COMMANDS = (
    CommandSpec(
        "achieve",
        "Make the world look like ``goal`` (``'red on blue, green on yellow'``, or a tower\n"
        "``'red on blue on yellow'``): plan the fewest steps over the built-in and saved skills from the\n"
        "facts the graph has now, print the plan and run it task by task, planning again (at most 3\n"
        "times) when a task fails or the world is not what the plan expected.",
        (Param("goal", Text(), shown=Shown.POSITIONAL, doc="facts to make true: 'x on y', comma-separated"),),
        kind=CommandKind.META,
        answer=goals.achieve,
        skill_kind=SkillKind.META,
    ),
)
CONTROL_COMMANDS = (
    CommandSpec(
        "stop",
        "Interrupt the running task (and cancel queued ones); the robot holds still.",
        strict=False,
        traits=frozenset({Trait.STOPS}),
        skill_kind=SkillKind.CONTROL,
        control=Control.STOP,
    ),
    CommandSpec(
        "undo",
        "Restore the robot and scene to before the last task.",
        skill_kind=SkillKind.CONTROL,
        control=Control.UNDO,
    ),
)
STEPPING_COMMANDS = (
    CommandSpec(
        "pause",
        "Hold the running task where it is, within one control tick: the arm stops, the task is\n"
        "``paused`` and keeps its target, so ``resume()`` finishes it there. Returns once the robot holds\n"
        "still; a call waiting for the task returns then too.",
        strict=False,
        traits=frozenset({Trait.STEPPING}),
        skill_kind=SkillKind.CONTROL,
        control=Control.PAUSE,
    ),
    CommandSpec(
        "resume",
        "Go on with the paused task (a move goes on to the same target, from where the arm stopped).\n"
        "Returns when the task ends or pauses again (a breakpoint).",
        strict=False,
        traits=frozenset({Trait.STEPPING}),
        skill_kind=SkillKind.CONTROL,
        control=Control.RESUME,
    ),
    CommandSpec(
        "step",
        "Run the paused task's next base-skill step (or finish the one it was paused in), then pause\n"
        "it again before the step after; returns then (or when the task ends).",
        strict=False,
        traits=frozenset({Trait.STEPPING}),
        skill_kind=SkillKind.CONTROL,
        control=Control.STEP,
    ),
    CommandSpec(
        "break_before",
        "Pause every task of ``skill`` before its step ``step`` (1-based, as ``instructo tree SKILL``\n"
        "numbers the steps), whenever it comes, until ``clear_breaks()``.",
        (
            Param("skill", SteppedSkillName(), shown=Shown.POSITIONAL, doc="a built-in or saved skill"),
            Param("step", Count(1000), shown=Shown.POSITIONAL, doc="the step to pause before, 1 for the first"),
        ),
        strict=False,
        build=_break_before,
        skill_kind=SkillKind.CONTROL,
        control=Control.BREAK,
    ),
    CommandSpec(
        "clear_breaks",
        "Forget every breakpoint (a paused task stays paused).",
        strict=False,
        skill_kind=SkillKind.CONTROL,
        control=Control.CLEAR_BREAKS,
    ),
)
LOOKING_COMMANDS = (
    CommandSpec(
        "skills",
        "The skill library with signatures.",
        kind=CommandKind.QUERY,
        returns="table",
        answer=answers.skills,
        skill_kind=None,
    ),
    CommandSpec(
        "facts",
        "The facts that hold now, from the graph's latest poses: on(x, y), on_table(x), clear(x),\n"
        "holding(x) or hand_empty, at(x, place).",
        kind=CommandKind.QUERY,
        returns="table",
        answer=answers.facts,
        skill_kind=None,
    ),
    CommandSpec(
        "state",
        "The robot and every object, as plain data in metres, world frame.",
        kind=CommandKind.QUERY,
        returns="state",
        answer=answers.state,
        skill_kind=None,
    ),
    CommandSpec(
        "recording",
        "Task ``seq``'s recording: every status change of the controller's tree nodes while it ran, in\n"
        "order (time, node path, kind, status, step, what the node set its goal from), as plain dicts.",
        (Param("seq", Count(2**31 - 1), shown=Shown.POSITIONAL, doc="the task's number (its result's seq)"),),
        kind=CommandKind.QUERY,
        returns="table",
        answer=answers.recording,
        skill_kind=None,
    ),
)


COMMANDS = CommandTable(PAPER_COMMANDS + GOAL_COMMANDS + CONTROL_COMMANDS + STEPPING_COMMANDS + LOOKING_COMMANDS)


def command(name: Any) -> CommandSpec:
    """The spec of command ``name`` in the default table; refuses an unknown one, naming those allowed."""
    return COMMANDS.command(name)


def library_skills(table: CommandTable) -> tuple[SkillRecord, ...]:
    """The built-in skill library for ``table``: each command's record says what its spec says."""
    return built_in(
        [
            Described(s.name, s.skill_kind, s.shown_signature(), s.summary, s.control)
            for s in table.values()
            if s.skill_kind is not None
        ]
    )


#: The default table's built-in skills (what a new graph's library starts with).
BUILT_IN_SKILLS = library_skills(COMMANDS)
