"""The main job: demo experiments (the paper's AlignBrick, the tray cell's PlacePuck), with pictures and a report."""

from instructo.demo.align_brick import ALIGN_BRICK, ALIGN_BRICK_SCRIPT, run_align_brick
from instructo.demo.experiment import BrickOutcome, DemoRun, Experiment, StepRecord, run_experiment
from instructo.demo.place_puck import PLACE_PUCK, run_place_puck
from instructo.demo.report import write_report

#: The experiment of each shipped cell, by the cell's name (``instructo demo --scene NAME``).
EXPERIMENTS = {experiment.name: experiment for experiment in (ALIGN_BRICK, PLACE_PUCK)}

__all__ = [
    "ALIGN_BRICK",
    "ALIGN_BRICK_SCRIPT",
    "EXPERIMENTS",
    "PLACE_PUCK",
    "BrickOutcome",
    "DemoRun",
    "Experiment",
    "StepRecord",
    "run_align_brick",
    "run_experiment",
    "run_place_puck",
    "write_report",
]
