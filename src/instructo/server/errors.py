"""instructo's errors as HTTP answers: a status code and ``{"error": kind, "message": words}``.

ValidationError, SkillError   400  the instruction is not allowed; the message says what is
(request body not JSON/object) 422
TaskFailedError, RobotError   409  the robot could not do it now
GraphError                    502  the graph refused or failed a query
GraphUnavailableError         503  no graph server answered
anything else                 500  a bug: logged with its traceback
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException

from instructo.errors import (
    GraphError,
    GraphUnavailableError,
    InstructoError,
    RobotError,
    ServiceError,
    SkillError,
    TaskFailedError,
    ValidationError,
)
from instructo.server.logs import printable

log = logging.getLogger("instructo.server")

STATUS_CODES: tuple[tuple[type[InstructoError], int], ...] = (
    (ValidationError, 400),
    (SkillError, 400),
    (TaskFailedError, 409),
    (RobotError, 409),
    (GraphUnavailableError, 503),
    (GraphError, 502),
    (ServiceError, 502),
    (InstructoError, 500),
)


def status_for(exc: InstructoError) -> int:
    return next(code for kind, code in STATUS_CODES if isinstance(exc, kind))


def error_response(status: int, error: str, message: str, **extra: Any) -> JSONResponse:
    return JSONResponse({"error": error, "message": message, **extra}, status_code=status)


class RefusedError(ValidationError):
    """A text instruction refused after earlier ones in the same text were queued."""

    def __init__(self, message: str, queued: list[dict[str, Any]]) -> None:
        super().__init__(message)
        self.queued = queued


def install(app: FastAPI) -> None:
    """Add the handlers that turn errors into answers."""

    async def instructo_error(request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, InstructoError)
        status = status_for(exc)
        if status >= 500:
            log.warning("%s %s failed: %s", request.method, printable(request.url.path), exc)
        extra = {"queued": exc.queued} if isinstance(exc, RefusedError) else {}
        return error_response(status, type(exc).__name__, str(exc), **extra)

    async def request_error(request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, RequestValidationError)
        return error_response(422, "ValidationError", describe_request_errors(exc.errors()))

    async def http_error(request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, HTTPException)
        message = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
        status = exc.status_code
        if message == "There was an error parsing the body":  # FastAPI's words for undecodable JSON
            message = "the request body is not JSON that can be read (not UTF-8, or nested too deeply)"
            status = 422  # a body that is not a JSON object, like any other
        return JSONResponse(
            {"error": _http_error_name(status), "message": message}, status_code=status, headers=exc.headers
        )

    async def internal_error(request: Request, exc: Exception) -> JSONResponse:
        log.error("%s %s crashed", request.method, printable(request.url.path), exc_info=exc)
        return error_response(
            500, "InternalError", f"the service failed unexpectedly ({type(exc).__name__}); see its log"
        )

    app.add_exception_handler(InstructoError, instructo_error)
    app.add_exception_handler(RequestValidationError, request_error)
    app.add_exception_handler(HTTPException, http_error)
    app.add_exception_handler(Exception, internal_error)


def describe_request_errors(errors: Any) -> str:
    parts = []
    for error in list(errors)[:5]:
        where = ".".join(str(p) for p in error.get("loc", ()) if p != "body") or "the request body"
        parts.append(f"{where}: {error.get('msg', 'not valid')}")
    return "; ".join(parts) or "the request is not valid"


def _http_error_name(status: int) -> str:
    return {
        400: "BadRequest",
        401: "Unauthorized",
        403: "Forbidden",
        404: "NotFound",
        405: "MethodNotAllowed",
        409: "Conflict",
        413: "TooLarge",
        422: "ValidationError",
    }.get(status, f"HTTP{status}")
