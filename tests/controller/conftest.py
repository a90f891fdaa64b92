"""A graph with the robot, one brick and the built-in library, for the controller's tests."""

from __future__ import annotations

import pytest

from instructo.api.commands import BUILT_IN_SKILLS
from instructo.kg import AgentRecord, GraphStore, ObjectRecord
from instructo.skills.library import ensure_library


@pytest.fixture
def graph(store: GraphStore) -> GraphStore:
    store.add_agent(AgentRecord("panda"))
    store.add_object(ObjectRecord("red", "red", (0.04, 0.04, 0.05)))
    ensure_library(store, BUILT_IN_SKILLS)
    return store
