"""The task controller's loop: poll the graph, tick the tree at a fixed rate, write back.

The graph is the only way in: instructions (stop and undo too) arrive as
Tasked events, and every status change, observation and camera frame goes
back to the graph. One task runs at a time, in the order the graph received
them. A task the controller was running when it died is marked failed at the
next start; queued tasks then run as usual.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from instructo.controller import display
from instructo.controller.observations import ObservationWriter
from instructo.controller.tree import MainTree
from instructo.errors import InstructoError, ValidationError
from instructo.kg.records import SkillKind, SkillRecord, TaskRecord, TaskStatus
from instructo.kg.store import GraphStore
from instructo.robot.interface import Robot
from instructo.skills.execution import Execution
from instructo.skills.steps import Step, flatten, validate_step
from instructo.storage.frames import FrameBound, prune

log = logging.getLogger(__name__)

STOP, UNDO = "stop", "undo"


@dataclass(frozen=True)
class TickRecord:
    """One control cycle while a task ran: which skill the tree selected."""

    tick: int
    wall_time: float
    task_seq: int
    step: int  # Algorithm 1's counter after the tick
    selected: str  # the running leaf, or what the Custom Skill node set up
    status: str  # the root's status
    duration_ms: float


@dataclass(frozen=True)
class ControllerStatus:
    running_task: int | None  # element id
    running_signature: str | None
    step: int
    steps: int
    queued: int
    ticks: int
    alive: bool


class TaskController:
    """Runs the Tasked events of one agent on one robot."""

    def __init__(
        self,
        store: GraphStore,
        robot: Robot,
        *,
        agent: str,
        rate_hz: float = 25.0,
        frames_dir: str | Path | None = None,
        frame_bound: FrameBound | None = None,
        observation_flush_s: float = 0.5,
        undo_depth: int = 50,
        on_finish: Callable[[TaskRecord], None] | None = None,
    ) -> None:
        self.store, self.robot, self.agent = store, robot, agent
        self.period = 1.0 / rate_hz
        self.frames_dir = Path(frames_dir) if frames_dir is not None else None
        self.frame_bound = frame_bound or FrameBound.from_env()  # frames_dir keeps the newest frames only
        self.observation_flush_s = observation_flush_s
        self.on_finish = on_finish
        self.tree = MainTree(robot)
        self.library: dict[str, SkillRecord] = {}
        self.queue: collections.deque[TaskRecord] = collections.deque()
        self.tick_log: collections.deque[TickRecord] = collections.deque(maxlen=5000)
        self._history: collections.deque[tuple[TaskRecord, Any]] = collections.deque(maxlen=undo_depth)
        self._observations = ObservationWriter(store, agent)
        self._unsubscribe: Callable[[], None] | None = None
        self._cursor = 0
        self._ticks = 0
        self._task: TaskRecord | None = None
        self._task_started = 0.0
        self._first_tick_latency: float | None = None
        self._snapshot: Any = None
        self._lock = threading.RLock()  # guards the tree between the loop and display calls
        self._stop_event = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_flush = time.monotonic()
        self.errors: collections.deque[str] = collections.deque(maxlen=100)

    # --- life -------------------------------------------------------------------------------

    def start(self) -> TaskController:
        """Recover from an earlier crash, then run the loop on its own thread."""
        self.reload_library()
        self.recover()
        self._unsubscribe = self.robot.subscribe(self._observations)
        self._thread = threading.Thread(target=self._run, name=f"controller-{self.agent}", daemon=True)
        self._thread.start()
        return self

    def close(self, timeout: float = 10.0) -> None:
        """Stop the loop; a running task is stopped and recorded as such."""
        self._stop_event.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        with self._lock:
            if self._task is not None:
                self._interrupt(TaskStatus.STOPPED, "the controller shut down while this task ran")
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        self._flush_observations(force=True)

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def recover(self) -> list[TaskRecord]:
        """Fail the tasks a dead controller left running; queue what is queued; set the cursor."""
        latest = self.store.last_tasks(1)
        self._cursor = latest[0].element_id if latest else 0
        failed = []
        for task in self.store.poll_tasks(0, agent=self.agent, statuses=[TaskStatus.RUNNING], limit=10_000):
            failed.append(
                self.store.update_task(
                    task.element_id,
                    TaskStatus.FAILED,
                    "interrupted: the controller stopped while this task was running",
                    finished=time.time(),
                )
            )
        queued = self.store.poll_tasks(0, agent=self.agent, statuses=[TaskStatus.QUEUED], limit=100_000)
        self.queue.extend(t for t in queued if t.element_id <= self._cursor)
        return failed

    def reload_library(self) -> None:
        self.library = {skill.name: skill for skill in self.store.library()}

    # --- what others may ask ----------------------------------------------------------------

    def status(self) -> ControllerStatus:
        with self._lock:
            execution = self.tree.current.execution
            return ControllerStatus(
                running_task=self._task.element_id if self._task else None,
                running_signature=self._task.signature if self._task else None,
                step=execution.step if execution else 0,
                steps=len(execution.steps) if execution else 0,
                queued=len(self.queue),
                ticks=self._ticks,
                alive=self.alive,
            )

    def tree_ascii(self) -> str:
        with self._lock:
            return display.ascii_tree(self.tree.root)

    def tree_dot(self) -> str:
        with self._lock:
            return display.dot_tree(self.tree.root)

    def tree_nodes(self) -> dict[str, Any]:
        with self._lock:
            return display.tree_nodes(self.tree.root)

    # --- the loop ---------------------------------------------------------------------------

    def _run(self) -> None:
        next_tick = time.monotonic()
        while not self._stop_event.is_set():
            try:
                self.cycle()
            except InstructoError as exc:  # the graph went away, most likely: keep trying
                self._note(f"control cycle failed: {exc}")
                self._stop_event.wait(0.5)
            except Exception as exc:  # a bug must not kill the robot's controller
                log.exception("control cycle crashed")
                self._note(f"internal error: {exc!r}")
                with self._lock:
                    if self._task is not None:
                        self._interrupt(TaskStatus.FAILED, f"internal error in the controller: {exc!r}")
                self._stop_event.wait(0.5)
            next_tick += self.period
            delay = next_tick - time.monotonic()
            if delay > 0:
                self._stop_event.wait(delay)
            else:
                next_tick = time.monotonic()  # running late: don't try to catch up

    def cycle(self) -> None:
        """One control cycle: poll, start the next task if idle, tick, finish, flush."""
        self._poll()
        with self._lock:
            if self._task is None:
                self._start_next()
            if self._task is not None:
                self._tick()
        self._flush_observations()

    def _poll(self) -> None:
        for task in self.store.poll_tasks(self._cursor, agent=self.agent):
            self._cursor = max(self._cursor, task.element_id)
            if task.status is not TaskStatus.QUEUED:
                continue
            if task.skill == STOP:
                with self._lock:
                    self._handle_stop(task)
            else:
                self.queue.append(task)

    def _start_next(self) -> None:
        while self.queue and self._task is None:
            task = self.queue.popleft()
            try:
                task = self.store.update_task(task.element_id, TaskStatus.RUNNING, started=time.time())
            except ValidationError:
                continue  # stopped or taken meanwhile
            self._task, self._task_started, self._first_tick_latency = task, time.monotonic(), None
            try:
                self._set_up(task)
            except InstructoError as exc:
                self._finish(TaskStatus.FAILED, str(exc))

    def _set_up(self, task: TaskRecord) -> None:
        """Read the task's context by path traversal (agent, skill parameters, objects and their
        latest observations) and set up its steps for the tree."""
        if task.skill == UNDO:
            self._undo()
            return
        context = self.store.task_context(task.element_id)
        skill = self.library.get(task.skill)
        if skill is None or skill.element_id != context.skill.element_id:
            self.reload_library()  # saved by another session since this one loaded the library
            skill = self.library.get(task.skill)
        if skill is None:
            raise ValidationError(f"unknown skill {task.skill!r}; the library has {sorted(self.library)}")
        steps = self._steps(task, skill)
        for step in steps:
            validate_step(step)
        self._snapshot = self.robot.snapshot()
        params = {**context.skill.params, **task.params}
        roles = {c.role: c.record.name for c in context.objects}
        self.tree.current.execution = Execution(task.element_id, task.signature, steps, roles, params)

    def _steps(self, task: TaskRecord, skill: SkillRecord) -> list[Step]:
        if skill.kind is SkillKind.BASE:
            return [Step(skill.name, skill.name, dict(task.params))]
        if skill.kind in (SkillKind.COMPOSITE, SkillKind.CUSTOM):
            return flatten(skill.children, {**skill.params, **task.params})
        raise ValidationError(f"{task.signature} is a {skill.kind.value} instruction; the controller runs none")

    def _tick(self) -> None:
        assert self._task is not None
        execution = self.tree.current.execution
        if execution is None:
            return
        start = time.perf_counter()
        status = self.tree.tick()
        self._ticks += 1
        if self._first_tick_latency is None:
            self._first_tick_latency = time.time() - self._task.timestamp
        leaf = self.tree.running_leaf()
        selected = leaf.name if leaf is not None else self.tree.root.tip().name if self.tree.root.tip() else ""
        self.tick_log.append(
            TickRecord(
                self._ticks,
                time.time(),
                self._task.seq,
                execution.step,
                selected,
                status.value,
                (time.perf_counter() - start) * 1000,
            )
        )
        if execution.failure is not None:
            self._interrupt(TaskStatus.FAILED, execution.failure)
        elif execution.succeeded:
            self._finish(TaskStatus.SUCCEEDED, "")
        elif status.value == "FAILURE":
            self._interrupt(TaskStatus.FAILED, "the task controller found nothing to run (steps left unrun)")

    # --- endings ----------------------------------------------------------------------------

    def _interrupt(self, status: TaskStatus, reason: str) -> None:
        """End the running task early: cancel its goal and hold the robot still."""
        execution = self.tree.current.execution
        self.tree.reset()
        self.robot.stop()
        self.tree.current.execution = execution  # its finished steps go on the record
        self._finish(status, reason)

    def _finish(self, status: TaskStatus, reason: str, extra: dict[str, Any] | None = None) -> None:
        task = self._task
        assert task is not None
        execution = self.tree.current.execution
        self.tree.reset()
        result: dict[str, Any] = dict(extra or {})
        if execution is not None:
            result["steps"] = [r.to_dict() for r in execution.results]
        if self._first_tick_latency is not None:
            result["first_tick_latency_s"] = round(self._first_tick_latency, 4)
        frame = self._save_frame(task)
        if frame:
            result["frame"] = frame
        if self._snapshot is not None and task.skill != UNDO:
            self._history.append((task, self._snapshot))
        self._snapshot = None
        self._flush_observations(force=True)
        self._task = None
        try:
            record = self.store.update_task(task.element_id, status, reason, finished=time.time(), result=result)
        except ValidationError as exc:  # stopped from elsewhere meanwhile
            self._note(f"could not record the end of task {task.seq}: {exc}")
            return
        if frame and self.frames_dir is not None:  # the oldest frames beyond the bound go; their records say so
            self.store.mark_frames_pruned([p.name for p in prune(self.frames_dir, self.frame_bound)])
        if self.on_finish is not None:
            self.on_finish(record)

    def _handle_stop(self, stop_task: TaskRecord) -> None:
        stopped = []
        if self._task is not None:
            stopped.append(self._task.seq)
            self._interrupt(TaskStatus.STOPPED, f"stopped by stop() (task #{stop_task.seq})")
        else:
            self.robot.stop()
        cancelled = []
        while self.queue:
            task = self.queue.popleft()
            try:
                self.store.update_task(
                    task.element_id,
                    TaskStatus.STOPPED,
                    f"cancelled by stop() (task #{stop_task.seq}) before it ran",
                    finished=time.time(),
                )
                cancelled.append(task.seq)
            except ValidationError:
                pass
        reason = (f"stopped task #{stopped[0]}" if stopped else "nothing was running") + (
            f"; cancelled queued tasks {', '.join(f'#{s}' for s in cancelled)}" if cancelled else ""
        )
        self.store.update_task(stop_task.element_id, TaskStatus.RUNNING, started=time.time())
        self.store.update_task(
            stop_task.element_id,
            TaskStatus.SUCCEEDED,
            reason,
            finished=time.time(),
            result={"stopped": stopped, "cancelled": cancelled},
        )

    def _undo(self) -> None:
        if not self._history:
            raise ValidationError(
                "nothing to undo: no robot task ran since this controller started (snapshots live in memory)"
            )
        undone, snapshot = self._history.pop()
        self.robot.restore(snapshot)
        self._finish(
            TaskStatus.SUCCEEDED,
            f"restored the scene to before task #{undone.seq} {undone.signature}",
            {"undid": undone.seq},
        )

    # --- helpers ----------------------------------------------------------------------------

    def _save_frame(self, task: TaskRecord) -> str | None:
        if self.frames_dir is None:
            return None
        try:
            from PIL import Image

            frame = self.robot.camera_frame()
            self.frames_dir.mkdir(parents=True, exist_ok=True)
            name = f"task-{task.seq:06d}.png"
            Image.fromarray(frame.image).save(self.frames_dir / name, optimize=False, compress_level=1)
            return name
        except Exception as exc:  # a missing picture must not fail the task
            self._note(f"no camera frame for task {task.seq}: {exc!r}")
            return None

    def _flush_observations(self, force: bool = False) -> None:
        now = time.monotonic()
        if force or now - self._last_flush >= self.observation_flush_s:
            self._last_flush = now
            self._observations.flush()

    def _note(self, message: str) -> None:
        log.warning(message)
        self.errors.append(message)
