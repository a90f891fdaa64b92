"""A bound on a folder of camera frames: the newest kept, the oldest deleted beyond a count or a size.

``prune(folder, bound)`` is called after each new frame (the task controller's data folder, the
remote client's cache). It knows nothing of the graph: it returns the paths it deleted, and the
caller records that (``GraphStore.frames.mark_pruned``). The newest frame is always kept, even
if it alone is larger than ``max_bytes``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from instructo.errors import ValidationError

DEFAULT_MAX_COUNT = 500
DEFAULT_MAX_MB = 200.0
MAX_COUNT_ENV, MAX_MB_ENV = "INSTRUCTO_MAX_FRAMES", "INSTRUCTO_MAX_FRAME_MB"


@dataclass(frozen=True)
class FrameBound:
    """How many frames a folder keeps (``max_count``) and their total size (``max_bytes``, bytes).

    ``None`` lifts that bound. ``FrameBound.from_env()`` reads ``INSTRUCTO_MAX_FRAMES`` and
    ``INSTRUCTO_MAX_FRAME_MB`` (megabytes; ``none`` or ``0`` lifts it): by default 500 frames, 200 MB.
    """

    max_count: int | None = DEFAULT_MAX_COUNT
    max_bytes: int | None = int(DEFAULT_MAX_MB * 1_000_000)

    def __post_init__(self) -> None:
        for name, value in (("max_count", self.max_count), ("max_bytes", self.max_bytes)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
                raise ValidationError(f"{name} must be a whole number >= 1 or None, got {value!r}")

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None) -> FrameBound:
        env = os.environ if environ is None else environ
        count = _number(env.get(MAX_COUNT_ENV), MAX_COUNT_ENV, DEFAULT_MAX_COUNT)
        megabytes = _number(env.get(MAX_MB_ENV), MAX_MB_ENV, DEFAULT_MAX_MB)
        return cls(
            max_count=int(count) if count is not None else None,
            max_bytes=max(1, int(megabytes * 1_000_000)) if megabytes is not None else None,
        )


def _number(text: str | None, name: str, default: float) -> float | None:
    if text is None or not text.strip():
        return default
    if text.strip().lower() in ("none", "0"):
        return None
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0 or value != value or value == float("inf"):
        raise ValidationError(f"{name} must be a positive number, 0 or 'none' (no bound), got {text!r}")
    return value


def prune(folder: str | os.PathLike[str], bound: FrameBound, pattern: str = "*.png") -> list[Path]:
    """Delete the oldest frames of ``folder`` beyond ``bound``; the deleted paths, oldest first.

    Age is the file's modification time, then its name (``task-000042.png`` sorts by task).
    A frame another process deleted meanwhile is skipped; a missing folder holds nothing."""
    frames: list[tuple[int, str, int, Path]] = []
    try:
        entries = list(Path(folder).glob(pattern))
    except FileNotFoundError:
        return []
    for path in entries:
        try:
            stat = path.stat()
        except FileNotFoundError:
            continue
        frames.append((stat.st_mtime_ns, path.name, stat.st_size, path))
    frames.sort(reverse=True)  # newest first
    kept_count = kept_bytes = 0
    doomed: list[Path] = []
    for _, _, size, path in frames:
        fits = not doomed and (
            (bound.max_count is None or kept_count < bound.max_count)
            and (bound.max_bytes is None or kept_bytes + size <= bound.max_bytes)
        )
        if fits or kept_count == 0:  # the newest frames, and always the newest one
            kept_count += 1
            kept_bytes += size
        else:
            doomed.append(path)
    deleted: list[Path] = []
    for path in reversed(doomed):  # oldest first
        try:
            path.unlink()
        except FileNotFoundError:
            continue
        deleted.append(path)
    return deleted
