"""The paper's experiment: move the row of tall bricks 10 cm to the right (-y) of the short ones.

One tall brick is moved with object-centric instructions; those instructions become the skill
``AlignBrick``, which is then applied to the other two tall bricks with the objects substituted.
"""

from __future__ import annotations

from collections.abc import Callable

from instructo.api.session import Session
from instructo.demo.experiment import DemoRun, Experiment, run_experiment

SKILL = "AlignBrick"
ALIGN_BRICK = Experiment(
    name="default",
    title="AlignBrick: the paper's experiment on the Drake twin",
    skill=SKILL,
    script=(
        "pickup_brick('yellow', offset=3)",
        "move_by_object('red', translation=[0, -10, 8])",
        "drop_brick(offset=3)",
        f"save_last_n_tasks('{SKILL}', 3)",
        f"do_skill_from_library('{SKILL}', {{'yellow': 'orange', 'red': 'green'}})",
        f"do_skill_from_library('{SKILL}', {{'yellow': 'purple', 'red': 'blue'}})",
    ),
    goal_caption="Tall bricks against their goals (10 cm to the right of their short partners)",
    tolerance=0.01,
)
#: The instructions as typed, in order (offsets and translations in cm).
ALIGN_BRICK_SCRIPT = ALIGN_BRICK.script


def run_align_brick(session: Session, progress: Callable[[str], None] = print) -> DemoRun:
    """Run the paper's experiment on the session's robot (the default scene's targets)."""
    return run_experiment(session, ALIGN_BRICK, progress)
