"""Bystanders: the objects a task did not act on, compared before and after it.

An object moved by a task that did not name it (its ``ACTS_ON`` roles) and did not carry it (held
at the task's start or end) was pushed, dragged or knocked: a task that reports success must say
so. Positions are the robot's own readings (``Robot.observe``) at the task's set-up and its end.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from instructo.robot.interface import Observation

MOVED = 0.005  # m: a bystander that moved more than this is named


@dataclass(frozen=True)
class Bystanders:
    """The objects' positions as a task starts, and which objects it may move."""

    before: Observation
    acted_on: frozenset[str]

    @classmethod
    def watch(cls, before: Observation, acted_on: Iterable[str]) -> Bystanders:
        carried = {before.held_object} if before.held_object is not None else set()
        return cls(before, frozenset(acted_on) | carried)

    def moved(self, after: Observation, threshold: float = MOVED) -> tuple[str, ...]:
        """One sentence per bystander that moved more than ``threshold``, farthest first:
        ``yellow moved 28.3 cm during this task``."""
        exempt = self.acted_on | ({after.held_object} if after.held_object is not None else set())
        now = {state.name: state.pose.translation for state in after.objects}
        moved = []
        for state in self.before.objects:
            if state.name in exempt or state.name not in now:
                continue
            distance = math.dist(state.pose.translation, now[state.name])
            if distance > threshold:
                moved.append((distance, state.name))
        return tuple(f"{name} moved {distance * 100:.1f} cm during this task" for distance, name in sorted(moved)[::-1])
