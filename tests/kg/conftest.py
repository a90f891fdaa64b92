from __future__ import annotations

import pytest

from instructo.kg import AgentRecord, GraphStore, SkillKind, SkillRecord

from .factories import PICKUP, brick


@pytest.fixture
def scene(store: GraphStore) -> GraphStore:
    """A store holding a robot, three bricks, the base skills and one composite skill."""
    store.add_agent(AgentRecord("panda", joint_names=tuple(f"panda_joint{i}" for i in range(1, 8))))
    for name in ("red", "green", "blue"):
        store.add_object(brick(f"brick_{name}", name))
    for base in ("Cartesian", "Gripper", "Perception"):
        store.add_skill(SkillRecord(base, SkillKind.BASE, f"{base}(goal)"))
    store.add_skill(SkillRecord("show_last_n_tasks", SkillKind.META, "show_last_n_tasks(n)"))
    store.add_skill(PICKUP)
    return store
