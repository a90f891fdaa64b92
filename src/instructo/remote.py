"""Program a robot that another machine serves (``instructo serve``), with the local commands.

    import instructo
    robot = instructo.connect("http://127.0.0.1:8765", token="...")   # the URL and token serve printed
    robot.pickup_brick('red', offset=3)
    robot.show_last_n_tasks(5)

    # or, with INSTRUCTO_URL and INSTRUCTO_TOKEN set, the bare functions:
    from instructo.remote import *
    pickup_brick('red', offset=3)

``RemoteSession`` has the commands of ``Session`` with the same arguments and return types:
``TaskResult`` (its camera frame downloaded into a local cache, so ``.frame`` and ``.image()``
work), ``Table`` and plain dicts; the service's errors come back as the same exceptions
(``ValidationError`` naming what is allowed, ...). A script runs unchanged on either.

Every request that writes carries a fresh idempotency key and is retried with it when the
connection fails, so a retry never queues a task twice.
"""

from __future__ import annotations

import json
import logging
import os
import threading
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from instructo.api.default import forwarder
from instructo.api.results import Table, TaskResult, format_rows
from instructo.api.session import STRICTABLE, WAITABLE, bind_arguments, execute_text, say_text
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
from instructo.storage.frames import FrameBound, prune

log = logging.getLogger("instructo")

LONG_POLL_S = 25.0  # one wait request; a longer wait is several
RETRIES = 3
_TERMINAL = ("succeeded", "failed", "stopped")
_ERRORS: dict[str, type[InstructoError]] = {
    cls.__name__: cls
    for cls in (ValidationError, GraphError, GraphUnavailableError, RobotError, SkillError, TaskFailedError)
}


