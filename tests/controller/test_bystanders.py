from __future__ import annotations

from instructo.controller.bystanders import Bystanders
from instructo.geometry import Pose
from instructo.robot.interface import ObjectState, Observation


def reading(held: str | None = None, **positions: tuple[float, float, float]) -> Observation:
    objects = tuple(ObjectState(n, Pose(p), n == held) for n, p in positions.items())
    return Observation(0.0, 0.0, Pose(), (), held is not None, held, objects)


def test_objects_moved_beyond_5_mm_that_the_task_did_not_act_on_or_carry_are_named_farthest_first():
    before = reading(
        held="red", red=(0.5, 0.2, 0.03), blue=(0.5, -0.2, 0.025), yellow=(0.5, 0.1, 0.05), green=(0, 0, 0)
    )
    watch = Bystanders.watch(before, ["blue"])
    after = reading(red=(0.5, -0.2, 0.075), blue=(0.6, -0.2, 0.025), yellow=(0.5, -0.183, 0.05), green=(0.006, 0, 0))
    assert watch.moved(after) == ("yellow moved 28.3 cm during this task", "green moved 0.6 cm during this task")
    assert watch.moved(reading(red=(0, 0, 0), blue=(0, 0, 0), yellow=(0.5, 0.104, 0.05), green=(0, 0, 0))) == ()
