"""Evaluate a saved skill over many seeded, randomized scenes, each on its own twin, in parallel.

``evaluate`` (evaluation.py) composes the parts: seeded scene variants (scenes.py), the
relation the skill produced when taught (relation.py), one scene on its own twin (runner.py),
worker processes or Ray tasks (backends.py), and the JSON and HTML report (report.py).
"""

from instructo.evaluate.backends import BACKENDS, default_workers, run_scenes
from instructo.evaluate.evaluation import LineProgress, evaluate
from instructo.evaluate.faults import parse_faults, scene_faults
from instructo.evaluate.relation import RelationCheck, TaughtRelation, taught_relation
from instructo.evaluate.runner import BYSTANDER_LIMIT, SceneJob, run_scene
from instructo.evaluate.scenes import BrickPerturbation, ScenePerturbation, perturb, scene_variants

__all__ = [
    "BACKENDS",
    "BYSTANDER_LIMIT",
    "BrickPerturbation",
    "LineProgress",
    "RelationCheck",
    "SceneJob",
    "ScenePerturbation",
    "TaughtRelation",
    "default_workers",
    "evaluate",
    "parse_faults",
    "perturb",
    "run_scene",
    "run_scenes",
    "scene_faults",
    "scene_variants",
    "taught_relation",
]
