"""What is the remote backend's own: connecting, the frame cache, the token, the bare functions.

The commands themselves run in one suite on both backends: tests/api/test_session.py."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import instructo
import instructo.remote as remote
from instructo import Session, TaskResult, ValidationError
from instructo.api.http import HttpBackend
from instructo.errors import ServiceError
from instructo.storage import FrameBound

from .fakes import FakeRobot
from .server.running import ThreadService

OBJECTS = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025)}


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ThreadService]:
    with (
        Session(data_dir=tmp_path_factory.mktemp("remote"), robot=FakeRobot(OBJECTS, ticks=1), echo=False) as session,
        ThreadService(session) as running,
    ):
        yield running


@pytest.fixture
def robot(service: ThreadService, tmp_path: Path) -> Iterator[Session]:
    with instructo.connect(service.url, service.token, cache_dir=tmp_path / "frames") as session:
        yield session


def test_connect_gives_a_session_whose_frames_are_cached_here(robot: Session, tmp_path: Path):
    assert isinstance(robot, Session) and isinstance(robot.backend, HttpBackend)
    result = robot.pickup_brick("red", offset=3)
    assert isinstance(result, TaskResult) and result.ok, result
    assert result.signature == "pickup_brick('red', offset=3)"
    assert result.frame is not None and result.frame.parent == tmp_path / "frames" and result.frame.exists()
    assert result.image().shape == (4, 4, 3)
    assert [s["name"] for s in result.steps][-1] == "Move up"
    assert robot.result(result.seq) == result  # the same record, the same cached frame
    dropped = robot.drop_brick(orientation=np.array([0, 0, 0]), offset=np.float64(3))  # NumPy arguments too
    assert dropped.ok and dropped.signature == "drop_brick(offset=3.0)"


def test_the_frame_cache_keeps_the_newest_frames_only(robot: Session, tmp_path: Path):
    backend = robot.backend
    assert isinstance(backend, HttpBackend)
    assert backend.frame_bound == FrameBound.from_env()  # 500 frames, 200 MB unless the environment says
    backend.frame_bound = FrameBound(max_count=2)
    results = [robot.move_hand(translation=[0, 0, dz]) for dz in (1, 1, -1)]
    assert all(r.ok and r.frame is not None for r in results)
    assert sorted((tmp_path / "frames").iterdir()) == [r.frame for r in results[1:]]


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
    assert remote.__all__ == instructo.__all__
    assert all(hasattr(remote, name) for name in remote.__all__)
    assert "connect" in instructo.__all__ and instructo.connect is remote.connect
    assert all(hasattr(instructo, n) for n in instructo.__all__)
    assert len(set(instructo.__all__)) == len(instructo.__all__)
    assert set(instructo.__all__) >= set(instructo.api.COMMANDS) | {"translate", "say", "Session", "connect"}


