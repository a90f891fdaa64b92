"""Evaluate a saved skill over many seeded, randomized scenes, in parallel, with honest statistics.

``evaluate`` (evaluation.py) composes the parts: seeded scene variants (scenes.py), the
relation the skill produced when taught (relation.py), the variation beyond positions
(variation.py: friction, mass, the camera's calibration), one scene on a worker that keeps its
twin and graph server (runner.py), worker processes or Ray actors (backends.py), the intervals
and paired comparisons (statistics.py), and the JSON and HTML report (report.py).
"""

from instructo.evaluate.backends import BACKENDS, default_workers, run_scenes
from instructo.evaluate.evaluation import LineProgress, compare, evaluate
from instructo.evaluate.faults import parse_faults, scene_faults
from instructo.evaluate.relation import RelationCheck, TaughtRelation, taught_relation
from instructo.evaluate.runner import BYSTANDER_LIMIT, SceneJob, SceneWorker, run_scene
from instructo.evaluate.scenes import BrickPerturbation, ScenePerturbation, perturb, scene_variants
from instructo.evaluate.statistics import by_factor, paired_difference, wilson_interval
from instructo.evaluate.variation import (
    SceneVariation,
    Variation,
    parse_camera_pose_error,
    parse_percent,
    scene_variation,
)

__all__ = [
    "BACKENDS",
    "BYSTANDER_LIMIT",
    "BrickPerturbation",
    "LineProgress",
    "RelationCheck",
    "SceneJob",
    "ScenePerturbation",
    "SceneVariation",
    "SceneWorker",
    "TaughtRelation",
    "Variation",
    "by_factor",
    "compare",
    "default_workers",
    "evaluate",
    "paired_difference",
    "parse_camera_pose_error",
    "parse_faults",
    "parse_percent",
    "perturb",
    "run_scene",
    "run_scenes",
    "scene_faults",
    "scene_variants",
    "scene_variation",
    "taught_relation",
    "wilson_interval",
]
