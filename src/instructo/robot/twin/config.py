"""The twin's settings: which scene, where models are cached, and the simulation's speed/accuracy knobs.

The defaults were chosen by measurement on a 2-core machine (shared, so
+-20%): real-time factor of a 5 s arm move with all bricks resting, the
tool's final error, how deep resting bricks sit in the table, how far they
creep during the move, and how many of 12 bricks dropped from 1-10 mm still
chatter after 1.5 s (bench/twin.py and the README give the shipped figures).

===================================  =====  =========  ==========  ========  =======
setting                              RTF    end error  rest depth  creep     chatter
===================================  =====  =========  ==========  ========  =======
defaults (5 ms, hydroelastic,        3.8    1.8 um     12 um       1e-6 um   0/12
"similar", 10 ms control)
time_step 2.5 ms                     1.9    1.5 um     12 um       0.008 um  0/12
time_step 10 ms                      6.5    2.3 um     12 um       1e-7 um   0/12
contact_approximation "sap"          4.0    1.8 um     146 um      55 um     10/12
contact_approximation "lagged"       3.2    1.8 um     12 um       1e-6 um   0/12
contact_model "point"                5.1    1.8 um     (floats)    7.4 mm    12/12
control_period 5 ms                  3.5    1.5 um     12 um       4e-4 um   0/12
===================================  =====  =========  ==========  ========  =======

So: 5 ms steps (10 ms also passed a pick and place, but resolves contact
more coarsely when bricks are pressed or stacked); hydroelastic contact
(rigid table and tool, compliant bricks of modulus 1 MPa: at 5 MPa, 2 of 12
dropped bricks chattered for ever at 5 ms steps); the "similar" convex
approximation; differential IK and the vacuum at 10 ms. The arm links have
no collision geometry (only the hand, rod and cup do): the paper's
controller does no collision avoidance, and arm meshes would cost speed for
contacts a pick and place never makes.

Profiled (cProfile and perf on bench/twin.py's move, second round): about three quarters of
the time is Drake's own step (SAP and the hydroelastic queries, a fifth of it malloc/free),
the rest Python (the goal's checks every control period, the pose source, the vacuum). Two
changes that leave the physics as it was: the table collides as a rigid half-space at its top
face instead of a rigid box meshed at 5 cm (the same plane wherever a brick can be, found
analytically instead of against some thousand triangles; about 15% of the CPU time of a move
with six bricks resting), and the contact-force check reads the force of only the contacts that
touch the tool or its brick. The figures in the table above predate both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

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
    # where the perception server's poses come from: "camera" estimates them from the workspace camera's
    # color and depth images (instructo.perception); "simulator" reads the simulator's ground truth (for
    # comparison and tests). A brick the arm hides from the fixed camera is failed "partly hidden" or
    # "not visible" here; the skills then recall its last camera sighting (instructo.skills.world)
    perception: Literal["camera", "simulator"] = "camera"
    observation_rate: float = 10.0  # Hz of robot time, while the simulation advances
    settle_time: float = 0.3  # keep simulating this long after every goal ...
    max_settle_time: float = 3.0  # ... or longer while something still moves, up to this
    position_tolerance: float = 0.002  # m: a Cartesian goal succeeds within this ...
    angle_tolerance: float = 0.02  # rad: ... and this of its target
    converge_time: float = 0.5  # after the path's end, wait this long for the tolerance
    contact_force_limit: float = 20.0  # N: contact force on the tool that aborts a move ...
    placing_force_limit: float = 50.0  # N: ... and on the brick it holds (pressing it onto a surface)
    touch_force: float = 2.0  # N: a guarded move (stop_on_grasp) stops at this much contact ...
    grasp_wait: float = 0.3  # s: ... and waits this long beyond the vacuum's lock time for a grasp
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
            "contact_force_limit",
            "placing_force_limit",
            "touch_force",
            "grasp_wait",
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
        if self.perception not in ("camera", "simulator"):
            raise ValidationError(
                f"unknown perception {self.perception!r}; known: camera (from the workspace camera's images), "
                "simulator (the simulator's ground truth)"
            )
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
