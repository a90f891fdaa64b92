"""achieve(goal) on the real Drake twin: a plan over the built-in and the learned skills, run task by
task, refused before anything moves, and planned again when the vacuum lets go mid-plan."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from instructo import Session, ValidationError
from instructo.robot.twin import DrakeTwin, Faults, TwinConfig

pytestmark = pytest.mark.slow
PLACE_MM = 5.0


def stacked(state: dict, top: str, below: str) -> float:
    """mm between ``top``'s centre and the top of ``below``'s, horizontally."""
    a, b = state["objects"][top]["centroid"], state["objects"][below]["centroid"]
    return math.dist(a[:2], b[:2]) * 1000


def test_after_teaching_red_on_blue_the_tower_is_built_in_the_right_order(tmp_path: Path, twin):
    with Session(data_dir=tmp_path, robot=twin, echo=False) as session:
        for taught in (
            session.pickup_brick("red", offset=3),
            session.move_by_object("blue", translation=[0, 0, 8]),
            session.drop_brick(offset=3),
        ):
            assert taught.ok, taught.reason
        saved = session.save_last_n_tasks("PileBrickOnBrick", 3)
        assert saved.ok
        learned = next(row for row in session.skills() if row["name"] == "PileBrickOnBrick")
        assert "on(red, blue)" in learned["model"]  # what the teaching gave
        done = session.achieve("green on yellow, red on green")
        assert done.ok, done.reason
        assert "PileBrickOnBrick(green, yellow)" in done.reason  # the learned skill, where it applies
        state = session.state()
        assert stacked(state, "green", "yellow") < PLACE_MM and stacked(state, "red", "green") < PLACE_MM
        facts = {row["fact"] for row in session.facts()}
        assert {"on(green, yellow)", "on(red, green)", "clear(red)", "hand_empty"} <= facts
        planned = session.local.store.cypher(
            "MATCH (p:Tasked {element_id: $id})-[r:PLANNED]->(t:Tasked) RETURN t.signature ORDER BY r.order",
            {"id": done.element_id},
        ).rows
        assert planned[0][0].startswith("do_skill_from_library('PileBrickOnBrick'") and len(planned) >= 3


def test_a_goal_that_needs_an_object_cleared_first_clears_it(tmp_path: Path, twin):
    with Session(data_dir=tmp_path, robot=twin, echo=False) as session:
        assert session.achieve("red on blue").ok
        done = session.achieve("blue on green")  # red must leave blue first
        assert done.ok, done.reason
        facts = {row["fact"] for row in session.facts()}
        assert "on(blue, green)" in facts and "on(red, blue)" not in facts
        assert stacked(session.state(), "blue", "green") < PLACE_MM


def test_a_contradictory_or_unknown_goal_is_refused_naming_the_facts_and_nothing_moves(tmp_path: Path, twin):
    with Session(data_dir=tmp_path, robot=twin, echo=False) as session:
        before, tip = session.local.store.count_tasks(), session.state()["robot"]["tip_translation"]
        with pytest.raises(ValidationError, match=r"on\(red, blue\).*on\(blue, red\)|on\(blue, red\).*on\(red, blue\)"):
            session.achieve("red on blue, blue on red")
        with pytest.raises(ValidationError, match="unknown object 'pink'"):
            session.achieve("pink on blue")
        assert session.local.store.count_tasks() == before
        assert session.state()["robot"]["tip_translation"] == tip


def test_when_the_vacuum_lets_go_during_the_second_task_the_plan_recovers(tmp_path: Path):
    twin = DrakeTwin(TwinConfig(faults=Faults(vacuum_release_after=1.5, vacuum_release_on_grasp=1, seed=3)))
    try:
        with Session(data_dir=tmp_path, robot=twin, echo=False) as session:
            done = session.achieve("red on blue")  # pickup red, then the carry (the second task): red falls
            assert done.ok, done.reason
            assert "planning again: step stack(red, blue) failed at move_by_object('blue'" in done.reason
            assert "injected" in done.reason and "plan 2:" in done.reason
            assert [f.kind for f in twin.injected_faults()][:1] == ["vacuum"]
            assert stacked(session.state(), "red", "blue") < PLACE_MM
    finally:
        twin.close()


def test_english_goals_plan_and_run(tmp_path: Path, twin, capsys: pytest.CaptureFixture[str]):
    with Session(data_dir=tmp_path, robot=twin) as session:
        assert session.translate("stack red on blue on yellow") == ["achieve('red on blue on yellow')"]
        every = session.translate("put every short brick on the tall brick behind it")
        assert every == ["achieve('red on yellow, green on orange, blue on purple')"]  # row by row
        (tower,) = session.say("stack red on blue on yellow")
        assert tower.ok, tower.reason
        out = capsys.readouterr().out
        assert ">>> achieve('red on blue on yellow')" in out and "plan 1:" in out  # the plan, shown before it runs
        state = session.state()
        assert stacked(state, "red", "blue") < PLACE_MM and stacked(state, "blue", "yellow") < PLACE_MM


def test_every_short_brick_goes_on_the_tall_brick_behind_it(tmp_path: Path, twin):
    with Session(data_dir=tmp_path, robot=twin, echo=False) as session:
        (done,) = session.say("put every short brick on the tall brick behind it")
        assert done.ok, done.reason
        state = session.state()
        for short, tall in (("red", "yellow"), ("green", "orange"), ("blue", "purple")):
            assert stacked(state, short, tall) < PLACE_MM, (short, tall)
