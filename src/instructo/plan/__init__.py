"""Goals into plans: the shortest sequence of skills from the facts true now to the facts asked for.

A leaf: it imports only ``instructo.errors``. The skills give it facts and their symbolic models (any
objects of the shapes ``FactLike`` and ``ActionLike``); it gives back a ``Plan`` whose steps give their
instruction calls. Refusals are ``PlanningError`` (a ``SkillError``) with a ``kind`` and the facts named.
"""

from instructo.plan.goal import FORMS, parse_goal
from instructo.plan.planner import ACYCLIC, check, plan
from instructo.plan.problem import ActionLike, Fact, FactLike, Plan, Step, show

__all__ = [
    "ACYCLIC",
    "FORMS",
    "ActionLike",
    "Fact",
    "FactLike",
    "Plan",
    "Step",
    "check",
    "parse_goal",
    "plan",
    "show",
]
