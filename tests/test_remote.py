"""The remote client: the same commands, arguments, return types and errors as a local Session.

These run against a real service (HTTP, graph) on the kinematic fake robot; the same client on
the Drake twin: tests/server/test_service.py."""

from __future__ import annotations

import inspect
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import instructo
import instructo.remote as remote
from instructo import Session, TaskFailedError, TaskResult, ValidationError
from instructo.api.results import Table
from instructo.errors import ServiceError
from instructo.remote import RemoteSession
from instructo.storage import FrameBound

from .fakes import FakeRobot
from .server.running import ThreadService

OBJECTS = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025)}
COMMANDS = [
    "pickup_brick",
    "drop_brick",
    "move_hand",
    "move_by_object",
    "do_skill_from_library",
    "save_last_n_tasks",
    "show_last_n_tasks",
    "stop",
    "undo",
    "execute",
    "translate",
    "say",
    "submit",
    "skills",
    "state",
    "result",
    "wait",
    "tree",
    "close",
]


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ThreadService]:
    with (
        Session(data_dir=tmp_path_factory.mktemp("remote"), robot=FakeRobot(OBJECTS, ticks=1), echo=False) as session,
        ThreadService(session) as running,
    ):
        yield running


@pytest.fixture
def robot(service: ThreadService, tmp_path: Path) -> Iterator[RemoteSession]:
    with instructo.connect(service.url, service.token, cache_dir=tmp_path / "frames") as session:
        yield session


@pytest.mark.parametrize("name", COMMANDS)
def test_the_remote_session_has_the_local_commands_with_the_same_signatures(name: str):
    local, there = inspect.signature(getattr(Session, name)), inspect.signature(getattr(RemoteSession, name))
    assert there == local
    if name not in ("close", "tree"):  # those two do say where things happen
        assert inspect.getdoc(getattr(RemoteSession, name)) == inspect.getdoc(getattr(Session, name))
    assert isinstance(RemoteSession.meshcat_url, property)


def test_results_are_task_results_with_a_local_frame(robot: RemoteSession, tmp_path: Path):
    result = robot.pickup_brick("red", offset=3)
    assert isinstance(result, TaskResult) and result.ok, result
    assert result.signature == "pickup_brick('red', offset=3)"
    assert result.frame is not None and result.frame.parent == tmp_path / "frames" and result.frame.exists()
    assert result.image().shape == (4, 4, 3)
    assert [s["name"] for s in result.steps][-1] == "Move up"
    assert robot.result(result.seq) == result  # the same record, the same cached frame
    dropped = robot.drop_brick(orientation=np.array([0, 0, 0]), offset=np.float64(3))  # NumPy arguments too
    assert dropped.ok and dropped.signature == "drop_brick(offset=3.0)"


def test_the_frame_cache_keeps_the_newest_frames_only(robot: RemoteSession, tmp_path: Path):
    assert robot.frame_bound == FrameBound.from_env()  # 500 frames, 200 MB unless the environment says
    robot.frame_bound = FrameBound(max_count=2)
    results = [robot.move_hand(translation=[0, 0, dz]) for dz in (1, 1, -1)]
    assert all(r.ok and r.frame is not None for r in results)
    assert sorted((tmp_path / "frames").iterdir()) == [r.frame for r in results[1:]]


def test_tables_state_tree_and_text(robot: RemoteSession, capsys: pytest.CaptureFixture[str]):
    robot.move_hand(translation=[0, 0, 5])
    table = robot.show_last_n_tasks(2)
    assert isinstance(table, Table) and table.columns[:3] == ["seq", "time", "signature"]
    assert "move_hand(translation=[0, 0, 5])" in capsys.readouterr().out
    assert "pickup_brick" in [row["name"] for row in robot.skills()]
    assert set(robot.state()) == {"robot", "objects"}
    assert robot.tree().startswith("[o] Task controller")
    results = robot.execute("move_hand(translation=[0, 0, -5]); state()")
    assert isinstance(results[0], TaskResult) and results[0].ok and isinstance(results[1], dict)
    assert robot.meshcat_url is None and robot.agent == "panda"


