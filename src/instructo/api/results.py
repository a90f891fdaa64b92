"""What instruction calls return: plain, frozen data with a readable face."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from instructo.kg.codec import iso_time
from instructo.kg.records import TaskRecord, TaskStatus


@dataclass(frozen=True, repr=False)
class TaskResult:
    """The outcome of one instruction: status, reason, duration, the camera frame after it, and its
    ``value``: plain data some instructions give (``locate``: the object's pose, key point and
    affordances, in metres), None for the others."""

    seq: int
    element_id: int
    signature: str
    status: TaskStatus  # queued | running | succeeded | failed | stopped (a str enum)
    reason: str
    duration: float | None  # s, wall clock, from start to finish
    timestamp: float  # when the graph received it, UNIX epoch s
    frame: Path | None = None  # PNG of the workspace camera after the step
    steps: tuple[Mapping[str, Any], ...] = ()
    details: Mapping[str, Any] = field(default_factory=dict)
    value: Any = None
    warnings: tuple[str, ...] = ()  # what the task did beyond its instruction: "yellow moved 28.3 cm during this task"

    @classmethod
    def from_record(cls, task: TaskRecord, frames_dir: Path | None) -> TaskResult:
        frame, steps, details = task_outcome(task, frames_dir)
        return cls(
            seq=task.seq,
            element_id=task.element_id,
            signature=task.signature,
            status=task.status,
            reason=task.reason,
            duration=task.duration,
            timestamp=task.timestamp,
            frame=frame,
            steps=steps,
            details=details,
            value=task_value(task),
            warnings=tuple(task.warnings),
        )

    @property
    def ok(self) -> bool:
        """Succeeded, whatever the warnings (``strict=True`` fails a task with warnings)."""
        return self.status is TaskStatus.SUCCEEDED

    def image(self) -> Any:
        """The camera frame as an H x W x 3 uint8 array (None if there is none)."""
        if self.frame is None:
            return None
        import numpy as np
        from PIL import Image

        return np.asarray(Image.open(self.frame).convert("RGB"))

    def _repr_png_(self) -> bytes | None:  # notebooks show the frame
        return self.frame.read_bytes() if self.frame is not None else None

    def to_dict(self) -> dict[str, Any]:
        return {
            "seq": self.seq,
            "element_id": self.element_id,
            "signature": self.signature,
            "status": self.status.value,
            "reason": self.reason,
            "duration": self.duration,
            "timestamp": self.timestamp,
            "frame": str(self.frame) if self.frame else None,
            "steps": [dict(s) for s in self.steps],
            "details": dict(self.details),
            "value": self.value,
            "warnings": list(self.warnings),
        }

    def __str__(self) -> str:
        text = f"#{self.seq} {self.signature}: {self.status.value}"
        if self.reason:
            text += f": {self.reason}"
        if self.duration is not None:
            text += f" ({self.duration:.1f} s)"
        if self.warnings:
            text += "; warning: " + "; ".join(self.warnings)
        return text

    def __repr__(self) -> str:
        return f"<TaskResult {self}>"


def task_outcome(
    task: TaskRecord, frames_dir: Path | None
) -> tuple[Path | None, tuple[Mapping[str, Any], ...], dict[str, Any]]:
    """What the controller wrote on a finished task: its frame file (if it exists in ``frames_dir``),
    its step results, and any other details (``frame_pruned``: when a frame bound deleted its frame)."""
    name = task.result.get("frame")
    frame = frames_dir / str(name) if name and frames_dir is not None else None
    details = {k: v for k, v in task.result.items() if k not in ("frame", "steps", "value")}
    if task.frame_pruned is not None:
        details["frame_pruned"] = iso_time(task.frame_pruned)
        frame = None
    return (frame if frame is not None and frame.is_file() else None), tuple(task.result.get("steps", ())), details


def task_value(task: TaskRecord) -> Any:
    """The task's value as the controller wrote it (plain data), or None."""
    return task.result.get("value")


class Table(list[dict[str, Any]]):
    """A list of plain dicts that shows itself as an aligned table (under its ``title``, if any)."""

    def __init__(self, rows: Sequence[Mapping[str, Any]], columns: Sequence[str], *, title: str = "") -> None:
        super().__init__(dict(r) for r in rows)
        self.columns = list(columns)
        self.title = title

    def __str__(self) -> str:
        table = format_rows(self, self.columns)
        return f"{self.title}:\n{table}" if self.title else table

    def __repr__(self) -> str:
        return str(self)


def format_rows(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    *,
    cell: Callable[[Any], str] | None = None,
    footer: str | None = None,
) -> str:
    """Rows as an aligned text table (the one table formatter: history, skills, graph queries).

    ``cell``: how a value is shown (default: short, one decimal); ``footer``: a last line, e.g. the count."""
    show = cell or _cell
    cells = [list(columns)] + [[show(row.get(c)) for c in columns] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(columns))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    if footer is not None:
        return "\n".join([*lines, footer])
    return "\n".join(lines) if rows else lines[0] + "\n(none)"


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.1f}"
    text = str(value)
    return text if len(text) <= 70 else text[:67] + "..."
