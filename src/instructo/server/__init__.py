"""The remote programming service (``instructo serve``): HTTP and WebSocket API and the web page.

Modules, one job each: ``app`` (the FastAPI app factory), ``security`` (browser headers and the
Host check), ``auth`` (the token and the middleware that asks for it), ``logs`` (safe log lines,
the limit on refused requests), ``limits`` (request sizes), ``idempotency`` (keys scoped to the
client and bound to one request), ``schemas`` (the JSON), ``instructions`` (one endpoint per
command, and text instructions), ``views`` (history, context, frames, skills, scene, tree),
``watcher`` (polls the graph for changes), ``stream`` (the WebSocket) and ``replay`` (its replay
of the history), ``camera`` and ``live`` (the live view), ``errors`` (instructo's errors as HTTP
answers), ``service`` (runs it all: ``serve()``), and ``static/`` (the page).
"""

from instructo.server.app import create_app
from instructo.server.auth import load_or_create_token
from instructo.server.service import serve

__all__ = ["create_app", "load_or_create_token", "serve"]
