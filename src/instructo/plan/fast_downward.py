"""Fast Downward, kept warm: its translator in one worker process that imports it once, its search per call.

unified-planning's Fast Downward engine starts two Python interpreters for every plan (Fast Downward's
driver, then its translator), and measured here those start-ups were about 250 ms of the 290 ms a
six-brick tower took; the translation itself takes about 40 ms and the A* search 5 ms. So the problem is
still modelled and written as PDDL by unified-planning, and Fast Downward's own two parts run as they do
under its driver, without the interpreters' start-up:

    unified-planning Problem
        │ PDDLWriter: domain and problem text, and the names it gave each action and object
        ▼
    translator process       plan/translator.py, started at the first plan and kept, with Fast
        │                    Downward's translator (the fast-downward-translate package) imported;
        │                    its prints go to /dev/null there, never to the user's terminal
        ▼
    SAS task text
        │ the search binary of the up-fast-downward wheel, on stdin (astar(lmcut()): fewest actions)
        ▼
    plan file "(action obj ...)" lines, read back by unified-planning's PDDLReader

The exit codes are Fast Downward's (driver/returncodes.py); a search that runs out of time is killed.
"""

from __future__ import annotations

import atexit
import contextlib
import importlib.resources
import json
import os
import select
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from unified_planning.io import PDDLReader, PDDLWriter
from unified_planning.model import Problem
from unified_planning.plans import SequentialPlan

from instructo.errors import PlanningError

#: Fast Downward's search configurations: A* with the LM-cut heuristic (optimal: fewest actions), and
#: greedy best-first search with the FF heuristic and its preferred operators (fast, not shortest).
OPTIMAL_SEARCH = ("--search", "astar(lmcut())")
SATISFICING_SEARCH = ("--evaluator", "hff=ff()", "--search", "lazy_greedy([hff], preferred=[hff])")

# Fast Downward's exit codes (driver/returncodes.py) for the outcomes a caller tells apart.
_PLAN_FOUND = 0
_UNSOLVABLE = (10, 11)  # proven: by the translator, by the search
_UNSOLVED_INCOMPLETE = 12
_OUT_OF_TIME = (21, 23)
_OUT_OF_MEMORY = (20, 22)


@dataclass(frozen=True)
class Outcome:
    """What a search ended with: a plan, or ``status`` ``unsolvable`` / ``timeout`` with no plan."""

    status: str
    plan: SequentialPlan | None
    search_log: str


def solve(problem: Problem, search: tuple[str, ...], timeout: float) -> Outcome:
    """Translate and search ``problem`` with Fast Downward within ``timeout`` seconds in all."""
    writer = PDDLWriter(problem)
    sas = _translator().translate(writer.get_domain(), writer.get_problem(), timeout)
    with tempfile.TemporaryDirectory(prefix="instructo-plan-") as folder:
        plan_file = os.path.join(folder, "plan")
        try:
            finished = subprocess.run(
                [str(_search_binary()), *search, "--internal-plan-file", plan_file],
                input=sas,
                capture_output=True,
                text=True,
                timeout=timeout,
                cwd=folder,
                check=False,
            )
        except subprocess.TimeoutExpired:
            return Outcome("timeout", None, "")
        log = finished.stdout + finished.stderr
        if finished.returncode == _PLAN_FOUND:
            with open(plan_file) as found:
                plan = PDDLReader(problem.environment).parse_plan_string(problem, found.read(), writer.get_item_named)
            assert isinstance(plan, SequentialPlan)
            return Outcome("solved", plan, log)
    if finished.returncode in _UNSOLVABLE or finished.returncode == _UNSOLVED_INCOMPLETE:
        return Outcome("unsolvable", None, log)
    if finished.returncode in _OUT_OF_TIME:
        return Outcome("timeout", None, log)
    if finished.returncode in _OUT_OF_MEMORY:
        raise PlanningError("Fast Downward's search ran out of memory", kind="planner")
    raise PlanningError(
        f"Fast Downward's search failed (exit {finished.returncode}): {log.strip()[-400:]}", kind="planner"
    )


def _search_binary() -> Path:
    # The wheel's own build; up-fast-downward's driver finds it at the same place.
    binary = importlib.resources.files("up_fast_downward") / "downward" / "builds" / "release" / "bin" / "downward"
    if not binary.is_file():
        raise PlanningError(
            f"Fast Downward's search binary is missing at {binary}: reinstall (make install)", kind="planner"
        )
    return Path(str(binary))


class _Translator:
    """The translator's process (plan/translator.py), started at the first call; calls queue up."""

    def __init__(self) -> None:
        self._process: subprocess.Popen[str] | None = None
        self._lock = threading.Lock()

    def translate(self, domain: str, problem: str, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        with self._lock:
            process = self._running(deadline)
            assert process.stdin is not None
            try:
                process.stdin.write(json.dumps({"domain": domain, "problem": problem}) + "\n")
                process.stdin.flush()
            except BrokenPipeError:
                self._discard()
                stopped = "Fast Downward's translator stopped; the next plan starts it again"
                raise PlanningError(stopped, kind="planner") from None
            answer = self._answer(process, deadline)
        if "error" in answer:
            raise PlanningError(f"Fast Downward's translator refused the problem: {answer['error']}", kind="planner")
        return str(answer["sas"])

    def _running(self, deadline: float) -> subprocess.Popen[str]:
        if self._process is not None and self._process.poll() is None:
            return self._process
        self._discard()  # one that died between plans: its pipes
        # -P: the script's folder (which holds this module, fast_downward.py) is not put on sys.path
        self._process = subprocess.Popen(
            [sys.executable, "-P", str(_WORKER)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        self._answer(self._process, deadline)  # {"ready": true} once the translator is imported
        return self._process

    def _answer(self, process: subprocess.Popen[str], deadline: float) -> dict[str, object]:
        assert process.stdout is not None
        ready, _, _ = select.select([process.stdout], [], [], max(0.0, deadline - time.monotonic()))
        line = process.stdout.readline() if ready else ""
        if not line:
            self._discard()
            if ready:
                raise PlanningError("Fast Downward's translator stopped; the next plan starts it again", kind="planner")
            raise PlanningError("Fast Downward's translator took longer than the planning time allowed", kind="timeout")
        answer: dict[str, object] = json.loads(line)
        return answer

    def stop(self) -> None:
        """End the process: it exits at the end of its input (and is killed if it does not)."""
        with self._lock:
            self._discard(gracefully=True)

    def _discard(self, gracefully: bool = False) -> None:
        process, self._process = self._process, None
        if process is None:
            return
        with contextlib.suppress(OSError):  # a dead reader: what was left in the buffer is moot
            if process.stdin is not None:
                process.stdin.close()
        try:
            process.wait(timeout=2.0 if gracefully and process.poll() is None else 0.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        if process.stdout is not None:
            process.stdout.close()


_WORKER = Path(__file__).with_name("translator.py")
_TRANSLATOR = _Translator()


atexit.register(_TRANSLATOR.stop)


def _translator() -> _Translator:
    return _TRANSLATOR


def stop_translator() -> None:
    """Stop the translator's process now (it stops by itself at exit, and starts again at the next plan)."""
    _TRANSLATOR.stop()
