"""Every Python example of README.md and docs/*.md runs, on the real twin, each page from a fresh scene.

A page runs as one script: its blocks in order, in one namespace, with ``from instructo import *``
bound to a fresh Session (the test run's twin, back at its start; a graph and a data folder of the
page's own; the working directory a temporary one). A block marked ``<!-- example: service -->``
gets a real service on that session first (INSTRUCTO_URL and INSTRUCTO_TOKEN set). A block that
raises, or that leaves a failed task behind, fails the page, naming the block.
"""

from __future__ import annotations

import os
import shutil
import uuid
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

import pytest

from instructo.api.default import set_default_session
from instructo.api.session import Session
from instructo.kg import EmbeddedServer
from instructo.kg.records import TaskStatus
from instructo.robot.twin import DrakeTwin

from ..server.running import TOKEN, ThreadService
from .harness import Block, ExampleError, check_quoted_errors, python_blocks, quoted_errors, run_page

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
WITH_EXAMPLES = [p for p in PAGES if python_blocks(p.read_text(), p.name)]
WITH_ERRORS = [p for p in PAGES if quoted_errors(p.read_text(), p.name)]


def _page_id(path: Path) -> str:
    return str(path.relative_to(ROOT))


class TwinPage:
    """A fresh scene for one page: the session twin restored, a Session of the page's own as the default."""

    def __init__(
        self,
        twin: tuple[DrakeTwin, Any],
        graph_server: EmbeddedServer,
        folder: Path,
        monkeypatch: pytest.MonkeyPatch,
    ) -> None:
        self.twin, self.start = twin
        self.graph = f"falkordb+unix://{graph_server.socket_path}?graph=docs-{uuid.uuid4().hex[:12]}"
        self.folder, self.monkeypatch = folder, monkeypatch
        self.session: Session | None = None
        self.service: ThreadService | None = None
        self.remote_cache = Path(os.environ.get("INSTRUCTO_CACHE") or Path.home() / ".cache" / "instructo")

    def __enter__(self) -> TwinPage:
        self.twin.stop()
        self.twin.restore(self.start)
        data = self.folder / ".instructo"
        self.monkeypatch.chdir(self.folder)
        self.monkeypatch.setenv("INSTRUCTO_DATA_DIR", str(data))
        self.monkeypatch.setenv("INSTRUCTO_CACHE", str(self.remote_cache))  # the converted Panda, shared
        self.monkeypatch.delenv("INSTRUCTO_GRAPH", raising=False)
        self.session = Session(data_dir=data, graph=self.graph, robot=self.twin)
        set_default_session(self.session)
        return self

    def start_service(self) -> None:
        if self.service is None:
            assert self.session is not None
            self.service = ThreadService(self.session).__enter__()
            self.monkeypatch.setenv("INSTRUCTO_URL", self.service.url)
            self.monkeypatch.setenv("INSTRUCTO_TOKEN", TOKEN)

    def failed_tasks(self) -> dict[int, str]:
        assert self.session is not None
        tasks = self.session.local.store.poll_tasks(0, statuses=[TaskStatus.FAILED], limit=10_000)
        return {t.seq: f"{t.signature}: {t.reason}" for t in tasks}

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        from instructo.remote import close_default_remote

        close_default_remote()
        if self.service is not None:
            port = self.service.url.rsplit(":", 1)[1]
            self.service.__exit__(None, None, None)
            shutil.rmtree(self.remote_cache / "remote-frames" / f"127.0.0.1_{port}", ignore_errors=True)
        if set_default_session(None) is not self.session:
            raise AssertionError("an example replaced the default session")
        assert self.session is not None
        store = self.session.local.store
        self.session.close()
        store._backend.drop_graph()  # the page's graph, in the test run's server
        self.twin.stop()
        self.twin.restore(self.start)


