"""The task controller on the real Drake twin and the real graph."""

from __future__ import annotations

import contextlib
import math
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import pytest

from instructo import Session
from instructo.api import commands
from instructo.api.catalog import ObjectCatalog
from instructo.api.commands import BUILT_IN_SKILLS
from instructo.controller.loop import TaskController
from instructo.kg import GraphStore, SkillKind, SkillNode, SkillRecord, TaskRequest, TaskStatus
from instructo.kg.records import AgentRecord, ObjectRecord
from instructo.skills.library import ensure_library

from ..server.running import stop_graph_server

CONTROLLER_PROCESS = Path(__file__).with_name("controller_process.py")


def step(name: str, base: str, **data) -> SkillNode:
    return SkillNode("step", name, base, data)


LIFT_RED = SkillRecord(
    "LiftRed",
    SkillKind.CUSTOM,
    "LiftRed()",
    roles=("red",),
    children=(
        step("Locate", "Perception", object="red"),
        step("Above", "Cartesian", target={"frame": "object", "object": "red", "offset": [0, 0, 0.04]}),
        step("Suction on", "Gripper", suction=True),
        step(
            "Down",
            "Cartesian",
            target={"frame": "object", "object": "red", "offset": [0, 0, 0]},
            speed=0.03,
            stop_on_grasp=True,
        ),
        step("Grasp", "Gripper", suction=True, wait_for_grasp=True),
        SkillNode("condition", "Holding?", data={"check": "holding"}),
        step("Lift", "Cartesian", target={"frame": "tip", "translation": [0, 0, 0.10]}),
    ),
)


@pytest.fixture
def graph(store: GraphStore, twin) -> GraphStore:
    tip = twin.observe().tip
    store.register_scene(
        AgentRecord(twin.agent.name, twin.agent.joint_names, tip.translation, tip.orientation),
        [ObjectRecord(o.name, o.color, o.size, o.centroid, o.affordances, o.mesh, o.mass) for o in twin.objects()],
    )
    ensure_library(store, BUILT_IN_SKILLS)
    return store


@pytest.fixture
def controller(graph: GraphStore, twin, tmp_path: Path):
    running = TaskController(graph, twin, agent="panda", frames_dir=tmp_path / "frames").start()
    yield running
    running.close()


