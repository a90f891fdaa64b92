"""Check before acting, on the real Drake twin: travel that clears obstacles, refused direct paths,
and bystanders named when a task moved them (the issue's sequence: the demo's teaching step,
then the README's first example)."""

from __future__ import annotations

import math
import time

import pytest

from instructo import Session, TaskFailedError
from instructo.kg.records import ObservationRecord


@pytest.fixture
def session(tmp_path, twin):
    with Session(data_dir=tmp_path, robot=twin) as s:
        yield s


def positions(twin) -> dict[str, tuple[float, float, float]]:
    return {o.name: o.pose.translation for o in twin.observe().objects}


def teach_align_brick(session: Session) -> None:
    """The demo's teaching step: yellow moved 10 cm to the right of red (next to it)."""
    assert session.pickup_brick("yellow", offset=3).ok
    assert session.move_by_object("red", translation=[0, -10, 8]).ok
    assert session.drop_brick(offset=3).ok


def test_the_readme_example_after_the_teaching_step_clears_yellow_and_moves_no_other_brick(session, twin):
    teach_align_brick(session)
    before = positions(twin)
    assert session.pickup_brick("red", offset=3).ok
    moved = session.move_by_object("blue", translation=[0, 0, 8])
    assert moved.ok and moved.warnings == (), moved
    check = moved.steps[-1]["clearance"]
    assert "yellow" in check["avoided"]  # the direct path was blocked; it went over
    assert check["travel_z_m"] >= 0.10 + 0.02 + 0.05  # yellow's top + margin + the held brick below the tip
    dropped = session.drop_brick(offset=3)
    assert dropped.ok and dropped.warnings == (), dropped
    after = positions(twin)
    for name in before:
        if name != "red":
            assert math.dist(before[name], after[name]) < 0.005, name
    red, blue = after["red"], after["blue"]
    assert math.hypot(red[0] - blue[0], red[1] - blue[1]) < 0.01
    assert red[2] == pytest.approx(0.075, abs=0.003)  # on top of blue


def test_the_same_move_direct_is_refused_naming_yellow_and_nothing_moves(session, twin):
    teach_align_brick(session)
    assert session.pickup_brick("red", offset=3).ok
    twin.wait_until_idle(30)
    before, tip = positions(twin), twin.observe().tip
    refused = session.move_by_object("blue", translation=[0, 0, 8], travel="direct")
    assert refused.status == "failed"
    assert "the held red brick would hit yellow" in refused.reason and "cm into the move" in refused.reason
    assert refused.signature == "move_by_object('blue', translation=[0, 0, 8], travel='direct')"
    after = twin.observe()
    assert after.tip.distance_to(tip) < 1e-4
    for name, position in before.items():
        assert math.dist(position, after.object(name).pose.translation) < 1e-4, name
    task = session.local.store.task_by_seq(refused.seq)
    assert task.params["travel"] == "direct"


def test_a_bystander_pushed_by_a_task_is_named_in_its_warnings_and_strict_fails_it(session, twin):
    """The graph believes yellow is elsewhere (a brick put in the way after the scene was last
    seen): the check passes, the held red brick drags yellow, and the task says so."""
    assert session.pickup_brick("red", offset=3).ok
    twin.wait_until_idle(30)
    time.sleep(0.6)  # the controller flushes the last observations (every 0.5 s)
    session.local.controller.cycle()
    store = session.local.store
    stale = store.observations.latest()["yellow"]
    store.observations.write(
        [ObservationRecord("yellow", time.time(), stale.robot_time, (0.30, 0.45, 0.05), stale.orientation, held=False)]
    )
    yellow = twin.observe().object("yellow").pose.translation
    with pytest.raises(TaskFailedError, match="yellow moved"):  # strict: a task with warnings fails
        session.move_hand(translation=[-17, 0, 0], strict=True)  # red's path runs through yellow at (0.38, 0.20)
    (task,) = store.last_tasks(1)
    pushed = session.result(task.seq)
    assert pushed.ok, pushed.reason  # pushing a brick takes far less than the contact limits
    moved = math.dist(yellow, twin.observe().object("yellow").pose.translation)
    assert moved > 0.005
    assert pushed.warnings == (f"yellow moved {moved * 100:.1f} cm during this task",)
    assert "warning: yellow moved" in str(pushed)
    assert task.warnings == pushed.warnings  # on the Tasked event
    rows = store.cypher("MATCH (t:Tasked {seq: $s}) RETURN t.warnings", {"s": pushed.seq}).rows
    assert rows[0][0] == list(pushed.warnings)
    shown = session.show_last_n_tasks(2)
    assert "warnings" in shown.columns and shown[-1]["warnings"] == pushed.warnings[0]
