"""The tray cell's experiment: pucks into the tray's slots, taught once as ``PlacePuck``.

The red puck is picked, carried over ``tray.slot1`` and dropped there; those three instructions
become the skill ``PlacePuck`` (its roles: the puck and the place), which is then applied to the
other pucks and slots with both substituted. ``scenes/tray.yaml``'s targets name each puck's slot.
"""

from __future__ import annotations

from collections.abc import Callable

from instructo.api.session import Session
from instructo.demo.experiment import DemoRun, Experiment, run_experiment

SKILL = "PlacePuck"
# The held puck's bottom just above the slot before the drop lowers it 3 cm: its height 3 cm, the
# drop's offset 3 cm, and 5 mm to spare.
OVER_SLOT_CM = 6.5
PLACE_PUCK = Experiment(
    name="tray",
    title="PlacePuck: pucks into the tray's slots on the Drake twin",
    skill=SKILL,
    script=(
        "pickup_brick('puck_red', offset=3)",
        f"move_by_object('tray.slot1', translation=[0, 0, {OVER_SLOT_CM}])",
        "drop_brick(offset=3)",
        f"save_last_n_tasks('{SKILL}', 3)",
        f"do_skill_from_library('{SKILL}', {{'puck_red': 'puck_blue', 'tray.slot1': 'tray.slot2'}})",
        f"do_skill_from_library('{SKILL}', {{'puck_red': 'puck_green', 'tray.slot1': 'tray.slot3'}})",
        f"do_skill_from_library('{SKILL}', {{'puck_red': 'puck_yellow', 'tray.slot1': 'tray.slot4'}})",
    ),
    goal_caption="Pucks against their slots",
    tolerance=0.005,
)


def run_place_puck(session: Session, progress: Callable[[str], None] = print) -> DemoRun:
    """Run the tray cell's experiment on the session's robot (``scenes/tray.yaml``)."""
    return run_experiment(session, PLACE_PUCK, progress)
