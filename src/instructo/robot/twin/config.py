"""The twin's settings: which scene, where models are cached, and the simulation's speed/accuracy knobs.

The defaults were chosen by measurement on a 2-core machine (shared, so
+-20%): real-time factor of a 5 s arm move with all bricks resting, the
tool's final error, how deep resting bricks sit in the table, how far they
creep during the move, and how many of 12 bricks dropped from 1-10 mm still
chatter after 1.5 s (bench/twin.py prints all of these; docs/twin.md gives the shipped figures).
First round (5 ms chosen):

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

Third round (10 ms chosen): bench/twin.py, which now also stacks bricks (red on blue, green on
yellow, dropped 1-2 mm, as the README's first session stacks them) and drops 6 of its 12 bricks
onto those stacks; the two settings run in turns, three times each (load average 2.7-4.1):

=================  =======  ==========  =========  ==========  ===========  ===========  =======
time_step          RTF      RTF (CPU)   end error  rest depth  stack depth  stack creep  chatter
=================  =======  ==========  =========  ==========  ===========  ===========  =======
5 ms               4.7-5.1  5.0-5.3     1.8 um     12 um       25 um        0.07 um/s    0/12
10 ms (default)    6.8-7.5  7.0-8.2     2.3 um     12 um       31 um        0.13 um/s    0/12
=================  =======  ==========  =========  ==========  ===========  ===========  =======

(Stack creep: a stacked brick's drift at rest, steady over 10 s: 0.7 um then at 5 ms, 1.3 um at
10 ms. Resting bricks moved 0.015 um / 0.02 um during the move.) The AlignBrick demo met every
goal at both (tall bricks 0.03 / 0.04 cm from their goals), and the twin's, the docs' and the
API-on-twin tests (pick, place, stacking red on blue, a move blocked by a brick)
passed at 10 ms. So 10 ms steps: the "coarser contact when bricks are pressed or stacked" that
kept 5 ms in the first round is 6 um more sinking into the brick below and a creep of about a
micrometre in 10 s (against the demo's 1 cm tolerance), for 1.45 x the speed.

So: 10 ms steps, one per control period; hydroelastic contact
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
touch the tool or its brick. The figures in the first table predate both.

Third round (py-spy, native frames, bench/twin.py's move and a pick and place at 5 ms): 77% of
the simulation thread in Drake's step (SAP 55%: building the contact problem 34%, of which the
geometry queries 21%, solving it 20%; differential IK 11%; malloc/free 9%), 6% Python systems
inside it (the pose source 5%, the vacuum 1%), 10% the goal's checks (tool pose 4%, contact
forces 3.5%), 5% the dry run of each new goal. Python now does less per control period without
touching the model (Pose and the minimum-jerk path on plain floats with the path's constants
computed once, the held brick cached between grasp changes): the goal's checks 9.5% -> 7%, the
tool pose 3.8% -> 1.5%, the dry run 4.8% -> 3.1%, a 5 ms move's RTF +3% (in turns, load 3-4). The
step count is what costs: one step per control period instead of two is the 1.45 x above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from instructo.errors import ValidationError
from instructo.geometry import Pose
from instructo.robot.calibration import BoardMount
from instructo.robot.twin.camera_noise import NOISE_MODELS
from instructo.robot.twin.faults import Faults

__all__ = ["NOISY_LOCATE_FRAMES", "RUN_TIME_FIELDS", "TwinConfig"]

#: Frames a camera locate averages when the camera is noisy (``TwinConfig.locate_frames`` None).
NOISY_LOCATE_FRAMES = 10

#: The fields a running twin can take anew (``DrakeTwin.begin_scene``): the scene's poses and these.
#: Any other field is fixed when the twin is built.
RUN_TIME_FIELDS = frozenset(
    {
        "scene",
        "faults",
        "friction_scale",
        "mass_scale",
        "camera_pose_error",
        "camera_noise",
        "camera_seed",
        "locate_frames",
    }
)


@dataclass(frozen=True)
class TwinConfig:
    """How to build and run the twin. Times in s of robot (simulated) time unless noted."""

    scene: Path | str | None = None  # a scene YAML file; None: the paper's default scene
    cache_dir: Path | str | None = None  # converted models; None: $INSTRUCTO_CACHE or ~/.cache/instructo
    time_step: float = 0.01  # one step per control period; see the table above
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
    # the camera model degrading every frame the workspace camera renders (camera_noise.py: none, d415,
    # d435) and its seed; None: the scene's ``camera: {noise: ..., seed: ...}`` (whose default is none)
    camera_noise: str | None = None
    camera_seed: int | None = None
    # frames a camera locate averages (perception.average_frames); None: 1 on exact frames, else
    # NOISY_LOCATE_FRAMES (a static scene: the RealSense temporal filter's idea)
    locate_frames: int | None = None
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
    faults: Faults | None = None  # failures to inject on purpose (faults.py); None: none, at no cost
    # a marker board mounted on the tool, for ``instructo calibrate-camera`` (robot/calibration.py); None: none
    calibration_board: BoardMount | None = None
    # variation a real cell has (instructo evaluate draws them per scene): every contact's friction
    # coefficients times friction_scale, every movable object's mass and inertia times mass_scale, and
    # a calibration error: the camera pose the estimator is told is X_WC * camera_pose_error (X_CB, B
    # the believed camera frame) while the camera renders from the true X_WC. None: calibrated.
    friction_scale: float = 1.0
    mass_scale: float = 1.0
    camera_pose_error: Pose | None = None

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
            "friction_scale",
            "mass_scale",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValidationError(f"TwinConfig.{name} must be a positive number, got {value!r}")
        ratio = self.control_period / self.time_step
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValidationError("TwinConfig.control_period must be a whole multiple of time_step")
        if self.realtime_rate is not None and not (self.realtime_rate > 0):
            raise ValidationError("TwinConfig.realtime_rate must be positive or None (as fast as possible)")
        if self.faults is not None and not isinstance(self.faults, Faults):
            raise ValidationError(f"TwinConfig.faults takes a Faults or None, not {type(self.faults).__name__}")
        if self.camera_pose_error is not None and not isinstance(self.camera_pose_error, Pose):
            raise ValidationError(
                f"TwinConfig.camera_pose_error takes a Pose (X_CB) or None, not {type(self.camera_pose_error).__name__}"
            )
        if self.perception not in ("camera", "simulator"):
            raise ValidationError(
                f"unknown perception {self.perception!r}; known: camera (from the workspace camera's images), "
                "simulator (the simulator's ground truth)"
            )
        if self.camera_noise is not None and self.camera_noise not in NOISE_MODELS:
            raise ValidationError(
                f"unknown camera_noise {self.camera_noise!r}; known: {', '.join(NOISE_MODELS)} (None: the scene's)"
            )
        if self.locate_frames is not None and not (isinstance(self.locate_frames, int) and self.locate_frames >= 1):
            raise ValidationError(
                f"TwinConfig.locate_frames must be a whole number >= 1 or None, got {self.locate_frames!r}"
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
