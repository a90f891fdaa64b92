"""The built-in skill library, written into the graph at the first session on it.

Base skills are the leaves (Table IV); the paper's four pick-and-place skills
are trees of base-skill steps whose data refer to the call's parameters
(``{"param": "offset"}``) and to the roles objects play. Meta and control
entries make every instruction a Tasked event linked to a Skill, as in the
paper's Table III (``Show_last_n_tasks()``). What a command's record says of it
(kind, signature, description) comes from the command table (``built_in``).
Skills the user saves join the same library as custom skills; the controller
reads them all from the graph.

Parameters of the skills' own nodes (style, velocities, timeouts) are the
defaults a call can override.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from instructo.errors import ValidationError
from instructo.kg.records import SkillKind, SkillNode, SkillRecord
from instructo.kg.store import GraphStore
from instructo.skills.steps import CARTESIAN, CONDITIONS, GRIPPER, PERCEPTION


def _step(name: str, base_skill: str, **data: object) -> SkillNode:
    return SkillNode("step", name, base_skill, data)


def _check(check: str, role: str | None = None) -> SkillNode:
    """A condition node; with ``role``, about the object playing it (Holding? the target)."""
    return SkillNode("condition", CONDITIONS[check], data={"check": check} | ({"object": role} if role else {}))


@dataclass(frozen=True)
class SkillTree:
    """A built-in composite skill's tree: its node parameters (defaults a call can override), the
    roles its objects play, and its children; the command table gives its signature and description."""

    name: str
    params: Mapping[str, object] = field(default_factory=dict)
    roles: tuple[str, ...] = ()
    children: tuple[SkillNode, ...] = ()


_OFFSET_UP = [0.0, 0.0, {"param": "offset"}]
_OFFSET_DOWN = [0.0, 0.0, {"param": "offset", "scale": -1.0}]

BASE_SKILLS = (
    SkillRecord(CARTESIAN, SkillKind.BASE, "Cartesian(target, speed)", "Move the end effector in Cartesian space"),
    SkillRecord(GRIPPER, SkillKind.BASE, "Gripper(suction)", "Open or close the vacuum gripper"),
    SkillRecord(PERCEPTION, SkillKind.BASE, "Perception(object)", "Locate the affordances of an object"),
)

COMPOSITE_SKILLS = (
    SkillTree(
        "pickup_brick",
        params={"style": "normal", "velocity": 0.10, "approach_velocity": 0.03, "grasp_timeout": 2.0},
        roles=("target",),
        children=(
            _check("not_holding"),  # a second pickup while holding fails, naming what is held; nothing moves
            _step("Locate", PERCEPTION, object="target"),
            _step(
                "Approach",
                CARTESIAN,
                target={
                    "frame": "object",
                    "object": "target",
                    "offset": _OFFSET_UP,
                    "style": {"param": "style"},
                },
            ),
            _step("Suction on", GRIPPER, suction=True),
            _step(
                "Descend",
                CARTESIAN,
                target={
                    "frame": "object",
                    "object": "target",
                    "offset": [0.0, 0.0, 0.0],
                    "style": {"param": "style"},
                },
                speed={"param": "approach_velocity"},
                stop_on_grasp=True,
            ),
            _step("Grasp", GRIPPER, suction=True, wait_for_grasp=True, timeout={"param": "grasp_timeout"}),
            SkillNode(
                "sequence",
                "Pick up",
                children=(
                    _check("holding", "target"),
                    _step("Move up", CARTESIAN, target={"frame": "tip", "translation": _OFFSET_UP}),
                    _check("holding", "target"),
                ),
            ),
        ),
    ),
    SkillTree(
        "drop_brick",
        params={"velocity": 0.06, "release_timeout": 2.0},
        children=(
            _check("holding"),
            _step(
                "Lower",
                CARTESIAN,
                target={"frame": "tip", "translation": _OFFSET_DOWN, "rotation": {"param": "orientation"}},
            ),
            _step("Release", GRIPPER, suction=False, timeout={"param": "release_timeout"}),
            _step("Rise", CARTESIAN, target={"frame": "tip", "translation": _OFFSET_UP}),
        ),
    ),
    SkillTree(
        "move_hand",
        params={"velocity": 0.10, "travel": "clear"},
        children=(
            _step(
                "Move hand",
                CARTESIAN,
                target={
                    "frame": "tip",
                    "translation": {"param": "translation"},
                    "rotation": {"param": "orientation"},
                },
                travel={"param": "travel"},
            ),
        ),
    ),
    SkillTree(
        "move_by_object",
        params={"velocity": 0.10, "clearance": 0.03, "travel": "clear"},
        roles=("reference",),
        children=(
            _step("Locate", PERCEPTION, object="reference"),
            _step(
                "Clear",
                CARTESIAN,
                target={
                    "frame": "clear",
                    "object": "reference",
                    "offset": {"param": "translation"},
                    "clearance": {"param": "clearance"},
                    "travel": {"param": "travel"},  # travel='direct' is the paper's straight line: no rise
                },
            ),
            _step(
                "Move by object",
                CARTESIAN,
                target={
                    "frame": "object",
                    "object": "reference",
                    "offset": {"param": "translation"},
                    "style": "keep",
                },
                travel={"param": "travel"},
            ),
        ),
    ),
)

# The base skills as instructions of their own (the paper's explicit grasp and release): one step each.
BASE_INSTRUCTIONS = (
    SkillTree(
        "grasp",
        params={"grasp_timeout": 2.0},
        children=(_step("Grasp", GRIPPER, suction=True, wait_for_grasp=True, timeout={"param": "grasp_timeout"}),),
    ),
    SkillTree(
        "release",
        params={"release_timeout": 2.0},
        children=(_step("Release", GRIPPER, suction=False, timeout={"param": "release_timeout"}),),
    ),
    SkillTree(
        "locate",
        roles=("target",),
        children=(_step("Locate", PERCEPTION, object="target", report=True),),
    ),
)

TREES = {tree.name: tree for tree in (*COMPOSITE_SKILLS, *BASE_INSTRUCTIONS)}


class Control(enum.Enum):
    """What a control skill makes the controller do; its library record says which (``params["control"]``)."""

    STOP = "stop"  # interrupt the running task, cancel the queued ones, hold still
    UNDO = "undo"  # restore the world to before the last task
    PAUSE = "pause"  # hold the running task where it is (the robot still, its goal kept)
    RESUME = "resume"  # go on with the paused task
    STEP = "step"  # run the paused (or running) task to its next step, then pause it
    BREAK = "break"  # pause every task of a skill before one of its steps
    CLEAR_BREAKS = "clear_breaks"  # forget every breakpoint

    @property
    def immediate(self) -> bool:
        """Whether it acts at once, past the queue (stop, pause, ...), rather than waiting its turn (undo)."""
        return self is not Control.UNDO


def control_of(skill: SkillRecord | None) -> Control | None:
    """The control a skill stands for (None: not a control skill)."""
    value = skill.params.get("control") if skill is not None and skill.kind is SkillKind.CONTROL else None
    return Control(value) if value is not None else None


@dataclass(frozen=True)
class Described:
    """What the command table says of a built-in command's skill: its kind in the library, and the
    signature and description ``skills()`` shows (the table lies above this layer and passes them)."""

    name: str
    kind: SkillKind
    signature: str
    description: str
    control: Control | None = None


def built_in(commands: Sequence[Described]) -> tuple[SkillRecord, ...]:
    """The base skills, then a record for each command: a composite one with its tree from ``TREES``
    (one without a tree here brings its own skill), a meta or control one as a leaf."""
    records = list(BASE_SKILLS)
    for command in commands:
        tree = TREES.get(command.name)
        if command.kind is SkillKind.COMPOSITE and tree is None:
            continue
        records.append(
            SkillRecord(
                command.name,
                command.kind,
                command.signature,
                command.description,
                params=dict(tree.params) if tree else ({"control": command.control.value} if command.control else {}),
                roles=tree.roles if tree else (),
                children=tree.children if tree else (),
            )
        )
    return tuple(records)


def ensure_library(store: GraphStore, built_in_skills: Sequence[SkillRecord]) -> list[SkillRecord]:
    """Add the built-in skills the graph lacks, and reword those whose signature, description or
    parameters it holds otherwise (a graph an older instructo made); return the whole library."""
    known = {s.name: s for s in store.library()}
    for skill in built_in_skills:
        stored = known.get(skill.name)
        if stored is None:
            try:
                store.add_skill(skill)
            except ValidationError:
                if store.skill(skill.name) is None:  # not a race with another session: a real error
                    raise
        elif stored.kind is not SkillKind.CUSTOM and (stored.signature, stored.description, dict(stored.params)) != (
            skill.signature,
            skill.description,
            dict(skill.params),
        ):
            store.reword_built_in_skill(skill)
    return store.library()
