"""The main job: the paper's AlignBrick experiment, with pictures and a report."""

from instructo.demo.align_brick import ALIGN_BRICK_SCRIPT, BrickOutcome, DemoRun, StepRecord, run_align_brick
from instructo.demo.report import write_report

__all__ = ["ALIGN_BRICK_SCRIPT", "BrickOutcome", "DemoRun", "StepRecord", "run_align_brick", "write_report"]
