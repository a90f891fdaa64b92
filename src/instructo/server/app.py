"""The service as an ASGI app: ``create_app(session, token=...)``; tests build it around any Session.

The app owns the graph watcher (started and stopped with it); the caller owns the session.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles

import instructo
from instructo.api.session import Session
from instructo.server import errors, instructions, language, live, stream, views
from instructo.server.auth import TokenMiddleware
from instructo.server.idempotency import IdempotencyMiddleware
from instructo.server.limits import BodyLimitMiddleware
from instructo.server.logs import RefusalLimiter
from instructo.server.security import HostRule, SecurityMiddleware
from instructo.server.state import ServiceState

STATIC = Path(__file__).parent / "static"

DESCRIPTION = """Program a robot manipulator by instructions, from anywhere.

Every request needs the service's token: `Authorization: Bearer <token>`.
Instructions are validated and written to the knowledge graph as Tasked events; the task
controller runs them in the order the graph received them. `POST /api/commands/<name>` takes a
command's arguments as JSON; `POST /api/execute` takes text instructions (parsed, never executed
as Python); `POST /api/translate` turns plain English into checked calls.
Errors come back as `{"error": kind, "message": words}`. `GET /api/stream` (WebSocket)
streams task changes and observations.
"""


def create_app(session: Session, *, token: str, poll_interval: float = 0.1, hosts: HostRule | None = None) -> FastAPI:
    """The service for ``session``: its API, stream and page, behind ``token``.

    ``hosts``: the Host names it answers (default: those of a service bound to loopback)."""
    state = ServiceState(session, session.local.parts, poll_interval)  # a service serves a local session's parts
    limiter = RefusalLimiter()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        state.watcher.start(asyncio.get_running_loop())
        state.live.start(asyncio.get_running_loop())
        state.tree_feed.start(asyncio.get_running_loop())
        try:
            yield
        finally:
            state.watcher.close()
            state.live.close()
            state.replayer.close()

    app = FastAPI(
        title="instructo",
        version=instructo.__version__,
        description=DESCRIPTION,
        lifespan=lifespan,
        docs_url=None,  # the Swagger page loads its scripts from the internet; the page at / is ours
        redoc_url=None,
    )
    app.state.service = state
    errors.install(app)
    app.router.routes.extend(instructions.command_routes(session.commands))
    app.include_router(instructions.router)
    app.include_router(language.router)
    app.include_router(views.router)
    app.include_router(stream.router)
    app.include_router(live.router)

    @app.get("/", include_in_schema=False)
    async def page() -> FileResponse:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-cache"})

    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    # The last added runs first: Host and headers, the token, the body's size, the idempotency key.
    app.add_middleware(IdempotencyMiddleware, token=token, store=lambda: state.parts.store)
    app.add_middleware(BodyLimitMiddleware)
    app.add_middleware(TokenMiddleware, token=token, limiter=limiter)
    app.add_middleware(SecurityMiddleware, rule=hosts or HostRule.for_binding("127.0.0.1"), limiter=limiter)
    return app
