"""The stream's replay: the tasks changed since a client's cursor, read off the event loop, in pages.

A client that connects with ``?since=`` first gets every task changed since then. With a long
history and many clients at once (a page reloaded by 100 viewers), that is a lot of reading; it
must not hold up anything else, above all ``stop``. So:

- pages of ``page`` tasks are read in a pool of its own (``at_once`` threads: the replays never take
  the threads the instruction endpoints use), and each page becomes one message there, a
  ``{"type": "tasks", "tasks": [...]}`` (each task made JSON once per version, however many
  clients want it: a bounded cache), so the event loop only hands whole pages to the sockets;
- clients that ask for the same page at the same time share one read. A read is shared only with
  clients that subscribed to live changes before it started, so none misses a change;
- one connection replays at most ``limit`` tasks; it is then told where to resume.
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from instructo.kg.records import TaskRecord
from instructo.kg.store import GraphStore

PAGE = 200
LIMIT = 5000
AT_ONCE = 2
_CACHED_TEXTS = 20_000
_CACHED_PAGES = 64

Version = tuple[float | None, str]  # (updated, status): what makes a task's message new


@dataclass(frozen=True)
class Page:
    """Tasks changed at or after ``since``, oldest first, as one stream message (``text``)."""

    text: str  # {"type": "tasks", "tasks": [TaskOut, ...]}; "" if there are none
    versions: tuple[tuple[int, Version], ...]  # (element id, version) of each task in it
    next_since: float  # where the next page starts
    boundary: frozenset[int]  # tasks of this page changed at next_since exactly: left out of the next
    last: bool  # nothing after this page (or the rest cannot be paged by time: all at one instant)


class Replayer:
    """Reads replay pages for every stream client of one service (see the module docstring)."""

    def __init__(
        self,
        store: GraphStore,
        task_text: Callable[[TaskRecord], str],
        *,
        page: int = PAGE,
        limit: int = LIMIT,
        at_once: int = AT_ONCE,
    ) -> None:
        self.store, self.task_text, self.page_size, self.limit = store, task_text, page, limit
        self._pool = ThreadPoolExecutor(max_workers=at_once, thread_name_prefix="instructo-replay")
        self._texts: OrderedDict[tuple[int, Version], str] = OrderedDict()
        self._texts_lock = threading.Lock()
        # (since, boundary) -> (time.monotonic() the read began, its page); used on the event loop only
        self._pages: OrderedDict[tuple[float, frozenset[int]], tuple[float, asyncio.Future[Page]]] = OrderedDict()
        self.reads = 0

    async def page(self, since: float, boundary: frozenset[int], subscribed: float) -> Page:
        """The page from ``since`` (without ``boundary``), read after ``subscribed`` (a time.monotonic());
        a read another client started after that is shared."""
        key = (since, boundary)
        entry = self._pages.get(key)
        if entry is not None:
            started, future = entry
            if started >= subscribed and not (future.done() and future.exception() is not None):
                return await asyncio.shield(future)
        started = time.monotonic()
        loop = asyncio.get_running_loop()
        future = asyncio.ensure_future(loop.run_in_executor(self._pool, self._read, since, boundary))
        self._pages[key] = (started, future)
        self._pages.move_to_end(key)
        while len(self._pages) > _CACHED_PAGES:
            self._pages.popitem(last=False)
        return await asyncio.shield(future)

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)

    def _read(self, since: float, boundary: frozenset[int]) -> Page:
        """One page: which tasks (a light query), then only those whose version is not cached yet."""
        self.reads += 1
        rows = self.store.task_versions_changed(since, limit=self.page_size)
        fresh = [(e, (u, st)) for e, u, st in rows if not (e in boundary and u == since)]
        with self._texts_lock:
            texts = {key: self._texts.get(key) for key in fresh}
        listed = dict(fresh)
        missing = [key[0] for key, text in texts.items() if text is None]
        for task in self.store.tasks_by_id(missing):
            # cached under the version read; sent for the version listed (it changed meanwhile: the newer)
            made = self._remember((task.element_id, (task.updated, task.status.value)), self.task_text(task))
            texts[(task.element_id, listed[task.element_id])] = made
        page = [(key, text) for key in fresh if (text := texts.get(key)) is not None]  # a task removed meanwhile: none
        last_updated = rows[-1][1] if rows else None
        last = len(rows) < self.page_size or last_updated is None or last_updated <= since
        return Page(
            '{"type":"tasks","tasks":[' + ",".join(text for _, text in page) + "]}" if page else "",
            tuple(key for key, _ in page),
            last_updated if last_updated is not None else since,
            frozenset(e for e, u, _ in rows if u == last_updated),
            last,
        )

    def _remember(self, key: tuple[int, Version], text: str) -> str:
        with self._texts_lock:
            self._texts[key] = text
            self._texts.move_to_end(key)
            while len(self._texts) > _CACHED_TEXTS:
                self._texts.popitem(last=False)
        return text
