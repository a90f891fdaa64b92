"""The twin's settings: which scene, where models are cached, and the simulation's speed/accuracy knobs.

The defaults were chosen with ``bench/twin.py`` on a 2-core machine (see the
README's "Digital twin" section for the figures); what each one costs:

- ``time_step`` 5 ms (discrete SAP plant). 2 ms runs at about a third of the
  speed; 5 ms moves a brick by 0.5 mm per step at 10 cm/s, which contact
  resolves without visible error. 8 ms is faster still, but resting bricks
  start to creep (0.01 mm per move).
- ``contact_model`` hydroelastic (rigid table and tool, compliant bricks) with
  point-contact fallback for rigid-rigid pairs. Point contact runs about 3x
  faster but lets bricks sink 3-6 mm into the table.
- ``contact_approximation`` "similar": bricks rest 2.5 um deep in the table
  and stay put to 1e-9 m while the arm moves; "sap" rested them 0.1 mm deep,
  unevenly; "lagged" is 4% faster and otherwise alike.
- ``control_period`` 10 ms for differential IK and the vacuum model: a 5 ms
  controller costs 20% speed and changes the final tracking error by < 1 um.
- The arm links have no collision geometry (only the hand, rod and cup do):
  the paper's controller does no collision avoidance, and arm meshes against
  six bricks would cost speed for contacts a pick-and-place never makes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from instructo.errors import ValidationError

__all__ = ["TwinConfig"]


@dataclass(frozen=True)
class TwinConfig:
    """How to build and run the twin. Times in s of robot (simulated) time unless noted."""

    scene: Path | str | None = None  # a scene YAML file; None: the paper's default scene
    cache_dir: Path | str | None = None  # converted models; None: $INSTRUCTO_CACHE or ~/.cache/instructo
    time_step: float = 0.005
    control_period: float = 0.01  # differential IK, vacuum model, goal checks
    contact_model: str = "hydroelastic_with_fallback"
    contact_approximation: str = "similar"
    realtime_rate: float | None = None  # None: as fast as possible; 1.0: real time
    meshcat: bool = False  # a live 3-D view on http://localhost:<port>
    observation_rate: float = 10.0  # Hz of robot time, while the simulation advances
    settle_time: float = 0.3  # keep simulating this long after every goal ...
    max_settle_time: float = 3.0  # ... or longer while something still moves, up to this
    position_tolerance: float = 0.002  # m: a Cartesian goal succeeds within this ...
    angle_tolerance: float = 0.02  # rad: ... and this of its target
    converge_time: float = 0.5  # after the path's end, wait this long for the tolerance
    contact_torque_limit: float = 10.0  # N m: contact torque on any arm joint that aborts a move
    blocked_error: float = 0.02  # m: tracking error that aborts a move (whatever the cause)
    max_speed: float = 0.5  # m/s: fastest average speed a goal may ask for
    max_angular_speed: float = 3.0  # rad/s

    def __post_init__(self) -> None:
        for name in (
            "time_step",
            "control_period",
            "observation_rate",
            "position_tolerance",
            "angle_tolerance",
            "blocked_error",
            "contact_torque_limit",
            "max_speed",
            "max_angular_speed",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValidationError(f"TwinConfig.{name} must be a positive number, got {value!r}")
        ratio = self.control_period / self.time_step
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValidationError("TwinConfig.control_period must be a whole multiple of time_step")
        if self.realtime_rate is not None and not (self.realtime_rate > 0):
            raise ValidationError("TwinConfig.realtime_rate must be positive or None (as fast as possible)")
        if self.contact_approximation not in ("sap", "similar", "lagged"):
            raise ValidationError(
                f"unknown contact_approximation {self.contact_approximation!r}; "
                "known: sap, similar, lagged (the grasp welds need the SAP solver)"
            )

    @property
    def scene_path(self) -> Path | None:
        return Path(self.scene) if self.scene is not None else None

    @property
    def cache_path(self) -> Path | None:
        return Path(self.cache_dir) if self.cache_dir is not None else None
