"""The observation fan-out the twin and Ros2Robot share: order, unsubscribe, a failing subscriber."""

from __future__ import annotations

import logging
import threading

import pytest

from instructo.geometry import Pose
from instructo.robot.fanout import ObservationFanOut
from instructo.robot.interface import Observation


def observation(time: float) -> Observation:
    return Observation(time, 0.0, Pose((0.0, 0.0, 0.0)), (), suction=False, held_object=None)


def test_every_subscriber_gets_every_observation_in_order_on_the_delivery_thread(
    caplog: pytest.LogCaptureFixture,
) -> None:
    fanout = ObservationFanOut("test-fanout")
    got: list[tuple[str, float, str]] = []

    def failing(_obs: Observation) -> None:
        raise RuntimeError("a subscriber's bug")

    fanout.subscribe(failing)
    fanout.subscribe(lambda obs: got.append(("a", obs.time, threading.current_thread().name)))
    unsubscribe = fanout.subscribe(lambda obs: got.append(("b", obs.time, threading.current_thread().name)))
    fanout.start()
    with caplog.at_level(logging.ERROR):
        for t in (1.0, 2.0):
            fanout.publish(observation(t))
        fanout.close()  # delivers what is queued first
    assert got == [(who, t, "test-fanout") for t in (1.0, 2.0) for who in "ab"]
    assert caplog.text.count("an observation subscriber failed") == 2
    unsubscribe()


def test_unsubscribed_callbacks_get_nothing_more() -> None:
    fanout = ObservationFanOut("test-fanout")
    got: list[float] = []
    unsubscribe = fanout.subscribe(lambda obs: got.append(obs.time))
    unsubscribe()
    unsubscribe()  # twice is harmless
    fanout.start()
    fanout.publish(observation(1.0))
    fanout.close()
    assert got == []


def test_closing_a_fan_out_that_never_started() -> None:
    ObservationFanOut("test-fanout").close()
