"""What every endpoint of one service shares: the session, the graph watcher, and how records look as JSON."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import Any

from starlette.requests import HTTPConnection

from instructo.api.results import TaskResult
from instructo.api.session import Session
from instructo.api.wiring import LocalParts
from instructo.kg.records import ObservationRecord, TaskRecord
from instructo.server import schemas
from instructo.server.camera import LiveView
from instructo.server.replay import Replayer
from instructo.server.treefeed import TreeFeed
from instructo.server.watcher import GraphWatcher


@dataclass
class ServiceState:
    """``session`` takes the commands; ``parts`` are what it runs on (graph, robot, controller, frames)."""

    session: Session
    parts: LocalParts
    poll_interval: float = 0.1
    started: float = field(default_factory=time.time)  # when this service began: earlier tasks are another run's
    watcher: GraphWatcher = field(init=False)
    replayer: Replayer = field(init=False)
    live: LiveView = field(init=False)
    tree_feed: TreeFeed = field(init=False)

    def __post_init__(self) -> None:
        self.watcher = GraphWatcher(
            self.parts.store,
            task_event=self.task_event,
            observation_event=self.observation_event,
            interval=self.poll_interval,
        )
        self.live = LiveView(self.parts)
        self.tree_feed = TreeFeed(self.parts, self.watcher.broadcast)
        self.replayer = Replayer(self.parts.store, lambda task: message_text(self.task_json(task)))

    def task_json(self, task: TaskRecord) -> dict[str, Any]:
        return schemas.task_out(task, self.parts.frames_dir).model_dump(mode="json")

    def task_event(self, task: TaskRecord) -> dict[str, Any]:
        return {"type": "task", "task": self.task_json(task)}

    def observation_event(self, observation: ObservationRecord) -> dict[str, Any]:
        return {"type": "observation", "observation": schemas.observation_out(observation).model_dump(mode="json")}

    def task_out(self, task: TaskRecord | TaskResult) -> schemas.TaskOut:
        """A task as JSON; a TaskResult is read again from the graph, for the whole record."""
        record = self.parts.store.task(task.element_id) if isinstance(task, TaskResult) else task
        return schemas.task_out(record, self.parts.frames_dir)


def message_text(message: dict[str, Any]) -> str:
    """JSON as the stream sends it (as ``send_json`` would)."""
    return json.dumps(message, separators=(",", ":"), ensure_ascii=False)


def service(request: HTTPConnection) -> ServiceState:
    """The endpoint dependency: this app's ServiceState."""
    state = request.app.state.service
    assert isinstance(state, ServiceState)
    return state
