"""Run the Python examples of a Markdown page, in order, in one namespace; check its quoted errors.

A page's ```` ```python ```` blocks run one after the other as one script would. An HTML comment
on the line before a block's fence changes how it runs:

    <!-- example: service -->        needs a running service: the page's context starts one first
    <!-- example: ros2 -->           needs ROS 2: runs where ``rclpy`` imports, else skipped (and reported)
    <!-- example: fails -->          may leave failed tasks (a demonstration of a failure)
    <!-- example: skip <reason> -->  not run; the reason is required (and shown in the test's output)

A ```` ```text ```` block quotes errors as ``>>> call`` followed by ``SomeError: message``; those
are compared with what the code says (``quoted_errors``, ``check_quoted_errors``).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

MARKS = ("service", "ros2", "fails", "skip")
_FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*([\w+-]*)")
_MARK = re.compile(r"^\s*<!--\s*example:\s*(\S+)\s*(.*?)\s*-->\s*$")
_PROMPT = re.compile(r"^>>> (.+)$")
_ERROR = re.compile(r"^(\w+Error): (.+)$")


class ExampleError(AssertionError):
    """A documentation example that does not do what its page says; names the page and the block."""


@dataclass(frozen=True)
class Block:
    """One fenced code block of a page."""

    page: str
    number: int  # 1, 2, ... among the page's blocks of the same language
    line: int  # 1-based line of its opening fence
    language: str
    code: str
    mark: str = ""  # one of MARKS, or ""
    note: str = ""  # the rest of the mark's comment (a skip's reason)

    @property
    def where(self) -> str:
        return f"{self.page}, {self.language} block {self.number} (line {self.line})"


@dataclass(frozen=True)
class QuotedError:
    """``>>> call`` and the error line a page shows under it."""

    page: str
    line: int
    call: str
    kind: str  # e.g. "ValidationError"
    message: str


class PageContext(Protocol):
    """What the harness needs around a page: a service on demand, and the page's failed tasks."""

    def start_service(self) -> None: ...

    def failed_tasks(self) -> Mapping[int, str]:
        """Every failed task of the page's graph so far: seq -> signature and reason."""
        ...


def blocks(text: str, page: str) -> list[Block]:
    """The fenced code blocks of a Markdown text, with the example mark just before each."""
    found: list[Block] = []
    counts: dict[str, int] = {}
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        opening = _FENCE.match(lines[i])
        if opening is None:
            i += 1
            continue
        indent, fence, language = opening.groups()
        start = i
        body: list[str] = []
        i += 1
        while i < len(lines) and not lines[i].strip().startswith(fence):
            body.append(lines[i][len(indent) :] if lines[i].startswith(indent) else lines[i])
            i += 1
        i += 1  # the closing fence
        mark, note = _mark_before(lines, start, page)
        counts[language] = counts.get(language, 0) + 1
        found.append(Block(page, counts[language], start + 1, language, "\n".join(body) + "\n", mark, note))
    return found


def _mark_before(lines: list[str], fence: int, page: str) -> tuple[str, str]:
    j = fence - 1
    while j >= 0 and not lines[j].strip():
        j -= 1
    if j < 0 or (match := _MARK.match(lines[j])) is None:
        return "", ""
    mark, note = match.groups()
    if mark not in MARKS:
        raise ExampleError(f"{page}, line {j + 1}: unknown example mark {mark!r}; known: {', '.join(MARKS)}")
    if mark == "skip" and not note:
        raise ExampleError(f"{page}, line {j + 1}: '<!-- example: skip -->' needs a reason after 'skip'")
    return mark, note


def ros2_available() -> bool:
    """Whether this Python has ROS 2's client library (looked up, not imported)."""
    import importlib.util

    return importlib.util.find_spec("rclpy") is not None


def python_blocks(text: str, page: str) -> list[Block]:
    return [b for b in blocks(text, page) if b.language == "python"]


def run_page(
    text: str,
    page: str,
    context: PageContext | None = None,
    namespace: dict[str, Any] | None = None,
    on_skip: Callable[[Block], None] | None = None,
) -> dict[str, Any]:
    """Run the page's Python blocks in order in one namespace; raise ``ExampleError`` at the first
    block that raises, or that leaves a failed task behind (unless marked ``fails``)."""
    namespace = {"__name__": "__main__"} if namespace is None else namespace
    allowed: set[int] = set()
    for block in python_blocks(text, page):
        if block.mark == "skip" or (block.mark == "ros2" and not ros2_available()):
            if on_skip is not None:
                on_skip(block)
            continue
        if block.mark == "service":
            if context is None:
                raise ExampleError(f"{block.where}: needs a service, and this run has no page context")
            context.start_service()
        known = set(context.failed_tasks()) if context is not None else set()
        try:
            exec(compile(block.code, f"<{block.where}>", "exec"), namespace)  # the docs' own code
        except BaseException as exc:
            raise ExampleError(f"{block.where} raised {type(exc).__name__}: {exc}") from exc
        if context is None:
            continue
        new = {seq: why for seq, why in context.failed_tasks().items() if seq not in known}
        if block.mark == "fails":
            allowed |= set(new)
        elif unexpected := {seq: why for seq, why in new.items() if seq not in allowed}:
            listed = "; ".join(f"#{seq} {why}" for seq, why in sorted(unexpected.items()))
            raise ExampleError(f"{block.where} left failed tasks: {listed}")
    return namespace


def quoted_errors(text: str, page: str) -> list[QuotedError]:
    """The ``>>> call`` / ``SomeError: message`` pairs of the page's text blocks."""
    found: list[QuotedError] = []
    for block in blocks(text, page):
        if block.language != "text":
            continue
        lines = block.code.splitlines()
        for k, line in enumerate(lines[:-1]):
            prompt, error = _PROMPT.match(line), _ERROR.match(lines[k + 1])
            if prompt and error:
                found.append(QuotedError(page, block.line + 1 + k, prompt.group(1), *error.groups()))
    return found


def check_quoted_errors(quoted: list[QuotedError], namespace: dict[str, Any]) -> None:
    """Evaluate each quoted call in ``namespace``; it must raise that error with that message."""
    for q in quoted:
        where = f"{q.page}, line {q.line}: {q.call}"
        try:
            value = eval(q.call, namespace)  # the docs' own code
        except Exception as exc:
            said = f"{type(exc).__name__}: {exc}"
            if said != f"{q.kind}: {q.message}":
                raise ExampleError(f"{where}\n  the page says: {q.kind}: {q.message}\n  the code says: {said}") from exc
        else:
            raise ExampleError(f"{where}: the page says it raises {q.kind}, but it returned {value!r}")
