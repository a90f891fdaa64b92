"""The graph watcher's polling: each change once, with overlap, whoever wrote it."""

from __future__ import annotations

import asyncio
import time

from instructo.api.commands import BUILT_IN_SKILLS
from instructo.kg import AgentRecord, GraphStore, TaskRequest, TaskStatus
from instructo.server.watcher import GraphWatcher, changes_since
from instructo.skills.library import ensure_library


def make_graph(store: GraphStore) -> GraphStore:
    store.add_agent(AgentRecord("panda"))
    ensure_library(store, BUILT_IN_SKILLS)
    return store


def move(dz: int) -> TaskRequest:
    return TaskRequest("move_hand", f"move_hand(translation=[0, 0, {dz}])", "panda", {"translation": [0, 0, dz / 100]})


def test_each_change_is_found_once_even_when_polls_overlap(store: GraphStore):
    graph = make_graph(store)
    since = time.time() - 5  # a generous overlap: the same changes come back, and are dropped
    seen: dict = {}
    first = graph.insert_task(move(1))
    assert [t.element_id for t in changes_since(graph, since, seen)] == [first.element_id]
    assert changes_since(graph, since, seen) == []
    graph.update_task(first.element_id, TaskStatus.RUNNING)
    second = graph.insert_task(move(2))
    found = changes_since(graph, since, seen)
    assert [(t.element_id, t.status) for t in found] == [  # in the order of the changes
        (first.element_id, TaskStatus.RUNNING),
        (second.element_id, TaskStatus.QUEUED),
    ]
    assert changes_since(graph, since, seen) == []


def test_a_waiter_wakes_when_its_task_ends(store: GraphStore):
    graph = make_graph(store)
    task = graph.insert_task(move(1))

    async def scenario() -> TaskStatus:
        watcher = GraphWatcher(graph, task_event=lambda t: {"seq": t.seq}, observation_event=dict, interval=0.02)
        watcher.start(asyncio.get_running_loop())
        try:
            subscription = watcher.subscribe()
            waiting = asyncio.create_task(watcher.wait_until_done(task.element_id, 10))
            await asyncio.sleep(0.1)
            assert not waiting.done()  # still queued: it waits
            await asyncio.to_thread(graph.update_task, task.element_id, TaskStatus.RUNNING)
            await asyncio.to_thread(graph.update_task, task.element_id, TaskStatus.SUCCEEDED)
            done = await asyncio.wait_for(waiting, 5)
            assert (await subscription.queue.get())["seq"] == task.seq
            timed_out = await watcher.wait_until_done(graph.insert_task(move(2)).element_id, 0.1)
            assert timed_out.status is TaskStatus.QUEUED  # answered as it is when the wait is over
            return done.status
        finally:
            watcher.close()

    assert asyncio.run(scenario()) is TaskStatus.SUCCEEDED
