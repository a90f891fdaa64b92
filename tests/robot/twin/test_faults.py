"""Faults injected on purpose (TwinConfig.faults): the data, the draws, and each kind on the real twin."""

from __future__ import annotations

import numpy as np
import pytest

from instructo.errors import ValidationError
from instructo.robot.interface import GoalStatus, PerceptionGoal
from instructo.robot.twin import DrakeTwin, Faults, TwinConfig
from instructo.robot.twin.faults import INJECTED, FaultInjector
from tests.robot.twin.test_twin import TIMEOUT, grip, move, offset, pick


@pytest.fixture
def faulted(request: pytest.FixtureRequest):
    """A twin of its own with the test's ``Faults`` (``@pytest.mark.parametrize("faulted", [...], indirect=True)``)."""
    twin = DrakeTwin(TwinConfig(perception="simulator", faults=request.param))
    try:
        yield twin
    finally:
        twin.close()


# --- the data --------------------------------------------------------------------------------


def test_no_faults_is_the_default_and_costs_nothing(twin):
    assert TwinConfig().faults is None
    assert twin._engine.faults is None and twin.injected_faults() == ()
    assert not Faults().any  # all zero: the engine makes no injector either


@pytest.mark.parametrize(
    ("fields", "words"),
    [
        ({"vacuum_release_after": -1.0}, "vacuum_release_after"),
        ({"vacuum_release_after": float("nan")}, "vacuum_release_after"),
        ({"vacuum_release_after": 1.0, "vacuum_release_on_grasp": 0}, "vacuum_release_on_grasp"),
        ({"vacuum_release_on_grasp": 2}, "needs vacuum_release_after"),
        ({"locate_miss_rate": 1.5}, "probability"),
        ({"abort_rate": -0.1}, "probability"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_faults_are_refused_with_the_field_named(fields, words):
    with pytest.raises(ValidationError, match=words):
        Faults(**fields)


def test_twin_config_takes_only_faults():
    with pytest.raises(ValidationError, match="Faults or None"):
        TwinConfig(faults={"abort_rate": 0.5})  # type: ignore[arg-type]


def test_the_draws_depend_on_the_seed_alone_and_each_kind_has_its_own_stream():
    def misses(faults: Faults) -> list[bool]:
        injector = FaultInjector(faults)
        return [injector.locate_misses(0.0, "red") is not None for _ in range(40)]

    assert misses(Faults(locate_miss_rate=0.3, seed=5)) == misses(Faults(locate_miss_rate=0.3, seed=5))
    assert misses(Faults(locate_miss_rate=0.3, seed=5)) != misses(Faults(locate_miss_rate=0.3, seed=6))
    # switching aborts on does not move the locate stream
    assert misses(Faults(locate_miss_rate=0.3, seed=5)) == misses(Faults(locate_miss_rate=0.3, abort_rate=1.0, seed=5))
    assert 5 < sum(misses(Faults(locate_miss_rate=0.3, seed=5))) < 20


def test_the_vacuum_lets_go_only_on_the_chosen_grasp():
    injector = FaultInjector(Faults(vacuum_release_after=0.5, vacuum_release_on_grasp=2))
    names = ["red", "blue"]
    assert not injector.after_advance(1.0, 0, names)  # grasp 1 locks ...
    assert not injector.after_advance(5.0, 0, names)  # ... and is never let go
    assert not injector.after_advance(6.0, None, names)
    assert not injector.after_advance(7.0, 1, names)  # grasp 2 locks at 7.0 s
    assert not injector.after_advance(7.4, 1, names)
    assert injector.after_advance(7.5, 1, names)
    assert injector.take_drop() == f"fault: the vacuum let go of 'blue' {INJECTED}" and injector.take_drop() is None
    assert [(e.time, e.kind) for e in injector.events] == [(7.5, "vacuum")]


# --- on the real twin ------------------------------------------------------------------------


@pytest.mark.parametrize("faulted", [Faults(vacuum_release_after=0.3, vacuum_release_on_grasp=2)], indirect=True)
def test_the_vacuum_lets_go_during_the_second_pickup_and_the_first_is_unaffected(faulted):
    twin = faulted
    top, _, _ = pick(twin, "yellow")  # grasp 1: carried and put down as usual
    assert move(twin, offset(top, dz=0.10), speed=0.05).succeeded
    assert twin.observe().held_object == "yellow"
    place = np.array([0.55, 0.10])
    assert move(twin, [*place, top[2] + 0.10]).succeeded
    assert move(twin, [*place, top[2] + 0.003], speed=0.05).succeeded
    assert grip(twin, False).succeeded
    assert move(twin, [*place, 0.25]).succeeded
    assert twin.injected_faults() == ()

    top, _, _ = pick(twin, "red")  # grasp 2: the vacuum lets go 0.3 s after the lock, during the lift
    lift = move(twin, offset(top, dz=0.10), speed=0.05)  # 2 s
    assert lift.status is GoalStatus.ABORTED and lift.code == "injected"
    assert lift.reason == f"fault: the vacuum let go of 'red' {INJECTED}"
    assert twin.wait_until_idle(TIMEOUT)
    after = twin.observe()
    assert after.held_object is None and not after.suction
    assert after.object("red").pose.translation[2] < top[2] + 0.005  # it fell back, not carried up
    assert [e.kind for e in twin.injected_faults()] == ["vacuum"]
    assert "grasp 2" in twin.injected_faults()[0].detail


@pytest.mark.parametrize("faulted", [Faults(locate_miss_rate=0.5, seed=11)], indirect=True)
def test_a_seeded_locate_miss_rate_misses_the_same_locates_twice(faulted):
    def locates(twin: DrakeTwin) -> list[GoalStatus]:
        return [twin.perception.send_goal(PerceptionGoal("blue")).result(TIMEOUT).status for _ in range(16)]

    first = locates(faulted)
    with DrakeTwin(faulted.config) as again:
        second = locates(again)
    assert first == second
    assert set(first) == {GoalStatus.SUCCEEDED, GoalStatus.ABORTED}
    missed = next(
        r
        for r in (faulted.perception.send_goal(PerceptionGoal("blue")).result(TIMEOUT) for _ in range(40))
        if not r.succeeded
    )
    assert missed.reason == f"fault: 'blue' is not visible {INJECTED}" and missed.code == "not_visible"
    assert {e.kind for e in faulted.injected_faults()} == {"locate"}


@pytest.mark.parametrize("faulted", [Faults(abort_rate=1.0, seed=2)], indirect=True)
def test_an_injected_abort_fails_the_goal_part_way_with_the_injected_reason(faulted):
    twin = faulted
    start = twin.observe().tip
    result = move(twin, [0.45, 0.10, 0.30])
    assert result.status is GoalStatus.ABORTED and result.code == "injected"
    assert result.reason.startswith("fault: the goal aborted at ") and INJECTED in result.reason
    moved = result.value.distance_to(start)
    assert 0.005 < moved < 0.095  # part-way along the 10 cm move
    assert twin.wait_until_idle(TIMEOUT)
    assert twin.observe().tip.distance_to(result.value) < 0.005  # holding there
    assert [e.kind for e in twin.injected_faults()] == ["abort"]


@pytest.mark.parametrize("faulted", [Faults(vacuum_release_after=0.1)], indirect=True)
def test_a_drop_between_goals_fails_the_next_move_once_unless_a_gripper_goal_came_first(faulted):
    twin = faulted
    top, _, _ = pick(twin, "red")  # let go 0.1 s on: while the twin settles after the descent
    assert twin.wait_until_idle(TIMEOUT) and twin.observe().held_object is None
    first = move(twin, offset(top, dz=0.10))
    assert first.status is GoalStatus.ABORTED and first.reason == f"fault: the vacuum let go of 'red' {INJECTED}"
    assert move(twin, offset(top, dz=0.10)).succeeded  # reported once
    top, _, _ = pick(twin, "red")  # again: the grasp is let go of, then the program switches suction off
    assert twin.wait_until_idle(TIMEOUT) and twin.observe().held_object is None
    assert grip(twin, False).succeeded
    assert move(twin, offset(top, dz=0.10)).succeeded
    assert [e.kind for e in twin.injected_faults()] == ["vacuum", "vacuum"]
