"""When four topics make one observation (no ROS needed)."""

from __future__ import annotations

import pytest

from instructo.robot.ros2.assembly import TOPICS, Assembler


def feed(assembler: Assembler, stamp: int, now: float, order: tuple[str, ...] = TOPICS) -> list[bool]:
    return [assembler.update(topic, f"{topic}@{stamp}", stamp, now) for topic in order]


def test_an_observation_is_ready_once_all_four_topics_share_its_stamp() -> None:
    assembler = Assembler()
    assert feed(assembler, 100, 0.0) == [False, False, False, True]
    assert assembler.delivered() == ("joints@100", "tip@100", "vacuum@100", "objects@100")
    # objects first, the others after it: ready at the last of them
    assert feed(assembler, 200, 0.1, ("objects", "joints", "tip", "vacuum")) == [False, False, False, True]


def test_heartbeats_are_never_delivered_twice() -> None:
    assembler = Assembler()
    feed(assembler, 100, 0.0)
    assembler.delivered()
    assert feed(assembler, 100, 0.2) == [False] * 4  # the same observation again
    assert not assembler.ready(1.0)


def test_a_restore_goes_back_in_time_and_is_delivered() -> None:
    assembler = Assembler()
    feed(assembler, 500, 0.0)
    assembler.delivered()
    generation = assembler.generation
    assert feed(assembler, 200, 0.1)[-1]
    assert assembler.generation == generation + 1
    assert assembler.caught_up(200, exact=True) and not assembler.caught_up(500)


def test_topics_with_clocks_of_their_own_are_delivered_after_settling() -> None:
    assembler = Assembler(settle=0.05)
    for topic, stamp in (("joints", 110), ("tip", 120), ("vacuum", 130)):
        assembler.update(topic, topic, stamp, 0.0)
    assert not assembler.update("objects", "objects", 100, 0.0)  # the others are newer, but not equal
    assert not assembler.ready(0.01)
    assert assembler.ready(0.06)


def test_an_older_topic_holds_the_observation_back() -> None:
    assembler = Assembler(settle=0.0)
    for topic, stamp in (("joints", 90), ("tip", 120), ("vacuum", 130)):
        assembler.update(topic, topic, stamp, 0.0)
    assert not assembler.update("objects", "objects", 100, 0.0)
    assert not assembler.ready(5.0)
    assert assembler.update("joints", "joints", 100, 5.0)


def test_caught_up() -> None:
    assembler = Assembler()
    assert not assembler.caught_up(0)
    feed(assembler, 100, 1.0)
    assert assembler.caught_up(100) and assembler.caught_up(50) and not assembler.caught_up(101)
    with pytest.raises(ValueError, match="unknown topic"):
        assembler.update("camera", None, 0, 0.0)
