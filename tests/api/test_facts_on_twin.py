"""Facts and learned models on the real Drake twin and the real graph: red stacked on blue."""

from __future__ import annotations

import pytest

from instructo import Session
from instructo.skills.facts import Fact, facts_of


@pytest.fixture
def session(tmp_path, twin):
    with Session(data_dir=tmp_path, robot=twin) as s:
        yield s


def test_red_stacked_on_blue_gives_its_facts_and_a_learned_model(session: Session):
    store = session.local.store
    start = facts_of(store.objects(), store.observations.latest(), session.agent)
    assert {Fact("on_table", ("red",)), Fact("clear", ("blue",)), Fact("hand_empty")} <= start
    assert session.pickup_brick("red", offset=3).ok
    assert session.move_by_object("blue", translation=[0, 0, 8]).ok
    assert session.drop_brick(offset=3).ok
    facts = facts_of(store.objects(), store.observations.latest(), session.agent)
    assert {Fact("on", ("red", "blue")), Fact("clear", ("red",)), Fact("hand_empty")} <= facts
    assert Fact("clear", ("blue",)) not in facts and Fact("on_table", ("red",)) not in facts
    table = session.facts()
    assert {"on(red, blue)", "clear(red)", "hand_empty"} <= {row["fact"] for row in table}
    saved = session.save_last_n_tasks("PileBrickOnBrick", 3)
    assert saved.ok, saved.reason
    skill = store.skill("PileBrickOnBrick")
    assert skill is not None and skill.model is not None
    assert skill.model["add"] == ["on(red, blue)"]
    assert {"clear(red)", "hand_empty", "on_table(red)", "clear(blue)"} <= set(skill.model["pre"])
    assert {"clear(blue)", "on_table(red)"} <= set(skill.model["delete"])
    shown = {row["name"]: row["model"] for row in session.skills()}
    assert "gives on(red, blue)" in shown["PileBrickOnBrick"]
