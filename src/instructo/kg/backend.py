"""The narrow seam between the graph store and a graph database.

A backend runs Cypher with parameters and returns plain rows; nothing above
it sees a driver's types. It also carries notices between the graph's users:
``publish`` a short message on a named channel of this graph, ``listen`` to
one. A notice only says "look now"; it is best effort (a listener that was not
connected, or lost its connection, misses it), so whoever listens still polls
the graph, less often. There is one backend, FalkorDB
(``falkordb_backend.FalkorDBBackend``, embedded or external; notices are its
Redis pub/sub). Another graph database would implement this protocol
(``location``, ``query``, ``ensure_index``, ``drop_graph``, ``copy_graph``, ``publish``,
``listen``, ``close``; a database without notices publishes nothing and its
listeners hear nothing, and the polling alone still works); none does yet. The queries in
``cypher.py`` avoid FalkorDB-only syntax to keep that door open, but they are
run and tested on FalkorDB only.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol


@dataclass(frozen=True)
class QueryResult:
    rows: list[list[Any]] = field(default_factory=list)
    nodes_created: int = 0
    columns: list[str] = field(default_factory=list)


class Listener(Protocol):
    """A subscription to a channel's notices (``GraphBackend.listen``)."""

    def close(self) -> None:
        """Stop listening, without waiting: no callback starts after this returns (idempotent)."""
        ...


class GraphBackend(Protocol):
    @property
    def location(self) -> str:
        """Where the graph lives, in words a user can act on (a URL or a socket path)."""
        ...

    def query(self, cypher: str, params: Mapping[str, Any] | None = None, *, read_only: bool = False) -> QueryResult:
        """Run one query atomically; raise GraphError or GraphUnavailableError.

        ``read_only`` queries are refused by the server if they try to write."""
        ...

    def ensure_index(self, label: str, prop: str) -> None: ...

    def drop_graph(self) -> None:
        """Delete the whole graph (tests and `instructo reset`)."""
        ...

    def copy_graph(self, name: str) -> None:
        """Copy the whole graph, indexes too, to a new graph ``name`` on the same server (which must
        not exist): how an evaluation starts each scene's graph from one made once."""
        ...

    def publish(self, channel: str, message: str) -> None:
        """Send ``message`` to whoever listens on ``channel`` of this graph now. Best effort: never
        raises (what it announces is in the graph already; a listener that misses it polls)."""
        ...

    def listen(self, channel: str, on_message: Callable[[str], None]) -> Listener:
        """Call ``on_message`` with each message published on ``channel`` of this graph from now on,
        on a thread of the backend's (keep it short); reconnects after a lost connection (what was
        published meanwhile is missed). Raises GraphUnavailableError if the server cannot be reached."""
        ...

    def close(self) -> None: ...
