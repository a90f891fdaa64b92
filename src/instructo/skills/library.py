"""The built-in skill library, written into the graph at the first session on it.

Base skills are the leaves (Table IV); the paper's four pick-and-place skills
are trees of base-skill steps whose data refer to the call's parameters
(``{"param": "offset"}``) and to the roles objects play. Meta and control
entries make every instruction a Tasked event linked to a Skill, as in the
paper's Table III (``Show_last_n_tasks()``). Skills the user saves join the
same library as custom skills; the controller reads them all from the graph.

Parameters of the skills' own nodes (style, velocities, timeouts) are the
defaults a call can override.
"""

from __future__ import annotations

from instructo.errors import ValidationError
from instructo.kg.records import SkillKind, SkillNode, SkillRecord
from instructo.kg.store import GraphStore
from instructo.skills.steps import CARTESIAN, CONDITIONS, GRIPPER, PERCEPTION


def _step(name: str, base_skill: str, **data: object) -> SkillNode:
    return SkillNode("step", name, base_skill, data)


def _check(check: str, role: str | None = None) -> SkillNode:
    """A condition node; with ``role``, about the object playing it (Holding? the target)."""
    return SkillNode("condition", CONDITIONS[check], data={"check": check} | ({"object": role} if role else {}))


_OFFSET_UP = [0.0, 0.0, {"param": "offset"}]
_OFFSET_DOWN = [0.0, 0.0, {"param": "offset", "scale": -1.0}]

BASE_SKILLS = (
    SkillRecord(CARTESIAN, SkillKind.BASE, "Cartesian(target, speed)", "Move the end effector in Cartesian space"),
    SkillRecord(GRIPPER, SkillKind.BASE, "Gripper(suction)", "Open or close the vacuum gripper"),
    SkillRecord(PERCEPTION, SkillKind.BASE, "Perception(object)", "Locate the affordances of an object"),
)

COMPOSITE_SKILLS = (
    SkillRecord(
        "pickup_brick",
        SkillKind.COMPOSITE,
        "pickup_brick(obj, offset=3)",
        "Locate the brick, bring the suction tip offset cm above its key point, descend with suction "
        "on until it is grasped, rise offset cm; succeeds only if holding.",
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
    SkillRecord(
        "drop_brick",
        SkillKind.COMPOSITE,
        "drop_brick(orientation=[0, 0, 0], offset=3)",
        "Rotate the held brick (degrees, about world axes through the tip), lower it offset cm, "
        "release it, rise offset cm.",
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
    SkillRecord(
        "move_hand",
        SkillKind.COMPOSITE,
        "move_hand(orientation=[0, 0, 0], translation=[0, 0, 0], travel='clear')",
        "Move the tip by translation (cm, world axes) and rotate it by orientation (degrees, "
        "roll-pitch-yaw about world axes through the tip).",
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
    SkillRecord(
        "move_by_object",
        SkillKind.COMPOSITE,
        "move_by_object(obj, translation=[0, 0, 0], travel='clear')",
        "Put the tip at the object's key point plus translation (cm, world axes), keeping the tip's "
        "orientation: a move relative to a reference object. A tip lower than clearance (m) above that "
        "point first rises straight up to it, so the move does not sweep across the bricks' tops.",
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
    SkillRecord(
        "grasp",
        SkillKind.COMPOSITE,
        "grasp()",
        "The Gripper base skill, suction on: succeeds once the vacuum holds an object (the tip within "
        "2 mm of it for 0.1 s), fails naming the nearest object and its distance after grasp_timeout s.",
        params={"grasp_timeout": 2.0},
        children=(_step("Grasp", GRIPPER, suction=True, wait_for_grasp=True, timeout={"param": "grasp_timeout"}),),
    ),
    SkillRecord(
        "release",
        SkillKind.COMPOSITE,
        "release()",
        "The Gripper base skill, suction off: succeeds once the held object is released.",
        params={"release_timeout": 2.0},
        children=(_step("Release", GRIPPER, suction=False, timeout={"param": "release_timeout"}),),
    ),
    SkillRecord(
        "locate",
        SkillKind.COMPOSITE,
        "locate(obj)",
        "The Perception base skill: the object's pose, key point and affordances (the task's value), "
        "written to the graph as an observation.",
        roles=("target",),
        children=(_step("Locate", PERCEPTION, object="target", report=True),),
    ),
)

META_SKILLS = (
    SkillRecord("show_last_n_tasks", SkillKind.META, "show_last_n_tasks(n=10)", "List the last n tasks"),
    SkillRecord("save_last_n_tasks", SkillKind.META, "save_last_n_tasks(name, n)", "Save the last n tasks as a skill"),
    SkillRecord(
        "forget_skill", SkillKind.META, "forget_skill(name)", "Remove a saved skill from the library"
    ),
    SkillRecord("stop", SkillKind.CONTROL, "stop()", "Interrupt the running task and hold still"),
    SkillRecord("undo", SkillKind.CONTROL, "undo()", "Restore the scene to before the last task"),
)

BUILT_IN = (*BASE_SKILLS, *COMPOSITE_SKILLS, *BASE_INSTRUCTIONS, *META_SKILLS)


def ensure_library(store: GraphStore) -> list[SkillRecord]:
    """Add the built-in skills the graph lacks; return the whole library (user skills too)."""
    known = {s.name for s in store.library()}
    for skill in BUILT_IN:
        if skill.name not in known:
            try:
                store.add_skill(skill)
            except ValidationError:
                if store.skill(skill.name) is None:  # not a race with another session: a real error
                    raise
    return store.library()
