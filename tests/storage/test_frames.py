"""The frame bound: the newest frames kept, the oldest deleted, and the graph told which."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from instructo import Session, ValidationError
from instructo.robot.twin import DrakeTwin
from instructo.storage import FrameBound, prune

from ..fakes import FakeRobot
from ..server.running import ThreadService


def frames(folder: Path, sizes: list[int]) -> list[Path]:
    """Frames task-000001.png, ... of these sizes, each a second newer than the one before."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, size in enumerate(sizes, start=1):
        path = folder / f"task-{i:06d}.png"
        path.write_bytes(b"x" * size)
        os.utime(path, ns=(i * 1_000_000_000, i * 1_000_000_000))
        paths.append(path)
    return paths


def test_keeps_the_newest_by_count_and_returns_the_deleted_oldest_first(tmp_path: Path) -> None:
    paths = frames(tmp_path, [10] * 6)
    assert prune(tmp_path, FrameBound(max_count=4, max_bytes=None)) == paths[:2]
    assert sorted(tmp_path.iterdir()) == paths[2:]
    assert prune(tmp_path, FrameBound(max_count=4, max_bytes=None)) == []


def test_keeps_the_newest_by_total_size_and_always_the_newest_one(tmp_path: Path) -> None:
    paths = frames(tmp_path, [50, 10, 30, 30])
    assert prune(tmp_path, FrameBound(max_count=None, max_bytes=65)) == paths[:2]  # 10 would fit, but is older
    assert prune(tmp_path, FrameBound(max_count=None, max_bytes=5)) == [paths[2]]
    assert list(tmp_path.iterdir()) == [paths[3]]


def test_other_files_and_a_missing_folder_are_left_alone(tmp_path: Path) -> None:
    frames(tmp_path, [1, 1, 1])
    (tmp_path / "task-000009.12.part").write_bytes(b"partial download")
    assert len(prune(tmp_path, FrameBound(max_count=1))) == 2
    assert (tmp_path / "task-000009.12.part").exists()
    assert prune(tmp_path / "absent", FrameBound(max_count=1)) == []


@settings(max_examples=60, deadline=None)
@given(sizes=st.lists(st.integers(1, 100), max_size=12), count=st.integers(1, 8), limit=st.integers(1, 400))
def test_what_stays_is_the_newest_that_fits(
    tmp_path_factory: pytest.TempPathFactory, sizes: list[int], count: int, limit: int
) -> None:
    folder = tmp_path_factory.mktemp("frames")
    paths = frames(folder, sizes)
    deleted = prune(folder, FrameBound(max_count=count, max_bytes=limit))
    kept = paths[len(deleted) :]
    assert deleted == paths[: len(deleted)]  # a prefix: the oldest
    assert sorted(folder.iterdir()) == kept
    if paths:
        assert kept, "the newest frame is always kept"
        assert len(kept) == 1 or (len(kept) <= count and sum(p.stat().st_size for p in kept) <= limit)
        if deleted:  # and no older frame would have fitted too
            assert len(kept) + 1 > count or sum(sizes[-len(kept) - 1 :]) > limit


def test_the_bound_from_the_environment() -> None:
    assert FrameBound.from_env({}) == FrameBound(500, 200_000_000)
    assert FrameBound.from_env({"INSTRUCTO_MAX_FRAMES": "20", "INSTRUCTO_MAX_FRAME_MB": "1.5"}) == FrameBound(
        20, 1_500_000
    )
    assert FrameBound.from_env({"INSTRUCTO_MAX_FRAMES": "none", "INSTRUCTO_MAX_FRAME_MB": "0"}) == FrameBound(
        None, None
    )
    with pytest.raises(ValidationError, match="INSTRUCTO_MAX_FRAMES must be a positive number"):
        FrameBound.from_env({"INSTRUCTO_MAX_FRAMES": "-3"})
    with pytest.raises(ValidationError, match="max_count must be a whole number >= 1 or None, got 0"):
        FrameBound(max_count=0)


@pytest.mark.slow
def test_a_data_folder_past_the_bound_keeps_the_newest_frames_and_a_consistent_graph(
    tmp_path: Path, twin: DrakeTwin
) -> None:
    with Session(data_dir=tmp_path, robot=twin, frame_bound=FrameBound(max_count=3), echo=False) as session:
        results = [session.move_hand(translation=[0, 0, dz]) for dz in (2, 2, -2, -2, 2)]
        assert all(r.ok for r in results), [str(r) for r in results]
        kept = sorted(p.name for p in session.local.frames_dir.iterdir())
        assert kept == [f"task-{r.seq:06d}.png" for r in results[-3:]]
        for old in results[:2]:
            again = session.result(old.seq)
            assert again.frame is None and again.status == "succeeded"
            assert again.details["frame_pruned"].endswith("+00:00")
        for new in results[-3:]:
            again = session.result(new.seq)
            assert again.frame is not None and again.frame.is_file() and "frame_pruned" not in again.details
        query = "MATCH (t:Tasked) WHERE t.frame_pruned IS NOT NULL RETURN t.seq ORDER BY t.seq"
        pruned = session.local.store.cypher(query)
        assert [row[0] for row in pruned.rows] == [r.seq for r in results[:2]]


def test_the_service_says_a_pruned_frame_was_pruned(tmp_path: Path) -> None:
    robot = FakeRobot({"red": (0.55, 0.2, 0.025)}, ticks=2)
    with (
        Session(data_dir=tmp_path, robot=robot, frame_bound=FrameBound(max_count=1), echo=False) as session,
        ThreadService(session) as service,
        service.client() as api,
    ):
        first, second = (session.move_hand(translation=[0, 0, dz]) for dz in (1, -1))
        gone = api.get(f"/api/tasks/{first.seq}/frame")
        assert gone.status_code == 404 and "camera frame was pruned at" in gone.json()["message"]
        task = api.get(f"/api/tasks/{first.seq}").json()
        assert task["frame_url"] is None and task["details"]["frame_pruned"].endswith("+00:00")
        assert api.get(f"/api/tasks/{second.seq}/frame").status_code == 200
