"""English on the real Drake twin: the heights the translator computes from the graph really
stack a brick on another, and really set a tall brick down beside a short one."""

from __future__ import annotations

import math

import pytest

from instructo import Session


@pytest.fixture
def session(tmp_path, twin, default_is_shared):
    with Session(data_dir=tmp_path, robot=twin) as s:
        yield s


def test_put_the_red_brick_on_the_blue_one(session: Session):
    results = session.say("pick up the red brick and put it on the blue one")
    assert [r.ok for r in results] == [True, True, True], [r.reason for r in results]
    objects = session.state()["objects"]
    red, blue = objects["red"]["centroid"], objects["blue"]["centroid"]
    assert math.hypot(red[0] - blue[0], red[1] - blue[1]) < 0.01
    assert red[2] == pytest.approx(0.075, abs=0.003)  # on top of a 5 cm brick


def test_the_align_brick_move_in_english(session: Session):
    calls = session.translate("put the yellow brick 10 cm to the right of the red brick")
    assert calls[1] == "move_by_object('red', translation=[0, -10, 8])"  # 10 cm tall, beside a 5 cm brick
    results = session.say("put the yellow brick 10 cm to the right of the red brick")
    assert all(r.ok for r in results), [r.reason for r in results]
    objects = session.state()["objects"]
    yellow, red = objects["yellow"]["centroid"], objects["red"]["centroid"]
    assert yellow[0] == pytest.approx(red[0], abs=0.01) and yellow[1] == pytest.approx(red[1] - 0.10, abs=0.01)
    assert yellow[2] == pytest.approx(0.05, abs=0.003)  # standing on the table
