"""The vacuum's "virtual joint": how a grasped brick is locked to the tool without a jump.

Mechanism. A small massless-looking body G (10 g, no geometry, no gravity)
hangs from the hand on a QuaternionFloatingJoint that is always locked
(``Joint.Lock``: its velocities are zero, so G moves rigidly with the hand).
Before ``Finalize`` one weld constraint per brick joins G and the brick with
X_GB = identity; all start inactive. To lock brick B at run time, G's joint
is re-posed so that G coincides with B *where B is now* (X_HG := X_HB), then
B's weld is switched on: the constraint holds the current relative pose, so
nothing snaps. Releasing switches the weld off; the brick falls under physics.

Why this one: three options were measured in one script on the default scene
with the twin's settings then (5 ms steps, hydroelastic contact, SAP "similar"):
the tip 3 mm above the red brick's top face when the lock is applied, then
lifted 10 cm and carried 10 cm sideways; real-time factor during a 5 s arm
move with every brick resting (2 shared cores, so +-20%):

==================================  =========  ==========  ============  ==========
option                              jump at    held brick  other bricks  real-time
                                    lock (mm)  drift (mm)  moved (mm)    factor
==================================  =========  ==========  ============  ==========
weld per brick, X_HB fixed at       2.8        2.9         < 1e-11       4.5-4.9
build time (tip on the top face)
floating joint hand -> brick,       0.0003     0.0         1.2           1.5-2.8
``Joint.Lock`` / ``Unlock``
G on a locked joint + welds (this)  0.00008    0.12        < 1e-11       4.1-4.4
==================================  =========  ==========  ============  ==========

The fixed weld snaps by whatever gap and offset the approach leaves (a
brick approached off-centre or yawed snaps further). Parenting every brick
to the hand (the literal virtual joint) puts all six bricks in the arm's
kinematic tree: the solve is twice as slow, and resting bricks drift by up
to a millimetre while the arm moves because their coordinates are relative
to the moving hand (0.14 mm in a 5 s move even with no brick held). The
weld to a re-posed G keeps bricks as free bodies, costs nothing while no
brick is held, and does not jump.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    MultibodyConstraintId,
    QuaternionFloatingJoint,
    RigidBody,
    SpatialInertia,
)
from pydrake.systems.framework import Context

__all__ = ["GraspLock", "add_grasp_lock"]


@dataclass(frozen=True)
class GraspLock:
    """Locks one brick at a time to the hand, keeping its current relative pose."""

    plant: MultibodyPlant
    hand: RigidBody
    joint: QuaternionFloatingJoint
    bricks: tuple[RigidBody, ...]
    welds: tuple[MultibodyConstraintId, ...]

    def initialize(self, plant_context: Context) -> None:
        """Lock G's joint and switch every weld off (call once on a fresh context)."""
        self.joint.Lock(plant_context)
        for weld in self.welds:
            self.plant.SetConstraintActiveStatus(plant_context, weld, False)

    def attached(self, plant_context: Context) -> int | None:
        """Index of the locked brick, or None."""
        for index, weld in enumerate(self.welds):
            if self.plant.GetConstraintActiveStatus(plant_context, weld):
                return index
        return None

    def attach(self, plant_context: Context, index: int) -> None:
        """Lock brick ``index`` to the hand where it is now."""
        self.release(plant_context)
        X_WH = self.plant.EvalBodyPoseInWorld(plant_context, self.hand)
        X_WB = self.plant.EvalBodyPoseInWorld(plant_context, self.bricks[index])
        self.joint.SetPose(plant_context, X_WH.InvertAndCompose(X_WB))
        self.plant.SetConstraintActiveStatus(plant_context, self.welds[index], True)

    def release(self, plant_context: Context) -> None:
        for weld in self.welds:
            self.plant.SetConstraintActiveStatus(plant_context, weld, False)


def add_grasp_lock(plant: MultibodyPlant, hand: RigidBody, bricks: tuple[RigidBody, ...]) -> GraspLock:
    """Add G, its joint to the hand and one (inactive) weld per brick; call before ``Finalize``."""
    instance = plant.AddModelInstance("grasp_lock")
    body = plant.AddRigidBody("grasp_frame", instance, SpatialInertia.SolidSphereWithMass(0.01, 0.01))
    joint = plant.AddJoint(QuaternionFloatingJoint("grasp_joint", hand.body_frame(), body.body_frame()))
    assert isinstance(joint, QuaternionFloatingJoint)  # AddJoint hands back the joint it was given
    plant.set_gravity_enabled(instance, False)
    welds = tuple(plant.AddWeldConstraint(body, RigidTransform(), brick, RigidTransform()) for brick in bricks)
    return GraspLock(plant, hand, joint, bricks, welds)
