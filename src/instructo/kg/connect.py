"""Open the knowledge graph: the embedded server by default, or an external one by URL.

INSTRUCTO_GRAPH unset                           embedded FalkorDB in the data folder
falkordb://host:port/graph                      an external FalkorDB server over TCP
falkordb://:password@host:port/graph            the same, with a password
falkordb+unix:///path/to/socket?graph=name      an external server on a unix socket
"""

from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import parse_qs, unquote, urlparse

from instructo.errors import ValidationError
from instructo.kg.embedded import EmbeddedServer
from instructo.kg.falkordb_backend import FalkorDBBackend
from instructo.kg.store import GraphStore

DEFAULT_DATA_DIR = Path(".instructo")
DEFAULT_GRAPH = "instructo"
URL_FORMS = "falkordb://host:port/graph or falkordb+unix:///path/to/socket?graph=name"


def default_data_dir() -> Path:
    return Path(os.environ.get("INSTRUCTO_DATA_DIR", DEFAULT_DATA_DIR))


def open_store(
    url: str | None = None,
    *,
    data_dir: str | os.PathLike[str] | None = None,
    graph: str = DEFAULT_GRAPH,
    fsync: str | None = None,
) -> GraphStore:
    """A store on ``url`` (or ``$INSTRUCTO_GRAPH``), else on the embedded server of ``data_dir``.

    Closing the store stops the embedded server if this call started it. ``fsync`` (or
    ``$INSTRUCTO_FSYNC``): "everysec" (default) or "always"; see ``instructo.kg.embedded``.
    """
    url = url or os.environ.get("INSTRUCTO_GRAPH") or None
    if url is not None:
        return GraphStore(backend_for_url(url))
    fsync = fsync or os.environ.get("INSTRUCTO_FSYNC", "everysec")
    server = EmbeddedServer(Path(data_dir) if data_dir is not None else default_data_dir(), fsync=fsync)
    server.start()
    try:
        backend = FalkorDBBackend(graph, unix_socket=str(server.socket_path))
        return GraphStore(backend, on_close=server.stop)
    except BaseException:
        server.stop()
        raise


def backend_for_url(url: str) -> FalkorDBBackend:
    parsed = urlparse(url)
    if parsed.scheme == "falkordb":
        graph = parsed.path.strip("/") or DEFAULT_GRAPH
        return FalkorDBBackend(
            graph,
            host=parsed.hostname or "localhost",
            port=parsed.port or 6379,
            password=unquote(parsed.password) if parsed.password else None,
        )
    if parsed.scheme == "falkordb+unix":
        if not parsed.path:
            raise ValidationError(f"graph URL {url!r} names no socket; use {URL_FORMS}")
        graph = parse_qs(parsed.query).get("graph", [DEFAULT_GRAPH])[0]
        return FalkorDBBackend(graph, unix_socket=parsed.path)
    raise ValidationError(f"graph URL {url!r} is not understood; use {URL_FORMS}")
