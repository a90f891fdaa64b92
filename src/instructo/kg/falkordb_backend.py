"""The FalkorDB backend: the ``falkordb`` client over a unix socket or TCP.

Notices (``publish``, ``listen``) are the server's Redis pub/sub, on channels named after the
graph (``instructo:<graph>:<channel>``), so two graphs in one server do not hear each other::

    writer ── PUBLISH instructo:<graph>:tasks ──► server ──► each _Listener's thread ──► on_message
"""

from __future__ import annotations

import contextlib
import logging
import threading
from collections.abc import Callable, Mapping
from typing import Any

import redis.exceptions
from falkordb import Edge, FalkorDB, Node

from instructo.errors import GraphError, GraphUnavailableError
from instructo.kg.backend import QueryResult

log = logging.getLogger(__name__)

_UNREACHABLE = (redis.exceptions.ConnectionError, redis.exceptions.TimeoutError, OSError)
_LISTEN_POLL_S = 0.25  # how long a listener's thread blocks reading before it checks for close()
_RECONNECT_S = 0.5  # a listener that lost the server tries again after this


class FalkorDBBackend:
    """One graph in one FalkorDB server; thread-safe (the client pools connections)."""

    def __init__(
        self,
        graph: str = "instructo",
        *,
        unix_socket: str | None = None,
        host: str = "localhost",
        port: int = 6379,
        password: str | None = None,
        timeout: float = 30.0,
    ) -> None:
        common = {"password": password, "socket_timeout": timeout, "socket_connect_timeout": 2.0}
        if unix_socket:
            self._location = f"falkordb+unix://{unix_socket}?graph={graph}"
            connect = {"unix_socket_path": unix_socket, **common}
        else:
            self._location = f"falkordb://{host}:{port}/{graph}"
            connect = {"host": host, "port": port, **common}
        try:  # the client talks to the server as soon as it is made
            self._db = FalkorDB(**connect)
            self._db.connection.ping()
        except _UNREACHABLE as exc:
            raise GraphUnavailableError(
                f"no graph server answers at {self._location} ({exc}). Start one there, or leave "
                "INSTRUCTO_GRAPH unset to use the embedded server."
            ) from exc
        self._graph_name = graph
        self._graph = self._db.select_graph(graph)

    @property
    def location(self) -> str:
        return self._location

    def query(self, cypher: str, params: Mapping[str, Any] | None = None, *, read_only: bool = False) -> QueryResult:
        run = self._graph.ro_query if read_only else self._graph.query
        try:
            result = run(cypher, dict(params or {}))
        except _UNREACHABLE as exc:
            raise GraphUnavailableError(f"lost the graph server at {self._location}: {exc}") from exc
        except redis.exceptions.ResponseError as exc:
            raise GraphError(f"the graph at {self._location} refused a query: {exc}") from exc
        rows = [[_plain(value) for value in row] for row in result.result_set]
        columns = [str(column[1]) for column in result.header] if result.header else []
        return QueryResult(rows=rows, nodes_created=result.nodes_created, columns=columns)

    def ensure_index(self, label: str, prop: str) -> None:
        existing = self.query("CALL db.indexes() YIELD label, properties RETURN label, properties")
        if any(row[0] == label and prop in row[1] for row in existing.rows):
            return
        try:
            self.query(f"CREATE INDEX FOR (n:{label}) ON (n.{prop})")
        except GraphError as exc:  # another process made it first
            if "already indexed" not in str(exc):
                raise

    def copy_graph(self, name: str) -> None:
        try:
            self._db.connection.execute_command("GRAPH.COPY", self._graph_name, name)
        except _UNREACHABLE as exc:
            raise GraphUnavailableError(f"lost the graph server at {self._location}: {exc}") from exc
        except redis.exceptions.ResponseError as exc:
            raise GraphError(f"could not copy graph {self._graph_name} to {name}: {exc}") from exc

    def drop_graph(self) -> None:
        try:
            self._graph.delete()
        except redis.exceptions.ResponseError as exc:
            if "empty key" not in str(exc) and "Invalid graph operation" not in str(exc):
                raise GraphError(f"could not delete graph {self._graph_name}: {exc}") from exc
        self._graph = self._db.select_graph(self._graph_name)

    def publish(self, channel: str, message: str) -> None:
        try:
            self._db.connection.publish(self._channel(channel), message)
        except (*_UNREACHABLE, redis.exceptions.ResponseError) as exc:  # best effort: listeners poll too
            log.debug("could not publish on %s at %s: %s", channel, self._location, exc)

    def listen(self, channel: str, on_message: Callable[[str], None]) -> _Listener:
        return _Listener(self._db.connection, self._channel(channel), on_message, self._location)

    def _channel(self, channel: str) -> str:
        return f"instructo:{self._graph_name}:{channel}"

    def close(self) -> None:
        self._db.connection.close()


class _Listener:
    """One channel's subscription, read on its own daemon thread."""

    def __init__(self, client: Any, channel: str, on_message: Callable[[str], None], location: str) -> None:
        self._channel, self._on_message = channel, on_message
        self._pubsub = client.pubsub(ignore_subscribe_messages=True)
        try:  # subscribed before this returns: nothing published after it is missed
            self._pubsub.subscribe(channel)
        except _UNREACHABLE as exc:
            self._pubsub.close()
            raise GraphUnavailableError(f"could not listen for notices at {location}: {exc}") from exc
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._read, name=f"graph-listener-{channel}", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            while not self._closed.is_set():
                try:
                    message = self._pubsub.get_message(timeout=_LISTEN_POLL_S)
                except _UNREACHABLE as exc:  # the next read reconnects and subscribes again
                    log.debug("listener on %s lost the server: %s", self._channel, exc)
                    self._closed.wait(_RECONNECT_S)
                    continue
                if message is None or message.get("type") != "message" or self._closed.is_set():
                    continue
                data = message["data"]
                try:
                    self._on_message(data.decode() if isinstance(data, bytes) else str(data))
                except Exception:  # a listener's bug must not end the subscription
                    log.exception("a notice callback on %s failed", self._channel)
        finally:  # the connection is this thread's: closed here, once it stops reading
            with contextlib.suppress(*_UNREACHABLE):
                self._pubsub.close()

    def close(self) -> None:
        """Stop listening at once (the thread ends, and closes its connection, within its next read)."""
        self._closed.set()


def _plain(value: Any) -> Any:
    """Driver values as plain Python: dicts and lists all the way down."""
    if isinstance(value, Node | Edge):
        return {"labels" if isinstance(value, Node) else "type": _labels(value), **_plain(value.properties)}
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def _labels(value: Node | Edge) -> Any:
    return list(value.labels) if isinstance(value, Node) else value.relation