def test_errors_are_the_local_errors_with_the_local_messages(robot: RemoteSession, service: ThreadService):
    local = service.session
    for call in [
        lambda s: s.pickup_brick("pink"),
        lambda s: s.pickup_brick("red", offset=99),
        lambda s: s.move_hand(translation=[0, 0]),
        lambda s: s.do_skill_from_library("Ghost", {}),
        lambda s: s.execute("import os"),
        lambda s: s.submit("pickup_brick", {"obj": "red", "speed": 2}),
    ]:
        with pytest.raises(ValidationError) as here:
            call(local)
        with pytest.raises(ValidationError) as there:
            call(robot)
        assert str(there.value) == str(here.value)


def test_strict_raises_and_wait_false_queues(robot: RemoteSession, service: ThreadService):
    fake = service.session.robot
    assert isinstance(fake, FakeRobot)
    fake.graspable.clear()
    try:
        failed = robot.pickup_brick("red")
        assert failed.status == "failed" and "nothing to grasp" in failed.reason
        with pytest.raises(TaskFailedError, match="nothing to grasp"):
            robot.pickup_brick("red", strict=True)
    finally:
        fake.graspable.update(OBJECTS)
    queued = robot.move_hand(translation=[0, 0, 1], wait=False)
    assert queued.status in ("queued", "running", "succeeded")
    assert robot.wait(queued, timeout=10).ok


def test_a_retried_submit_with_the_same_request_id_queues_one_task(robot: RemoteSession, service: ThreadService):
    before = service.session.store.count_tasks()
    first = robot.submit("move_hand", {"translation": [0, 0, 1]}, request_id="retry-me-1")
    again = robot.submit("move_hand", {"translation": [0, 0, 1]}, request_id="retry-me-1")
    assert again.seq == first.seq and service.session.store.count_tasks() == before + 1


def test_a_wrong_token_or_no_service_is_a_plain_service_error(service: ThreadService):
    with pytest.raises(ServiceError, match="refused the token"):
        instructo.connect(service.url, "not-the-token-at-all")
    with pytest.raises(ServiceError, match=r"cannot reach the instructo service at http://127\.0\.0\.1:9"):
        instructo.connect("http://127.0.0.1:9", "whatever-token-123456", timeout=0.5)
    with pytest.raises(ValidationError, match="must look like http://host:port"):
        instructo.connect("ftp://robot", "x")


def test_the_bare_functions_use_instructo_url_and_token(service: ThreadService, tmp_path: Path):
    script = (
        "from instructo.remote import *\n"
        "r = move_hand(translation=[0, 0, 2])\n"
        "print(type(r).__name__, r.status, r.frame is not None)\n"
        "print(sorted(state()))\n"
    )
    env = {"INSTRUCTO_URL": service.url, "INSTRUCTO_TOKEN": service.token, "INSTRUCTO_CACHE": str(tmp_path), "PATH": ""}
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == ["TaskResult succeeded True", "['objects', 'robot']"]
    assert list((tmp_path / "remote-frames").glob("*/task-*.png"))


def test_the_bare_functions_say_what_to_set(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.delenv("INSTRUCTO_URL", raising=False)
    remote.close_default_remote()
    with pytest.raises(ServiceError, match="set INSTRUCTO_URL and INSTRUCTO_TOKEN"):
        remote.move_hand()


def test_the_exports_are_exactly_the_intended_ones():
    assert set(remote.__all__) == set(instructo.__all__) - {"Session"} | {"RemoteSession"}
    assert all(hasattr(remote, name) for name in remote.__all__)
    assert "connect" in instructo.__all__ and instructo.connect is remote.connect
    assert sorted(instructo.__all__) == instructo.__all__ and all(hasattr(instructo, n) for n in instructo.__all__)


def test_english_is_translated_by_the_service_and_said(robot: RemoteSession, capsys: pytest.CaptureFixture[str]):
    calls = robot.translate("move the hand up 2 cm")
    assert calls == ["move_hand(translation=[0, 0, 2])"]
    unclear = robot.translate("pick up the pink brick")
    assert unclear == [] and "pink" in unclear.reason
    results = robot.say("move the hand down 2 cm")
    assert [r.signature for r in results] == ["move_hand(translation=[0, 0, -2])"] and results[0].ok
    assert ">>> move_hand(translation=[0, 0, -2])" in capsys.readouterr().out