class RemoteSession:
    """The instructions of a ``Session``, sent to an instructo service.

    ``url``: the service, e.g. ``http://127.0.0.1:8765``; ``token``: the one ``instructo serve``
    printed. ``cache_dir``: where camera frames are downloaded (default under
    ``$INSTRUCTO_CACHE`` or ``~/.cache/instructo``); ``frames=False`` downloads none.
    ``timeout``: seconds for one request to answer (waits for tasks are not limited by it).
    """

    def __init__(
        self,
        url: str,
        token: str,
        *,
        cache_dir: str | os.PathLike[str] | None = None,
        frames: bool = True,
        timeout: float = 10.0,
        echo: bool = True,
    ) -> None:
        import httpx

        parts = urlsplit(url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValidationError(f"the service URL must look like http://host:port, got {url!r}")
        if not isinstance(token, str) or not token:
            raise ValidationError("a token is needed: the one `instructo serve` printed (or INSTRUCTO_TOKEN)")
        self.url = f"{parts.scheme}://{parts.netloc}"
        self.frames, self.timeout, self.echo = frames, timeout, echo
        base = Path(os.environ.get("INSTRUCTO_CACHE") or Path.home() / ".cache" / "instructo")
        folder = f"{parts.hostname}_{parts.port or (443 if parts.scheme == 'https' else 80)}"
        self.frames_dir = Path(cache_dir) if cache_dir is not None else base / "remote-frames" / folder
        self.frame_bound = FrameBound.from_env()  # the cache keeps the newest frames only, like the data folder
        self._http = httpx.Client(
            base_url=self.url,
            headers={"Authorization": f"Bearer {token}", "User-Agent": "instructo-remote"},
            timeout=timeout,
        )
        self._closed = False
        try:
            self._info = self._request("GET", "/api/info").json()
        except BaseException:
            self._http.close()
            raise
        self.agent: str = self._info["agent"]

    # --- the paper's instructions ------------------------------------------------------------

    def pickup_brick(self, obj: str, offset: float = 3, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """Pick up a brick (by color or name): approach ``offset`` cm above its key point, descend with
        suction on until grasped, rise ``offset`` cm. Succeeds only if holding."""
        return self.submit("pickup_brick", {"obj": obj, "offset": offset}, wait=wait, strict=strict)

    def drop_brick(
        self,
        orientation: list[float] = (0, 0, 0),
        offset: float = 3,
        *,
        wait: bool = True,
        strict: bool = False,
    ) -> TaskResult:
        """Rotate the held brick by ``orientation`` (degrees, roll-pitch-yaw about world axes through
        the tip), lower it ``offset`` cm, release it, rise ``offset`` cm."""
        return self.submit("drop_brick", {"orientation": orientation, "offset": offset}, wait=wait, strict=strict)

    def move_hand(
        self,
        orientation: list[float] = (0, 0, 0),
        translation: list[float] = (0, 0, 0),
        *,
        wait: bool = True,
        strict: bool = False,
    ) -> TaskResult:
        """Move the tip by ``translation`` (cm, world axes: x forward, y left, z up) and rotate it by
        ``orientation`` (degrees, roll-pitch-yaw about world axes through the tip)."""
        arguments = {"orientation": orientation, "translation": translation}
        return self.submit("move_hand", arguments, wait=wait, strict=strict)

    def move_by_object(
        self, obj: str, translation: list[float] = (0, 0, 0), *, wait: bool = True, strict: bool = False
    ) -> TaskResult:
        """Put the tip at the object's key point plus ``translation`` (cm, world axes), keeping the
        tip's orientation."""
        return self.submit("move_by_object", {"obj": obj, "translation": translation}, wait=wait, strict=strict)

    def do_skill_from_library(
        self, name: str, mapping: Mapping[str, str] | None = None, *, wait: bool = True, strict: bool = False
    ) -> TaskResult:
        """Run a saved skill with its objects substituted: ``{'yellow': 'orange', 'red': 'green'}``."""
        return self.submit("do_skill_from_library", {"name": name, "mapping": mapping}, wait=wait, strict=strict)

    def save_last_n_tasks(self, name: str, n: int) -> TaskResult:
        """Save the last ``n`` robot tasks as the object-centric skill ``name``."""
        return self.submit("save_last_n_tasks", {"name": name, "n": n})

    def show_last_n_tasks(self, n: int = 10) -> Table:
        """Print the last ``n`` tasks and return them as dicts, oldest first."""
        return self.submit("show_last_n_tasks", {"n": n})

    # --- control ---------------------------------------------------------------------------

    def stop(self, *, wait: bool = True) -> TaskResult:
        """Interrupt the running task (and cancel queued ones); the robot holds still."""
        return self.submit("stop", {}, wait=wait)

    def undo(self, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """Restore the robot and scene to before the last task."""
        return self.submit("undo", {}, wait=wait, strict=strict)

    def execute(self, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
        """Run instructions given as text (parsed, never executed as Python); one result per call.

        Everything is parsed and checked before the first call runs."""
        return execute_text(self, text, wait=wait, strict=strict)

    def submit(
        self,
        name: str,
        arguments: Mapping[str, Any] | None = None,
        *,
        wait: bool = True,
        strict: bool = False,
        request_id: str | None = None,
    ) -> Any:
        """Run one command by name with its arguments by name (what ``execute`` and the service use).

        ``wait`` and ``strict`` go to the commands that take them. With ``request_id`` a retry is
        safe: if a task with that id exists, its result is returned and nothing new is written."""
        bound = bind_arguments(type(self), name, arguments)
        if name == "skills":
            return self.skills()
        if name == "state":
            return self.state()
        key = request_id or uuid.uuid4().hex
        response = self._request("POST", f"/api/commands/{name}", body=bound, key=key)
        data = response.json()
        if name == "show_last_n_tasks":
            table = Table(data["rows"], data["columns"])
            if self.echo:
                print(format_rows(table, table.columns))
            return table
        result = self._task_result(data)
        if wait and name in WAITABLE:
            return self._wait(result.seq, None, strict and name in STRICTABLE)
        return result

    # --- looking -----------------------------------------------------------------------------

    def translate(self, text: str) -> list[str]:
        """The instruction calls plain English ``text`` means, checked, without running anything.

        ``translate("put the red brick on the blue one")`` -> ``["pickup_brick('red', offset=3)", ...]``.
        When the text is unclear, unknown or unsafe the list is empty, and its ``reason`` and
        ``candidates`` say why and what may have been meant (``instructo.nl`` for the details)."""
        from instructo.nl.translation import Calls, Translation

        data = self._request("POST", "/api/translate", body={"text": text}).json()
        return Calls(
            Translation(
                text=data["text"],
                calls=tuple(data["calls"]),
                reason=data["reason"],
                candidates=tuple(data["candidates"]),
                translator=data["translator"],
                confidence=data["confidence"],
            )
        )

    def say(self, text: str, *, wait: bool = True, strict: bool = False) -> list[Any]:
        """Translate plain English ``text``, show the calls, run them (as ``execute`` does); one result per call.

        Raises ValidationError with the reason (and what may have been meant) when it finds no call."""
        return say_text(self, text, wait=wait, strict=strict)

    def skills(self) -> Table:
        """The skill library with signatures."""
        data = self._request("GET", "/api/skills").json()
        return Table(data["rows"], data["columns"])

    def state(self) -> dict[str, Any]:
        """The robot and every object, as plain data in metres, world frame."""
        state: dict[str, Any] = self._request("GET", "/api/state").json()
        return state

    def result(self, seq_or_result: int | TaskResult) -> TaskResult:
        """A task's result now, by its sequence number."""
        seq = seq_or_result.seq if isinstance(seq_or_result, TaskResult) else seq_or_result
        return self._task_result(self._get_task(seq, 0))

    def wait(self, result: TaskResult, timeout: float | None = None, *, strict: bool = False) -> TaskResult:
        """Wait until a queued task ends (Ctrl-C stops the robot)."""
        return self._wait(result.seq, timeout, strict)

    def tree(self) -> str:
        """The service's behaviour tree with each node's status."""
        ascii_tree: str = self._request("GET", "/api/tree").json()["ascii"]
        return ascii_tree

    @property
    def meshcat_url(self) -> str | None:
        url: str | None = self._info.get("meshcat_url")
        return url

    # --- life ------------------------------------------------------------------------------

    def close(self) -> None:
        """Close the connection (the robot and its graph go on serving)."""
        if not self._closed:
            self._closed = True
            self._http.close()

    def __enter__(self) -> RemoteSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<RemoteSession {self.agent} at {self.url}>"

    # --- internals ---------------------------------------------------------------------------

    def _wait(self, seq: int, timeout: float | None, strict: bool) -> TaskResult:
        start = time.monotonic()
        try:
            while True:
                left = None if timeout is None else timeout - (time.monotonic() - start)
                chunk = LONG_POLL_S if left is None else max(0.0, min(LONG_POLL_S, left))
                data = self._get_task(seq, chunk)
                if data["status"] in _TERMINAL or (left is not None and left <= chunk):
                    break
        except KeyboardInterrupt:
            self.stop(wait=False)
            raise
        result = self._task_result(data)
        if data["status"] in _TERMINAL and not result.ok:
            if strict:
                raise TaskFailedError(str(result), status=result.status, reason=result.reason)
            log.warning("%s", result)
        return result

    def _get_task(self, seq: int, wait: float) -> dict[str, Any]:
        params = {"wait": round(wait, 3)} if wait > 0 else None
        data: dict[str, Any] = self._request("GET", f"/api/tasks/{int(seq)}", params=params, extra_time=wait).json()
        return data

    def _task_result(self, data: Mapping[str, Any]) -> TaskResult:
        return TaskResult(
            seq=data["seq"],
            element_id=data["element_id"],
            signature=data["signature"],
            status=data["status"],
            reason=data["reason"],
            duration=data["duration"],
            timestamp=data["timestamp"],
            frame=self._frame(data),
            steps=tuple(data.get("steps", ())),
            details=dict(data.get("details", {})),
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
    ) -> Any:
        """One request, retried with the same idempotency key if the connection fails."""
        import httpx

        if self._closed:
            raise ServiceError("this RemoteSession is closed; connect again")
        headers = {"Idempotency-Key": key} if key else {}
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


def _error_from(response: Any) -> InstructoError:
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


def connect(url: str, token: str, **options: Any) -> RemoteSession:
    """A session on the robot that ``instructo serve`` runs at ``url``, with its ``token``."""
    return RemoteSession(url, token, **options)


# --- the bare functions of ``from instructo.remote import *`` -----------------------------------

_default: RemoteSession | None = None
_lock = threading.Lock()


def default_remote() -> RemoteSession:
    """The session on ``$INSTRUCTO_URL`` with ``$INSTRUCTO_TOKEN``, connected on first use."""
    global _default
    with _lock:
        if _default is None or _default._closed:
            url, token = os.environ.get("INSTRUCTO_URL"), os.environ.get("INSTRUCTO_TOKEN")
            if not url or not token:
                raise ServiceError(
                    "set INSTRUCTO_URL and INSTRUCTO_TOKEN (both printed by `instructo serve`) to use the "
                    "functions of instructo.remote, or call instructo.connect(url, token)"
                )
            _default = RemoteSession(url, token)
        return _default


def close_default_remote() -> None:
    global _default
    with _lock:
        if _default is not None:
            _default.close()
            _default = None


def _on_default(name: str) -> Any:
    return forwarder(RemoteSession, name, default_remote)


pickup_brick = _on_default("pickup_brick")
drop_brick = _on_default("drop_brick")
move_hand = _on_default("move_hand")
move_by_object = _on_default("move_by_object")
save_last_n_tasks = _on_default("save_last_n_tasks")
do_skill_from_library = _on_default("do_skill_from_library")
show_last_n_tasks = _on_default("show_last_n_tasks")
stop = _on_default("stop")
undo = _on_default("undo")
skills = _on_default("skills")
state = _on_default("state")
translate = _on_default("translate")
say = _on_default("say")

#: What ``from instructo.remote import *`` gives: what ``from instructo import *`` gives, remotely.
__all__ = [
    "GraphError",
    "GraphUnavailableError",
    "InstructoError",
    "RemoteSession",
    "RobotError",
    "ServiceError",
    "SkillError",
    "TaskFailedError",
    "TaskResult",
    "ValidationError",
    "connect",
    "do_skill_from_library",
    "drop_brick",
    "move_by_object",
    "move_hand",
    "pickup_brick",
    "save_last_n_tasks",
    "say",
    "show_last_n_tasks",
    "skills",
    "state",
    "stop",
    "translate",
    "undo",
]
