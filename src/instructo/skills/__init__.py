"""Skills: base-skill steps and their data, the built-in library, custom skills from history.

The behaviour trees of the base skills are in ``instructo.skills.base`` (they load Drake's maths,
so this package's top level does not import them).
"""

from instructo.skills.custom import skill_from_tasks
from instructo.skills.library import Described, built_in, ensure_library
from instructo.skills.steps import BASE_SKILLS, Step, flatten, validate_step

__all__ = [
    "BASE_SKILLS",
    "Described",
    "Step",
    "built_in",
    "ensure_library",
    "flatten",
    "skill_from_tasks",
    "validate_step",
]