@pytest.fixture
def page_context(
    session_twin: tuple[DrakeTwin, Any], graph_server: EmbeddedServer, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> Callable[[], TwinPage]:
    def make() -> TwinPage:
        return TwinPage(session_twin, graph_server, tmp_path, monkeypatch)

    return make


@pytest.mark.slow
@pytest.mark.parametrize("page", WITH_EXAMPLES, ids=_page_id)
def test_page_examples_run_on_the_twin(page: Path, page_context: Any) -> None:
    skipped: list[Block] = []
    with page_context() as context:
        run_page(page.read_text(), _page_id(page), context, on_skip=skipped.append)
    for block in skipped:
        print(f"skipped {block.where}: {block.note or 'ROS 2 (rclpy) is not installed here'}")


@pytest.mark.parametrize("page", WITH_ERRORS, ids=_page_id)
def test_quoted_errors_are_the_ones_the_code_gives(page: Path, page_context: Any) -> None:
    with page_context():
        namespace: dict[str, Any] = {}
        exec("from instructo import *", namespace)
        check_quoted_errors(quoted_errors(page.read_text(), _page_id(page)), namespace)


def test_the_docs_quote_errors_and_run_examples() -> None:
    """The pages the harness reads are there: a renamed folder must not make it pass vacuously."""
    assert len(WITH_EXAMPLES) >= 6, [p.name for p in WITH_EXAMPLES]
    assert WITH_ERRORS, "no page quotes an error under '>>> call' any more"


# --- the harness itself ------------------------------------------------------------------------

BROKEN = """# A page

Some words.

```python
x = 1
```

```sh
not python: never run
```

```python
y = x + 1
y.upper()
```
"""


def test_a_broken_example_fails_naming_its_page_and_block() -> None:
    with pytest.raises(ExampleError, match=r"broken\.md, python block 2 \(line 13\) raised AttributeError"):
        run_page(BROKEN, "broken.md")


@pytest.mark.slow
def test_an_example_whose_task_fails_on_the_twin_fails_its_page(page_context: Any) -> None:
    page = "```python\nfrom instructo import *\nr = move_hand(translation=[0, 0, -40])  # into the table\n```\n"
    with page_context() as context, pytest.raises(ExampleError) as failed:
        run_page(page, "broken.md", context)
    assert str(failed.value).startswith("broken.md, python block 1 (line 1) left failed tasks: #1 move_hand(")
    with page_context() as context:  # marked, the same block passes
        namespace = run_page("<!-- example: fails -->\n" + page, "marked.md", context)
        assert namespace["r"].status == "failed"


def test_examples_share_one_namespace_in_order() -> None:
    namespace = run_page("```python\nx = 2\n```\n\n```python\nx *= 21\n```\n", "ok.md")
    assert namespace["x"] == 42


def test_a_skip_needs_a_reason_and_an_unknown_mark_is_refused() -> None:
    with pytest.raises(ExampleError, match="needs a reason"):
        run_page("<!-- example: skip -->\n```python\nraise SystemExit\n```\n", "skip.md")
    with pytest.raises(ExampleError, match="unknown example mark 'later'"):
        run_page("<!-- example: later -->\n```python\npass\n```\n", "mark.md")
    skipped: list[Block] = []
    run_page("<!-- example: skip needs a GPU -->\n```python\nraise SystemExit\n```\n", "gpu.md", on_skip=skipped.append)
    assert [b.note for b in skipped] == ["needs a GPU"]


def test_a_ros2_block_runs_only_where_ros2_is(monkeypatch: pytest.MonkeyPatch) -> None:
    from . import harness

    page = "<!-- example: ros2 -->\n```python\nran = True\n```\n"
    for available in (False, True):
        monkeypatch.setattr(harness, "ros2_available", lambda available=available: available)
        skipped: list[Block] = []
        namespace = run_page(page, "ros.md", on_skip=skipped.append)
        assert namespace.get("ran", False) is available and len(skipped) == (not available)


class _Tasks:
    def __init__(self) -> None:
        self.failed: dict[int, str] = {}
        self.services = 0

    def start_service(self) -> None:
        self.services += 1

    def failed_tasks(self) -> dict[int, str]:
        return dict(self.failed)


def test_a_failed_task_fails_the_page_unless_the_block_is_marked_fails() -> None:
    tasks = _Tasks()
    namespace = {"tasks": tasks}
    page = "```python\ntasks.failed[3] = 'drop_brick(): failed: nothing held'\n```\n"
    with pytest.raises(ExampleError, match=r"python block 1 \(line 1\) left failed tasks: #3 drop_brick"):
        run_page(page, "t.md", tasks, dict(namespace))
    tasks.failed.clear()
    marked = "<!-- example: fails -->\n" + page + "<!-- example: service -->\n```python\npass\n```\n"
    run_page(marked, "t.md", tasks, dict(namespace))
    assert tasks.services == 1


def test_a_quoted_error_must_be_the_one_the_code_gives() -> None:
    page = "```text\n>>> int('x')\nValueError: invalid literal for int() with base 10: 'x'\n```\n"
    check_quoted_errors(quoted_errors(page, "e.md"), {})
    wrong = page.replace("base 10", "base 16")
    with pytest.raises(ExampleError, match=r"e\.md, line 2: int\('x'\)\n  the page says: ValueError"):
        check_quoted_errors(quoted_errors(wrong, "e.md"), {})
    with pytest.raises(ExampleError, match="but it returned 1"):
        check_quoted_errors(quoted_errors("```text\n>>> int('1')\nValueError: no\n```\n", "e.md"), {})
