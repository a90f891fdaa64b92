"""Faults the twin can be told to inject, for recovery tests and ``instructo evaluate --faults``.

    TwinConfig(faults=Faults(vacuum_release_after=0.5, vacuum_release_on_grasp=2, seed=7))

``Faults`` is the request (frozen data on ``TwinConfig.faults``; None, the default, injects
nothing and costs nothing); ``FaultInjector`` is its run-time side, owned by the engine and
touched only from the simulation thread::

    Engine.advance --> FaultInjector.after_advance   the vacuum lets go (suction off, the brick falls)
    CartesianRun.start --> abort_time                 a Cartesian goal is drawn to abort part-way
    CartesianRun.tick  --> take_drop                  ... and the move carrying the dropped brick aborts
    GripperRun.start   --> take_drop                  (a gripper goal since the drop: no move aborts for it)
    run_perception --> locate_misses                  a locate is drawn to fail "not visible"

Each kind draws from its own random stream seeded by ``(seed, kind)``, so the same ``Faults`` on
the same goals injects the same faults, and switching one kind on does not change another's draws.
Every injected fault is recorded (``DrakeTwin.injected_faults()``) and every failure it causes
says "(injected, TwinConfig.faults)" so nobody mistakes it for a bug. Snapshots leave the
injector's state out: restoring a snapshot does not rewind its draws or its grasp count.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from instructo.errors import ValidationError

__all__ = ["INJECTED", "FaultInjector", "Faults", "InjectedFault"]

INJECTED = "(injected, TwinConfig.faults)"
_STREAMS = {"locate": 1, "abort": 2}  # each kind's random stream: np.random.default_rng([seed, stream])
ABORT_SPAN = (0.2, 0.8)  # an injected abort comes between these fractions of the move's duration


@dataclass(frozen=True)
class Faults:
    """Which failures to inject. Times in s of robot time; rates are probabilities per goal."""

    vacuum_release_after: float | None = None  # s after a grasp locks, the vacuum lets go (None: never)
    vacuum_release_on_grasp: int | None = None  # only on the k-th grasp (1: the first; None: every grasp)
    locate_miss_rate: float = 0.0  # a Perception goal for a brick fails "not visible" with this probability
    abort_rate: float = 0.0  # a Cartesian goal aborts part-way with this probability
    seed: int = 0

    def __post_init__(self) -> None:
        after = self.vacuum_release_after
        if after is not None and not (isinstance(after, int | float) and math.isfinite(after) and after >= 0):
            raise ValidationError(f"Faults.vacuum_release_after must be seconds >= 0 or None, got {after!r}")
        k = self.vacuum_release_on_grasp
        if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 1):
            raise ValidationError(f"Faults.vacuum_release_on_grasp must be a whole number >= 1 or None, got {k!r}")
        if k is not None and after is None:
            raise ValidationError("Faults.vacuum_release_on_grasp needs vacuum_release_after (when to let go)")
        for name in ("locate_miss_rate", "abort_rate"):
            rate = getattr(self, name)
            if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0.0 <= rate <= 1.0:
                raise ValidationError(f"Faults.{name} must be a probability in [0, 1], got {rate!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValidationError(f"Faults.seed must be a whole number >= 0, got {self.seed!r}")

    @property
    def any(self) -> bool:
        """Does this inject anything at all?"""
        return self.vacuum_release_after is not None or self.locate_miss_rate > 0 or self.abort_rate > 0

    def as_dict(self) -> dict[str, float | int | None]:
        return {
            "vacuum_release_after": self.vacuum_release_after,
            "vacuum_release_on_grasp": self.vacuum_release_on_grasp,
            "locate_miss_rate": self.locate_miss_rate,
            "abort_rate": self.abort_rate,
            "seed": self.seed,
        }


@dataclass(frozen=True)
class InjectedFault:
    """One fault the twin injected: when (s of robot time), which kind, and what happened."""

    time: float
    kind: str  # "vacuum", "locate" or "abort"
    detail: str


@dataclass
class FaultInjector:
    """``Faults`` at run time: the draws, the grasp count and the record. Simulation thread only."""

    faults: Faults
    events: list[InjectedFault] = field(default_factory=list)
    grasps: int = 0  # grasps locked so far
    _held: int | None = None  # the brick held after the last control period
    _release_at: float | None = None  # robot time the vacuum lets go of the brick held now
    _dropped: str | None = None  # the reason a drop gives the move carrying it, until taken
    _rng: dict[str, np.random.Generator] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._rng = {kind: np.random.default_rng([self.faults.seed, stream]) for kind, stream in _STREAMS.items()}

    # --- the vacuum ----------------------------------------------------------------------

    def after_advance(self, now: float, held: int | None, name_of: Sequence[str]) -> bool:
        """After each control period: count a new grasp, time its release. True: let go now."""
        after = self.faults.vacuum_release_after
        if held != self._held:
            self._held, self._release_at = held, None
            if held is not None:
                self.grasps += 1
                self._dropped = None  # held again: an earlier drop is no later move's failure
                k = self.faults.vacuum_release_on_grasp
                if after is not None and (k is None or k == self.grasps):
                    self._release_at = now + after
        if self._release_at is None or held is None or now < self._release_at - 1e-9:
            return False
        self._release_at = None
        name = name_of[held]
        detail = f"the vacuum let go of {name!r} {after:g} s after grasp {self.grasps} locked"
        self.events.append(InjectedFault(now, "vacuum", detail))
        self._dropped = f"fault: the vacuum let go of {name!r} {INJECTED}"
        return True

    def took_hold(self, held: int | None) -> None:
        """The engine changed the held brick by itself (the drop, a restore): not a new grasp."""
        self._held, self._release_at = held, None

    def take_drop(self) -> str | None:
        """The reason of a drop not yet reported to a move (once)."""
        reason, self._dropped = self._dropped, None
        return reason

    # --- goals ---------------------------------------------------------------------------

    def abort_time(self, now: float, duration: float) -> float | None:
        """When a Cartesian goal starting now and lasting ``duration`` s aborts, or None (drawn)."""
        if self.faults.abort_rate <= 0:
            return None
        rng = self._rng["abort"]
        hit, fraction = rng.random() < self.faults.abort_rate, float(rng.uniform(*ABORT_SPAN))
        return now + fraction * duration if hit else None

    def aborted(self, now: float, progress: float) -> str:
        """Record an injected abort; its reason."""
        self.events.append(InjectedFault(now, "abort", f"a Cartesian goal aborted at {progress:.0%} of its move"))
        return f"fault: the goal aborted at {progress:.0%} of the move {INJECTED}; holding here"

    def locate_misses(self, now: float, name: str) -> str | None:
        """The reason a locate of ``name`` fails now, or None (drawn)."""
        if self.faults.locate_miss_rate <= 0 or not self._rng["locate"].random() < self.faults.locate_miss_rate:
            return None
        self.events.append(InjectedFault(now, "locate", f"a locate of {name!r} missed"))
        return f"fault: {name!r} is not visible {INJECTED}"
