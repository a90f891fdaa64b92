"""One real twin per test session; every test starts from the same snapshot of it."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from instructo.robot.twin import DrakeTwin, TwinConfig, TwinSnapshot


@pytest.fixture(scope="session")
def session_twin() -> Iterator[tuple[DrakeTwin, TwinSnapshot]]:
    twin = DrakeTwin(TwinConfig())
    try:
        yield twin, twin.snapshot()
    finally:
        twin.close()


@pytest.fixture
def twin(session_twin: tuple[DrakeTwin, TwinSnapshot]) -> DrakeTwin:
    """The session's twin, back at the start: arm at home, bricks where the scene puts them."""
    twin, start = session_twin
    twin.stop()
    twin.restore(start)
    return twin
