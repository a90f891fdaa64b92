"""The skill-centric knowledge graph (SKG): records, the store interface, and how to open it."""

from instructo.kg.backend import Listener
from instructo.kg.connect import open_store
from instructo.kg.embedded import EmbeddedServer
from instructo.kg.records import (
    AgentRecord,
    ContextObject,
    NodeEvent,
    ObjectRecord,
    ObservationRecord,
    SkillKind,
    SkillNode,
    SkillRecord,
    TaskContext,
    TaskRecord,
    TaskRequest,
    TaskStatus,
)
from instructo.kg.store import GraphStore

__all__ = [
    "AgentRecord",
    "ContextObject",
    "EmbeddedServer",
    "GraphStore",
    "Listener",
    "NodeEvent",
    "ObjectRecord",
    "ObservationRecord",
    "SkillKind",
    "SkillNode",
    "SkillRecord",
    "TaskContext",
    "TaskRecord",
    "TaskRequest",
    "TaskStatus",
    "open_store",
]
