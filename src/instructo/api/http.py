"""The HTTP backend: a ``Session`` on a robot that an ``instructo serve`` service runs elsewhere.

Every command is one ``POST /api/commands/<name>`` with its arguments as JSON; waiting is a
long poll of ``GET /api/tasks/<seq>?wait=``. Results come back as the local types
(``TaskResult`` with its camera frame downloaded into a local cache, ``Table``, plain dicts),
and the service's errors as the local exceptions with the local messages. Every request that
writes carries an idempotency key and is retried with it when the connection fails, so a
retry never queues a task twice.
"""

from __future__ import annotations

import json
import os
import threading
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import httpx

from instructo.api.commands import COMMANDS
from instructo.api.results import Table, TaskResult
from instructo.api.spec import CommandSpec, CommandTable
from instructo.api.translation import Translation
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
from instructo.kg.records import TaskStatus
from instructo.storage.frames import FrameBound, prune

RETRIES = 3
SESSION_HEADER = "X-Instructo-Session"  # the client's session id: the service writes it on the client's tasks
_ERRORS: dict[str, type[InstructoError]] = {
    cls.__name__: cls
    for cls in (ValidationError, GraphError, GraphUnavailableError, RobotError, SkillError, TaskFailedError)
}


class HttpBackend:
    """The service at ``url`` (e.g. ``http://127.0.0.1:8765``) with the ``token`` it printed.

    ``cache_dir``: where camera frames are downloaded (default under ``$INSTRUCTO_CACHE`` or
    ``~/.cache/instructo``); ``frames=False`` downloads none. ``timeout``: seconds for one
    request to answer (waits for tasks are not limited by it).
    """

    def __init__(
        self,
        url: str,
        token: str,
        *,
        cache_dir: str | os.PathLike[str] | None = None,
        frames: bool = True,
        timeout: float = 10.0,
    ) -> None:
        parts = urlsplit(url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValidationError(f"the service URL must look like http://host:port, got {url!r}")
        if not isinstance(token, str) or not token:
            raise ValidationError("a token is needed: the one `instructo serve` printed (or INSTRUCTO_TOKEN)")
        self.url = f"{parts.scheme}://{parts.netloc}"
        self.session_id = uuid.uuid4().hex
        self.frames, self.timeout = frames, timeout
        base = Path(os.environ.get("INSTRUCTO_CACHE") or Path.home() / ".cache" / "instructo")
        folder = f"{parts.hostname}_{parts.port or (443 if parts.scheme == 'https' else 80)}"
        self.frames_dir = Path(cache_dir) if cache_dir is not None else base / "remote-frames" / folder
        self.frame_bound = FrameBound.from_env()  # the cache keeps the newest frames only, like the data folder
        self._http = httpx.Client(
            base_url=self.url,
            headers={
                "Authorization": f"Bearer {token}",
                "User-Agent": "instructo-remote",
                SESSION_HEADER: self.session_id,
            },
            timeout=timeout,
        )
        self._closed = False
        try:
            self._info: dict[str, Any] = self._request("GET", "/api/info").json()
        except BaseException:
            self._http.close()
            raise

    @property
    def agent(self) -> str:
        return str(self._info["agent"])

    @property
    def location(self) -> str:
        return self.url

    @property
    def meshcat_url(self) -> str | None:
        url = self._info.get("meshcat_url")
        return str(url) if url else None

    @property
    def commands(self) -> CommandTable:
        """The default table: the service validates, and refuses a command it does not know."""
        return COMMANDS

    def submit(
        self, spec: CommandSpec, arguments: Mapping[str, Any], request_id: str | None, session: str | None = None
    ) -> Any:
        key = request_id or uuid.uuid4().hex
        extra = {SESSION_HEADER: session} if session else None
        data = self._request("POST", f"/api/commands/{spec.name}", body=arguments, key=key, headers=extra).json()
        if spec.returns == "table":
            return Table(data["rows"], data["columns"], title=data.get("title", ""))
        if spec.returns == "state":
            return data
        return self._task_result(data)

    def task(self, seq: int, wait: float) -> TaskResult:
        params = {"wait": round(wait, 3)} if wait > 0 else None
        response = self._request("GET", f"/api/tasks/{int(seq)}", params=params, extra_time=wait)
        return self._task_result(response.json())

    def translate(self, text: str) -> Translation:
        data = self._request("POST", "/api/translate", body={"text": text}).json()
        return Translation(
            text=data["text"],
            calls=tuple(data["calls"]),
            reason=data["reason"],
            candidates=tuple(data["candidates"]),
            translator=data["translator"],
            confidence=data["confidence"],
        )

    def tree(self) -> str:
        return str(self._request("GET", "/api/tree").json()["ascii"])

    def close(self) -> None:
        """Close the connection (the robot and its graph go on serving)."""
        if not self._closed:
            self._closed = True
            self._http.close()

    def __repr__(self) -> str:
        return f"{self.agent} at {self.url}"

    # --- internals

    def _task_result(self, data: Mapping[str, Any]) -> TaskResult:
        return TaskResult(
            seq=data["seq"],
            element_id=data["element_id"],
            signature=data["signature"],
            status=TaskStatus(data["status"]),
            reason=data["reason"],
            duration=data["duration"],
            timestamp=data["timestamp"],
            frame=self._frame(data),
            steps=tuple(data.get("steps", ())),
            details=dict(data.get("details", {})),
            value=data.get("value"),
            warnings=tuple(data.get("warnings", ())),
        )

    def _frame(self, data: Mapping[str, Any]) -> Path | None:
        """The task's frame in the local cache, downloaded once (a frame never changes)."""
        url = data.get("frame_url")
        if not url or not self.frames:
            return None
        path = self.frames_dir / f"task-{data['seq']:06d}-{int(data['timestamp'] * 1000)}.png"
        if not path.exists():
            content = self._request("GET", url).content
            self.frames_dir.mkdir(parents=True, exist_ok=True)
            partial = path.with_suffix(f".{threading.get_ident()}.part")
            partial.write_bytes(content)
            partial.replace(path)
            prune(self.frames_dir, self.frame_bound)
        return path

    def _request(
        self,
        method: str,
        path: str,
        *,
        body: Mapping[str, Any] | None = None,
        key: str | None = None,
        params: Mapping[str, Any] | None = None,
        extra_time: float = 0.0,
        headers: Mapping[str, str] | None = None,
    ) -> httpx.Response:
        """One request, retried with the same idempotency key if the connection fails."""
        if self._closed:
            raise ServiceError("this session is closed; connect again")
        headers = dict(headers or {}) | ({"Idempotency-Key": key} if key else {})
        content = None
        if body is not None:
            content = json.dumps(body, default=_plain, allow_nan=True)
            headers["Content-Type"] = "application/json"
        timeout = self.timeout + extra_time
        for attempt in range(RETRIES + 1):
            try:
                response = self._http.request(
                    method, path, content=content, headers=headers, params=params, timeout=timeout
                )
                break
            except httpx.TransportError as exc:
                if attempt == RETRIES:
                    raise ServiceError(f"cannot reach the instructo service at {self.url}: {exc}") from exc
                time.sleep(0.2 * 2**attempt)
        if response.status_code == 401:
            raise ServiceError(
                f"the service at {self.url} refused the token (401): use the one `instructo serve` printed",
                status_code=401,
            )
        if response.is_error:
            raise _error_from(response)
        return response


def _error_from(response: httpx.Response) -> InstructoError:
    try:
        data = response.json()
        kind, message = str(data["error"]), str(data["message"])
    except (ValueError, KeyError, TypeError):
        return ServiceError(
            f"the service answered {response.status_code}: {response.text[:200]}", status_code=response.status_code
        )
    if response.status_code == 422:
        return ValidationError(message)
    cls = _ERRORS.get(kind)
    if cls is None:
        return ServiceError(
            f"the service answered {response.status_code} ({kind}): {message}", status_code=response.status_code
        )
    return cls(message)


def _plain(value: Any) -> Any:
    """Arguments as JSON: NumPy arrays and numbers become lists and numbers."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Mapping):
        return dict(value)
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    raise TypeError(f"{type(value).__name__} is not an instruction argument (numbers, strings, lists, dicts)")
