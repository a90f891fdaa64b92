"""The task controller's loop: poll the graph, tick the tree at a fixed rate, write back.

A new task wakes the loop at once: the graph's writer announces it (``GraphStore.watch_tasks``,
the graph server's pub/sub) and the loop runs a cycle without waiting out its period. The
announcement only shortens the wait: the loop polls the graph every cycle as the paper's
controller does, so a task whose announcement was lost (or a graph without announcements)
starts at the next cycle all the same.

The graph is the only way in: instructions (stop and undo too) arrive as Tasked events,
and every status change, observation and camera frame goes back to the graph. One task
runs at a time, in the order the graph received them. A task the controller was running
when it died is marked failed at the next start; queued tasks then run as usual.

How the parts fit; ``cycle()`` runs on the loop's thread at ``rate_hz``::

    graph ──poll──► TaskQueue ──take──► set up ──────► MainTree ◄── tick, outcome (each cycle)
      ▲               │ a stop: end the   │ UndoHistory.before   │ end()
      │               │ running task,     │ (snapshot)           ▼
      │               │ cancel the queue  ▼                UndoHistory.after
      │               ▼                                        │
      ├── ending ◄─── FrameRecorder's thread: render, save ◄───┘
      │               (the next task starts once it is recorded)
      └── batches ◄── WorldModel ◄── robot.subscribe, the tree's readings and sightings

Pausing (``controller/stepping.py`` keeps the state): ``pause()`` cancels the running goal (the
robot holds still within a tick) and stops ticking, the task ``paused`` in the graph; ``resume()``
sends the same goal again and ticks on; ``step()`` and breakpoints pause the task when the Custom
Skill node has set up a step and before it runs. The tree records its status changes
(``TreeRecorder``), written on the task in batches with the observations' cadence and at its end.

``MainTree`` holds its own lock (a tick against a display of the tree from another
thread). The camera render and the graph write of a task's ending happen on the frame
recorder's thread, so a slow render holds up neither the cycles nor ``tree_ascii()``.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from instructo.controller.bystanders import Bystanders
from instructo.controller.frames import FrameRecorder
from instructo.controller.queue import TaskQueue
from instructo.controller.stepping import Stepping
from instructo.controller.tree import MainTree
from instructo.controller.undo import UndoHistory
from instructo.errors import GraphUnavailableError, InstructoError, ValidationError
from instructo.kg import Listener
from instructo.kg.records import NodeEvent, SkillKind, SkillRecord, TaskRecord, TaskStatus
from instructo.kg.store import GraphStore
from instructo.robot.interface import GoalHandle, PerceivedObject, PerceptionGoal, Robot
from instructo.skills.clearance import GraphSurroundings
from instructo.skills.execution import Execution
from instructo.skills.library import Control, control_of
from instructo.skills.steps import Step, flatten, validate_step
from instructo.skills.world import WorldModel
from instructo.storage.frames import FrameBound, prune

log = logging.getLogger(__name__)

__all__ = ["ControllerStatus", "TaskController", "TickRecord"]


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
    recording_ms: float = 0.0  # of which: finding the tree's status changes (recording.py)
    changes: int = 0  # how many node status changes the tick recorded


@dataclass(frozen=True)
class ControllerStatus:
    running_task: int | None  # element id
    running_signature: str | None
    step: int
    steps: int
    queued: int
    ticks: int
    alive: bool
    paused: str | None = None  # why the held task is paused (None: it is not)
    breakpoints: tuple[str, ...] = ()  # "PileBrickOnBrick step 2 'Move by object'", ...
    step_names: tuple[str, ...] = ()  # the running task's steps, in order (Algorithm 1's)


@dataclass
class _Run:
    """The task the controller holds: running in the tree until ``ending`` is set, then being
    recorded (frame and graph) until ``ending`` is done."""

    task: TaskRecord
    first_tick_latency: float | None = None  # s from the Tasked event to the end of its first tick
    first_tick_start: float | None = None  # s from the Tasked event to the start of that tick
    fresh_reading: bool = False  # set-up has just read the robot: the tick in the same cycle ticks on it
    ending: Future[None] | None = None
    bystanders: Bystanders | None = None  # the scene as the task started, once it is set up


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
        recording_flush_s: float = 0.5,
        undo_depth: int = 50,
        undo_dir: str | Path | None = None,
        on_finish: Callable[[TaskRecord], None] | None = None,
        notifications: bool = True,
    ) -> None:
        """``notifications``: wake on the graph's announcement of a new task (else poll only).
        ``on_finish`` is called with each finished task's record, on the frame recorder's
        thread when frames are saved (``frames_dir``), else on the loop's. ``undo_dir``: where the
        snapshot before each task is kept (the newest ``undo_depth``), so undo works after a restart."""
        self.store, self.robot, self.agent = store, robot, agent
        self.period = 1.0 / rate_hz
        self.frames_dir = Path(frames_dir) if frames_dir is not None else None
        self.frame_bound = frame_bound or FrameBound.from_env()  # frames_dir keeps the newest frames only
        self.on_finish = on_finish
        self.notifications = notifications
        self.world = WorldModel(store.observations, agent, observation_flush_s)
        self.tree = MainTree(robot, GraphSurroundings(store, before_read=self.world.flush), world=self.world)
        self.queue = TaskQueue(store, agent, self._jumps_queue)
        self.stepping = Stepping()
        self.recording_flush_s = recording_flush_s
        self.recording_writes_ms: collections.deque[float] = collections.deque(maxlen=5000)
        # batches a write could not store, to try again (appended by the recorder's thread, taken by the loop's)
        self._unwritten: collections.deque[tuple[int, list[NodeEvent]]] = collections.deque()
        self._recording_due = 0.0
        self.history = UndoHistory(robot, undo_depth, undo_dir)
        self.frames = FrameRecorder(robot, self.frames_dir, self._note)
        self.library: dict[str, SkillRecord] = {}
        self.tick_log: collections.deque[TickRecord] = collections.deque(maxlen=5000)
        self.errors: collections.deque[str] = collections.deque(maxlen=100)
        self._unsubscribe: Callable[[], None] | None = None
        self._listener: Listener | None = None  # the graph's announcements of new tasks
        self._run: _Run | None = None
        self._ticks = 0
        self._cycle_lock = threading.Lock()  # one control cycle at a time, whoever calls cycle()
        self._stop_event = threading.Event()
        # run the next cycle now: a task's ending was recorded, or the graph announced a new task
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None
        self.survey_s = 0.0

    # --- life -------------------------------------------------------------------------------

    def start(self) -> TaskController:
        """Recover from an earlier crash, look at the workspace, then run the loop on its own thread."""
        self.reload_library()
        if self.notifications:  # before recover() sets the cursor: no task falls between the two
            try:
                self._listener = self.store.watch_tasks(self.agent, self._wake.set)
            except GraphUnavailableError as exc:  # polling alone still finds every task
                self._note(f"no announcements of new tasks (polling only): {exc}")
        self.recover()
        surveyed = time.perf_counter()
        self.survey()
        self.survey_s = time.perf_counter() - surveyed  # wall s the first look took (bench/evaluate.py)
        self._unsubscribe = self.robot.subscribe(self.world)
        self._thread = threading.Thread(target=self._loop, name=f"controller-{self.agent}", daemon=True)
        self._thread.start()
        return self

    def close(self, timeout: float = 10.0) -> None:
        """Stop the loop; a running task is stopped and recorded as such."""
        self._stop_event.set()
        self._wake.set()
        if self._listener is not None:
            self._listener.close()
            self._listener = None
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        with self._cycle_lock:
            if self._running:
                self._end(TaskStatus.STOPPED, "the controller shut down while this task ran", interrupt=True)
        self.frames.close()
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        self.world.flush()

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def survey(self, timeout: float = 5.0) -> dict[str, str]:
        """Locate every object once, before any task moves the arm in front of one: each sighting
        goes to the world model (and the graph), so a brick the arm hides later is still known
        where the camera last saw it. Returns the objects it could not locate, with why."""
        missed, reading = {}, self.robot.observe()  # nothing moves while it looks
        for spec in self.robot.objects():
            goal = PerceptionGoal(spec.name, last_seen=tuple(sorted(self.world.last_seen().items())))
            result = self.robot.perception.send_goal(goal).result(timeout)
            if result is not None and result.succeeded and isinstance(result.value, PerceivedObject):
                self.world.sighted(result.value, reading)
            else:
                missed[spec.name] = result.reason if result is not None else f"no answer within {timeout} s"
        for name, why in missed.items():
            log.info("survey: %s not located: %s", name, why)
        self.world.flush()  # in the graph before the first task
        return missed

    def recover(self) -> list[TaskRecord]:
        """Fail the tasks a dead controller left running; queue what is queued; set the cursor."""
        return self.queue.recover()

    def control(self, skill: str) -> Control | None:
        """What the controller does for a control skill (its library record says), None for other skills."""
        return control_of(self.library.get(skill))

    def _jumps_queue(self, skill: str) -> bool:
        control = self.control(skill)
        return control is not None and control.immediate

    def reload_library(self) -> None:
        self.library = {skill.name: skill for skill in self.store.library()}

    # --- what others may ask ----------------------------------------------------------------

    def status(self) -> ControllerStatus:
        """The task held (running, or its ending being recorded), its step, the queue's length."""
        run, progress = self._run, self.tree.progress()
        if run is not None and run.ending is not None and run.ending.done():
            run = None
        return ControllerStatus(
            running_task=run.task.element_id if run else None,
            running_signature=run.task.signature if run else None,
            step=progress.step if progress else 0,
            steps=progress.steps if progress else 0,
            queued=len(self.queue),
            ticks=self._ticks,
            alive=self.alive,
            paused=self.stepping.paused,
            breakpoints=self.stepping.listed(),
            step_names=progress.names if progress else (),
        )

    def watch_tree(self, listener: Callable[[int, list[NodeEvent]], None]) -> None:
        """Call ``listener(task element id, events)`` on the loop's thread after each tick that changed
        a node's status (and for each control event): the recording as it is made, for a live view.
        It must return at once (hand the events to another thread)."""
        self.tree.recorder.listeners.append(listener)

    def tree_ascii(self) -> str:
        return self.tree.ascii()

    def tree_dot(self) -> str:
        return self.tree.dot()

    def tree_nodes(self) -> dict[str, Any]:
        return self.tree.nodes()

    # --- the loop ---------------------------------------------------------------------------

    def _loop(self) -> None:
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
                with self._cycle_lock:
                    if self._running:
                        self._end(TaskStatus.FAILED, f"internal error in the controller: {exc!r}", interrupt=True)
                self._stop_event.wait(0.5)
            next_tick += self.period
            delay = next_tick - time.monotonic()
            if delay <= 0:
                next_tick = time.monotonic()  # running late: don't try to catch up
            elif self._wake.wait(delay):
                next_tick = time.monotonic()
            self._wake.clear()

    def cycle(self) -> None:
        """One control cycle: poll, start the next task if idle, tick, flush observations."""
        with self._cycle_lock:
            for control in self.queue.poll():
                self._immediate(control)
            self._start_next()
            if self._running and self.stepping.paused is None:
                self._tick()
            elif self._running:
                self._while_paused()
            if self._run is not None:  # set-up's reading serves this cycle's tick only
                self._run.fresh_reading = False
            self._flush_recording(due=True)
            self.world.flush_due()

    @property
    def _running(self) -> bool:
        """A task runs in the tree (it has not ended yet)."""
        return self._run is not None and self._run.ending is None

    def _start_next(self) -> None:
        while True:
            if self._run is not None:
                if self._run.ending is None or not self._run.ending.done():
                    return
                self._run = None  # the last task's ending is recorded
            task = self.queue.take()
            if task is None:
                return
            self._run = _Run(task)
            try:
                self._set_up(task)
            except InstructoError as exc:
                self._end(TaskStatus.FAILED, str(exc))

    def _set_up(self, task: TaskRecord) -> None:
        """Read the task's context by path traversal (agent, skill parameters, objects and their
        latest observations) and set up its steps for the tree."""
        if self.control(task.skill) is Control.UNDO:
            undone = self.history.undo()
            try:  # the record says so: (undo)-[:UNDID]->(task), and the task's undone_by
                self.store.mark_undone(undone.element_id, task.element_id)
            except ValidationError as exc:  # undone already (by a controller that died before forgetting it)
                self._note(f"task #{undone.seq} not marked undone: {exc}")
            self._end(
                TaskStatus.SUCCEEDED,
                f"restored the scene to before task #{undone.seq} {undone.signature}",
                extra={"undid": undone.seq},
            )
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
        self.history.before(task)
        params = {**context.skill.params, **task.params}
        roles = {c.role: c.reference for c in context.objects}  # an object's name, or a place's ("tray.slot1")
        objects = {c.role: c.record for c in context.objects}
        assert self._run is not None
        # one reading of the robot: the scene as the task starts, and what its first tick reads
        self._run.bystanders = Bystanders.watch(self.tree.read(), (c.record.name for c in context.objects))
        self._run.fresh_reading = True
        self.tree.begin(Execution(task.element_id, task.signature, steps, roles, params, objects=objects))

    def _steps(self, task: TaskRecord, skill: SkillRecord) -> list[Step]:
        if skill.kind is SkillKind.BASE:
            return [Step(skill.name, skill.name, dict(task.params))]
        if skill.kind in (SkillKind.COMPOSITE, SkillKind.CUSTOM):
            return flatten(skill.children, {**skill.params, **task.params})
        raise ValidationError(f"{task.signature} is a {skill.kind.value} instruction; the controller runs none")

    def _tick(self) -> None:
        run = self._run
        assert run is not None
        if self.stepping.resuming:
            if not self.tree.go_on():
                return  # the cancelled goal has not ended yet: send it again next cycle
            self.stepping.resuming = False
        before = self.tree.progress()
        start = time.perf_counter()
        if run.first_tick_start is None:
            run.first_tick_start = time.time() - run.task.timestamp
        status = self.tree.tick(self._ticks + 1, read=not run.fresh_reading)  # the first: on set-up's reading
        run.fresh_reading = False
        self._ticks += 1
        if run.first_tick_latency is None:
            run.first_tick_latency = time.time() - run.task.timestamp
        progress = self.tree.progress()
        self.tick_log.append(
            TickRecord(
                self._ticks,
                time.time(),
                run.task.seq,
                progress.step if progress else 0,
                self.tree.selected(),
                status.value,
                (time.perf_counter() - start) * 1000,
                self.tree.recording_ms,
                self.tree.recorder.pending,
            )
        )
        outcome = self.tree.outcome()
        if outcome is not None and outcome.succeeded:
            self._end(TaskStatus.SUCCEEDED, "")
        elif outcome is not None:
            self._end(TaskStatus.FAILED, outcome.reason, interrupt=True)
        elif progress is not None and progress.step > (before.step if before else 0):
            # the Custom Skill node set up a step, which runs from the next tick: pause before it?
            name = progress.names[progress.step - 1]
            why = self.stepping.pause_before(run.task.skill, progress.step)
            if why is not None:
                self._hold(f"paused before step {progress.step}/{progress.steps} '{name}' ({why})", [])

    # --- endings ----------------------------------------------------------------------------

    def _end(
        self, status: TaskStatus, reason: str, *, interrupt: bool = False, extra: dict[str, Any] | None = None
    ) -> None:
        """End the running task: out of the tree (``interrupt``: cancel its goal and hold the robot
        still), onto the undo history; its frame and its record follow on the recorder's thread."""
        run = self._run
        assert run is not None and run.ending is None
        self.tree.note("ended", f"{status.value}: {reason}" if reason else status.value)
        steps = self.tree.end()
        if interrupt:
            self.robot.stop()
        waiting = self.stepping.settle()  # resume() and step() calls waiting for this task, a pause pending
        self._flush_recording()
        self.history.after(run.task)
        result: dict[str, Any] = dict(extra or {})
        warnings = self._bystanders(run)
        if steps is not None:
            result["steps"] = [r.to_dict() for r in steps]
            reported = [r.value for r in steps if r.reported and r.value is not None]
            if reported:
                result["value"] = dict(reported[-1])  # TaskResult.value: what locate() saw
        if run.first_tick_latency is not None and run.first_tick_start is not None:
            result["first_tick_latency_s"] = round(run.first_tick_latency, 4)
            result["first_tick_start_s"] = round(run.first_tick_start, 4)
        try:
            self.world.flush()
        except InstructoError as exc:  # they stay pending; the task's ending must not wait for them
            self._note(f"observations not written at the end of task {run.task.seq}: {exc}")
        task = run.task
        run.ending = self.frames.submit(
            task.seq, lambda frame: self._record(task, status, reason, result, frame, warnings)
        )
        run.ending.add_done_callback(lambda _: self._wake.set())
        if waiting:
            outcome = f"task #{task.seq} {status.value}" + (f": {reason}" if reason else "")
            self.frames.after(lambda: self._answer(waiting, outcome, {"task": task.seq, "status": status.value}))

    def _bystanders(self, run: _Run) -> tuple[str, ...]:
        """The objects the task moved without acting on them, in sentences (none if it never started)."""
        if run.bystanders is None:
            return ()
        try:
            moved = run.bystanders.moved(self.robot.observe())
        except InstructoError as exc:
            self._note(f"could not compare the scene after task {run.task.seq}: {exc}")
            return ()
        for sentence in moved:
            log.warning("task #%d %s: %s", run.task.seq, run.task.signature, sentence)
        return moved

    def _record(
        self,
        task: TaskRecord,
        status: TaskStatus,
        reason: str,
        result: dict[str, Any],
        frame: str | None,
        warnings: tuple[str, ...] = (),
    ) -> None:
        if frame:
            result["frame"] = frame
        if frame and self.frames_dir is not None:  # the oldest frames beyond the bound go; their records say so
            # before this task's end is recorded: whoever waits for it then finds the earlier tasks marked
            self.store.frames.mark_pruned([p.name for p in prune(self.frames_dir, self.frame_bound)])
        try:
            record = self.store.update_task(
                task.element_id, status, reason, finished=time.time(), result=result, warnings=warnings
            )
        except ValidationError as exc:  # stopped from elsewhere meanwhile
            self._note(f"could not record the end of task {task.seq}: {exc}")
            return
        if self.on_finish is not None:
            self.on_finish(record)

    # --- the immediate controls ---------------------------------------------------------------

    def _immediate(self, control_task: TaskRecord) -> None:
        """A control that acts at once, past the queue: stop, pause, resume, step, breakpoints."""
        control = self.control(control_task.skill)
        if control is Control.STOP:
            self._stop(control_task)
            return
        self.store.update_task(control_task.element_id, TaskStatus.RUNNING, started=time.time())
        run = self._run if self._running else None
        if control is Control.BREAK:
            params = control_task.params
            skill, step, name = str(params["skill"]), int(params["step"]), str(params.get("step_name", ""))
            listed = self.stepping.add_break(skill, step, name)
            self._answer([control_task], f"breakpoints: {listed}", {"breakpoints": list(self.stepping.listed())})
        elif control is Control.CLEAR_BREAKS:
            cleared = self.stepping.clear_breaks()
            plural = "s" if cleared != 1 else ""
            self._answer([control_task], f"cleared {cleared} breakpoint{plural}", {"cleared": cleared})
        elif run is None:
            self._answer([control_task], "nothing was running", {})
        elif control is Control.PAUSE:
            if self.stepping.paused is not None:
                self._answer([control_task], f"task #{run.task.seq} was paused already", {"task": run.task.seq})
                return
            progress = self.tree.progress()
            where = ""
            if progress is not None and progress.step:
                where = f" during step {progress.step}/{progress.steps} '{progress.names[progress.step - 1]}'"
            robot_time = self.robot.observe().time
            why = f"paused by pause() (task #{control_task.seq}){where}"
            self._hold(why, self.tree.hold(), control_task, robot_time)
        elif control is Control.RESUME:
            if self.stepping.paused is None:
                self._answer([control_task], f"task #{run.task.seq} was not paused", {"task": run.task.seq})
                return
            self.stepping.waiting.append(control_task)
            self._go_on(f"resumed by resume() (task #{control_task.seq})")
        elif control is Control.STEP:
            self.stepping.step_once = True
            self.stepping.waiting.append(control_task)
            if self.stepping.paused is not None:
                self._go_on(f"one step, by step() (task #{control_task.seq})")
        else:
            self._answer([control_task], f"the controller does nothing for {control_task.signature}", {})

    def _hold(
        self,
        why: str,
        handles: list[GoalHandle[object, object]],
        pause: TaskRecord | None = None,
        robot_time: float | None = None,
    ) -> None:
        """Pause the running task: no more ticks; the graph says ``paused`` with ``why``. Those who
        wait for it to settle (resume, step) are answered now; ``pause`` once ``handles`` (the goals
        cancelled) have ended, that is once the robot holds still."""
        run = self._run
        assert run is not None
        self.stepping.hold(why, handles, pause, robot_time)
        self.tree.note("paused", why)
        self._flush_recording()
        self.store.update_task(run.task.element_id, TaskStatus.PAUSED, why)
        waiting = self.stepping.settle(keep_pause=True)
        if waiting:
            self._answer(waiting, f"task #{run.task.seq} {why}", {"task": run.task.seq, "status": "paused"})
        self._while_paused()

    def _while_paused(self) -> None:
        """Answer a pause() once the goals it cancelled have ended: the robot holds still."""
        held = self.stepping.held()
        if held is None or self._run is None:
            return
        pause, took = held
        result = {"task": self._run.task.seq, **{k: round(v, 4) for k, v in took.items()}}
        robot = took.get("held_in_robot_s")
        after = f"{took['held_in_s'] * 1000:.0f} ms"
        if robot is not None:
            after += f" ({robot * 1000:.0f} ms of robot time)"
        self._answer([pause], f"{self.stepping.paused}; the robot held still after {after}", result)

    def _go_on(self, why: str) -> None:
        run = self._run
        assert run is not None
        self.stepping.go_on()
        self.store.update_task(run.task.element_id, TaskStatus.RUNNING, "")
        self.tree.note("resumed", why)

    def _answer(self, controls: list[TaskRecord], reason: str, result: dict[str, Any]) -> None:
        """Record control tasks done (they are running), with ``reason``."""
        for control in controls:
            try:
                self.store.update_task(
                    control.element_id, TaskStatus.SUCCEEDED, reason, finished=time.time(), result=result
                )
            except ValidationError as exc:  # stopped from elsewhere meanwhile
                self._note(f"could not record the end of control task {control.seq}: {exc}")

    def _flush_recording(self, *, due: bool = False) -> None:
        """Write the tree's pending status changes on their task (``due``: only if it is time), on the
        frame recorder's thread: the cycles never wait for the graph, and a task's last batch lands
        before its end record. A batch the graph refused is tried again with the next."""
        now = time.monotonic()
        if due and now < self._recording_due:
            return
        self._recording_due = now + self.recording_flush_s
        task_id, events = self.tree.recorder.take()
        batches = [self._unwritten.popleft() for _ in range(len(self._unwritten))]
        if task_id is not None and events:
            batches.append((task_id, events))
        if batches:
            self.frames.after(lambda: self._write_recording(batches))

    def _write_recording(self, batches: list[tuple[int, list[NodeEvent]]]) -> None:
        """On the frame recorder's thread: each batch onto its task (a replay orders them by index)."""
        for task_id, events in batches:
            start = time.perf_counter()
            try:
                self.store.recordings.append(task_id, events)
            except InstructoError as exc:
                self._unwritten.append((task_id, events))
                self._note(f"the tree's recording of task {task_id} not written yet: {exc}")
                continue
            self.recording_writes_ms.append((time.perf_counter() - start) * 1000)

    def _stop(self, stop_task: TaskRecord) -> None:
        """Stop the running task, cancel the queue, hold the robot still; the stop's own record
        lands after the stopped task's."""
        stopped = []
        if self._running:
            assert self._run is not None
            stopped.append(self._run.task.seq)
            self._end(TaskStatus.STOPPED, f"stopped by stop() (task #{stop_task.seq})", interrupt=True)
        else:
            self.robot.stop()
        cancelled = self.queue.cancel(f"cancelled by stop() (task #{stop_task.seq}) before it ran")
        reason = (f"stopped task #{stopped[0]}" if stopped else "nothing was running") + (
            f"; cancelled queued tasks {', '.join(f'#{s}' for s in cancelled)}" if cancelled else ""
        )
        result = {"stopped": stopped, "cancelled": cancelled}

        def record() -> None:
            self.store.update_task(stop_task.element_id, TaskStatus.RUNNING, started=time.time())
            self.store.update_task(
                stop_task.element_id, TaskStatus.SUCCEEDED, reason, finished=time.time(), result=result
            )

        self.frames.after(record)

    def _note(self, message: str) -> None:
        log.warning(message)
        self.errors.append(message)
