"""The narrow seam between the graph store and a graph database.

A backend runs Cypher with parameters and returns plain rows; nothing above
it sees a driver's types. There is one backend, FalkorDB
(``falkordb_backend.FalkorDBBackend``, embedded or external). Another graph
database would implement this protocol (``location``, ``query``,
``ensure_index``, ``drop_graph``, ``close``); none does yet. The queries in
``cypher.py`` avoid FalkorDB-only syntax to keep that door open, but they are
run and tested on FalkorDB only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol


@dataclass(frozen=True)
class QueryResult:
    rows: list[list[Any]] = field(default_factory=list)
    nodes_created: int = 0
    columns: list[str] = field(default_factory=list)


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

    def close(self) -> None: ...