def wait_for(store: GraphStore, element_id: int, statuses, timeout: float = 120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        task = store.task(element_id)
        if task.status in statuses:
            return task
        time.sleep(0.01)
    raise AssertionError(f"task {element_id} stayed {store.task(element_id).status}")


NO_OBJECTS = SimpleNamespace(catalog=ObjectCatalog([]), library={})  # move_hand names none
DONE = (TaskStatus.SUCCEEDED, TaskStatus.FAILED, TaskStatus.STOPPED)


def move_hand(**arguments) -> TaskRequest:
    """The Tasked event the API writes for move_hand (cm at the API, m in the graph)."""
    instruction = commands.command("move_hand").instruction(NO_OBJECTS, arguments)
    return TaskRequest(instruction.skill, instruction.signature, "panda", instruction.params)


def test_a_custom_skill_of_base_skills_runs_and_the_graph_holds_every_event(graph, controller, twin):
    graph.add_skill(LIFT_RED)
    red_before = twin.observe().object("red").pose
    task = graph.insert_task(
        TaskRequest("LiftRed", "do_skill_from_library('LiftRed', {})", "panda", {}, (("red", "red"),))
    )
    done = wait_for(graph, task.element_id, DONE)
    assert done.status is TaskStatus.SUCCEEDED, done.reason
    assert done.started is not None and done.finished > done.started
    assert [s["name"] for s in done.result["steps"]] == ["Locate", "Above", "Suction on", "Down", "Grasp", "Lift"]
    assert done.result["frame"].endswith(".png")
    red = twin.observe().object("red")
    assert red.held and red.pose.translation[2] - red_before.translation[2] == pytest.approx(0.10, abs=0.003)
    # observations reached the graph, chained per entity, the latest showing the brick held
    assert graph.observations.count() > 0
    assert graph.observations.latest()["red"].held is True
    # the per-tick log shows each base skill selected, in order
    selected = [r.selected.split()[0] for r in controller.tick_log if r.task_seq == task.seq and r.selected]
    order = list(dict.fromkeys(s for s in selected if s in ("Perception", "Cartesian", "Gripper")))
    assert order == ["Perception", "Cartesian", "Gripper"]


def test_stop_interrupts_a_move_within_a_tick_and_the_arm_holds_still(graph, controller, twin):
    move = graph.insert_task(move_hand(translation=[0, 30, 0]))
    wait_for(graph, move.element_id, (TaskStatus.RUNNING,))
    time.sleep(0.2)  # into the move: 3 s of robot time, under a second here
    stop = graph.insert_task(TaskRequest("stop", "stop()", "panda"))
    stopped_at = time.monotonic()
    stopped = wait_for(graph, move.element_id, DONE, timeout=10)
    latency = time.monotonic() - stopped_at
    # generous: the record lands after the end frame's render, slow on a loaded machine (bench/controller.py times it)
    assert stopped.status is TaskStatus.STOPPED and latency < 2.0
    assert wait_for(graph, stop.element_id, DONE).status is TaskStatus.SUCCEEDED
    held = twin.observe().tip
    time.sleep(0.5)
    assert twin.observe().tip.distance_to(held) < 0.001
    assert held.translation[1] < 0.25  # it did not finish the move
    after = graph.insert_task(move_hand(translation=[0, 0, 2]))
    assert wait_for(graph, after.element_id, DONE).status is TaskStatus.SUCCEEDED


@contextlib.contextmanager
def controller_process(data_dir: Path, *arguments: str) -> Iterator[subprocess.Popen[str]]:
    """A controller with its twin in a process of its own, ready; killed and its graph server
    stopped at the end (a killed controller's graph server outlives it, by design)."""
    process = subprocess.Popen(
        [sys.executable, str(CONTROLLER_PROCESS), str(data_dir), *arguments],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None and process.stdout.readline().strip() == "ready", process.communicate()
        yield process
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
        stop_graph_server(data_dir)


def test_a_controller_killed_mid_task_is_recovered_by_the_next(tmp_path: Path, twin):
    with controller_process(tmp_path) as process, Session(data_dir=tmp_path, robot=None) as client:
        long = client.move_hand(translation=[0, 30, 0], wait=False)
        waiting = client.move_hand(translation=[0, 0, 3], wait=False)
        wait_for(client.local.store, long.element_id, (TaskStatus.RUNNING,))
        process.send_signal(signal.SIGKILL)
        process.communicate()
        assert client.local.store.task(long.element_id).status is TaskStatus.RUNNING  # nobody finished it
        with Session(data_dir=tmp_path, robot=twin):  # a new controller on the same graph
            interrupted = client.local.store.task(long.element_id)
            assert interrupted.status is TaskStatus.FAILED
            assert interrupted.reason.startswith("interrupted: the controller stopped")
            assert client.wait(waiting).ok


def test_a_restarted_twin_resumes_the_world_the_graph_recorded(tmp_path: Path):
    """Killed while it carries red across the table, the controller's twin comes back with red in
    the vacuum where the graph last saw it; the queued drop then runs on that world."""
    with controller_process(tmp_path, "1.0") as process:  # in real time: a carry of seconds
        with Session(data_dir=tmp_path, robot=None) as client:
            store = client.local.store
            assert client.pickup_brick("red", offset=3).ok
            scene_red = store.observations.history("red", limit=1)[0].translation
            carry = client.move_hand(translation=[15, -15, 0], wait=False)  # forward, where the table is free
            drop = client.drop_brick(offset=3, wait=False)
            wait_for(store, carry.element_id, (TaskStatus.RUNNING,))
            lifted = store.observations.latest()["red"].translation
            deadline = time.monotonic() + 30
            while math.dist(store.observations.latest()["red"].translation[:2], lifted[:2]) < 0.03:
                assert time.monotonic() < deadline, "red never got on its way"
                time.sleep(0.02)
            process.send_signal(signal.SIGKILL)  # on its way: the graph has it 3 cm along
            process.communicate()
            recorded = store.observations.latest()
            assert recorded["panda"].held_object == "red" and recorded["red"].held
            with Session(data_dir=tmp_path, robot="twin") as restarted:
                assert restarted.local.resumed is not None
                assert store.task(carry.element_id).status is TaskStatus.FAILED  # interrupted
                assert client.wait(drop).ok  # it needed something held: red, as recorded
                red = restarted.state()["objects"]["red"]
        # red went down where the arm was when it died, on its way from the scene's place
        x, y = red["centroid"][0], red["centroid"][1]
        assert abs(x - recorded["red"].translation[0]) < 0.01 and abs(y - recorded["red"].translation[1]) < 0.01
        assert math.dist((x, y), scene_red[:2]) > 0.02
        assert red["centroid"][2] < 0.06 and not red["held"]  # on the table, released
        with Session(data_dir=tmp_path, robot="twin") as fresh:  # the last one closed: a fresh start ...
            again = fresh.state()["objects"]["red"]["centroid"]
            assert fresh.local.resumed is None and again[:2] == pytest.approx(scene_red[:2], abs=1e-3)
            sources = [r.source for r in fresh.local.store.observations.history("red", limit=100000)]
            assert "closed" in sources and sources.index("reset", sources.index("closed")) > 0  # ... recorded
        with Session(data_dir=tmp_path, robot="twin", world="resume") as resumed:  # asked for
            assert resumed.local.resumed is not None
