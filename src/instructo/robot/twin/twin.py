"""``DrakeTwin``: the digital twin behind the robot action interface.

Threading and time. One simulation thread owns the Drake simulator (it
builds the diagram too, so the renderer's EGL context lives there); every
other thread talks to it through a request queue, so Drake is only ever
touched from that thread. ``send_goal`` queues the goal and returns its
handle at once; ``observe``, ``stop``, ``snapshot``, ``restore`` and
``camera_frame`` queue a request and wait for its answer (they run directly
when called on the simulation thread, e.g. from a goal's done callback).

Robot time advances in control periods (10 ms) while any goal is active,
then for ``settle_time`` after every goal and on while the arm or a free
brick still moves (up to ``max_settle_time``); otherwise the thread sleeps on
a condition variable and time stands still (no busy CPU). With
``realtime_rate`` set, the thread paces robot time to the wall clock; with
None it runs as fast as it can. Observations go to subscribers every
1 / ``observation_rate`` s of robot time while time advances (on a fixed grid
of robot time), at the end of every goal that ran (not after a rejection)
and after a restore, from the delivery thread of an ``ObservationFanOut``
(``robot/fanout.py``, shared with ``Ros2Robot``) so that a slow subscriber
never stalls the simulation. Goal done-callbacks run on the
simulation thread: keep them short.

Concurrency rule: each server runs one goal at a time; a goal sent while
another is active on the same server is REJECTED with a reason naming the
active goal (cancel it first). The cartesian and gripper servers run side by
side (switch suction on, then descend with ``stop_on_grasp``).
"""

from __future__ import annotations

import atexit
import gc
import io
import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future
from dataclasses import fields, replace
from pathlib import Path
from typing import Any, Generic, TypeVar

import numpy as np

from instructo.errors import RobotError
from instructo.geometry import Pose
from instructo.perception import RgbdFrame
from instructo.robot.actions import ThreadedGoalHandle
from instructo.robot.fanout import ObservationFanOut
from instructo.robot.interface import (
    AgentSpec,
    CameraFrame,
    CartesianFeedback,
    CartesianGoal,
    GoalStatus,
    GripperFeedback,
    GripperGoal,
    ObjectSpec,
    Observation,
    PerceivedObject,
    PerceptionGoal,
)
from instructo.robot.twin.arm import PandaArm
from instructo.robot.twin.builder import Station, build_station
from instructo.robot.twin.config import RUN_TIME_FIELDS, TwinConfig
from instructo.robot.twin.engine import Engine, TwinSnapshot
from instructo.robot.twin.faults import InjectedFault
from instructo.robot.twin.goals import CartesianRun, GripperRun, run_perception
from instructo.robot.twin.panda_model import ARM_JOINTS, prepare_panda_model, tool_parts
from instructo.robot.twin.scene import Scene, load_scene

__all__ = ["DrakeTwin"]

log = logging.getLogger(__name__)
_SCENE_KEY = "scene"  # in an encoded snapshot: the agent's, the scene's and the bricks' names

GoalT = TypeVar("GoalT")
FeedbackT = TypeVar("FeedbackT")
ValueT = TypeVar("ValueT")
ResultT = TypeVar("ResultT")
Run = CartesianRun | GripperRun
# A queued request: a function to run on the simulation thread and who waits for it
# (a future for calls, the goal's handle for submitted goals).
_Request = tuple[Callable[[], Any], "Future[Any] | ThreadedGoalHandle[Any, Any]"]


class _Server(Generic[GoalT, FeedbackT, ValueT]):
    """One action server's client side: ``send_goal`` returns a handle at once."""

    def __init__(self, twin: DrakeTwin, name: str) -> None:
        self._twin = twin
        self.name = name

    def send_goal(self, goal: GoalT) -> ThreadedGoalHandle[FeedbackT, ValueT]:
        handle: ThreadedGoalHandle[FeedbackT, ValueT] = ThreadedGoalHandle(goal, self.name)
        self._twin._submit(handle)
        return handle

    def __repr__(self) -> str:
        return f"<{self.name} server of {self._twin!r}>"


class DrakeTwin:
    """A simulated Franka Panda with a vacuum gripper, bricks and a fixed camera; implements ``Robot``."""

    def __init__(self, config: TwinConfig | None = None) -> None:
        started = time.perf_counter()
        self.config = config if config is not None else TwinConfig()
        self.scene: Scene = load_scene(self.config.scene_path)
        model = prepare_panda_model(self.config.cache_path)
        self.model_converted = model.converted  # True: this start converted the Panda's meshes
        self._agent = AgentSpec(
            name="panda",
            joint_names=ARM_JOINTS,
            tool_frame="suction_tip",
            tool=tool_parts(self.scene.tool),
            arm=PandaArm(model.urdf, self.scene.tool),
        )
        self._cartesian: _Server[CartesianGoal, CartesianFeedback, Pose] = _Server(self, "cartesian")
        self._gripper: _Server[GripperGoal, GripperFeedback, str] = _Server(self, "gripper")
        self._perception: _Server[PerceptionGoal, None, PerceivedObject] = _Server(self, "perception")
        self._cv = threading.Condition()
        self._requests: deque[_Request] = deque()
        self._runs: dict[str, Run] = {}
        self._closed = False
        self._settle_until = 0.0
        self._settle_limit = 0.0
        self._next_observation = 0.0
        self._pace_anchor: tuple[float, float] | None = None  # (wall, robot time) while paced
        self._fanout = ObservationFanOut("instructo-twin-observations")
        self._meshcat_url: str | None = None
        self._final_time = 0.0
        self._idle = threading.Event()  # set while robot time stands still
        ready: Future[None] = Future()
        self._thread = threading.Thread(
            target=self._main, args=(model.urdf, ready), name="instructo-twin-sim", daemon=True
        )
        self._thread.start()
        try:
            ready.result()
        except BaseException:
            self._thread.join()
            raise
        self._fanout.start()
        atexit.register(self.close)  # a twin left open is closed cleanly at interpreter exit
        self.startup_seconds = time.perf_counter() - started  # wall time the constructor took

    def __repr__(self) -> str:
        return f"<DrakeTwin scene={self.scene.name!r}{' closed' if self._closed else ''}>"

    def __enter__(self) -> DrakeTwin:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- Robot ---------------------------------------------------------------------------

    @property
    def agent(self) -> AgentSpec:
        return self._agent

    @property
    def cartesian(self) -> _Server[CartesianGoal, CartesianFeedback, Pose]:
        return self._cartesian

    @property
    def gripper(self) -> _Server[GripperGoal, GripperFeedback, str]:
        return self._gripper

    @property
    def perception(self) -> _Server[PerceptionGoal, None, PerceivedObject]:
        return self._perception

    def objects(self) -> tuple[ObjectSpec, ...]:
        return self.scene.object_specs()

    def observe(self) -> Observation:
        return self._call(lambda: self._engine.observation())

    def subscribe(self, callback: Callable[[Observation], None]) -> Callable[[], None]:
        return self._fanout.subscribe(callback)

    def stop(self) -> None:
        """Cancel every goal (PREEMPTED "stopped") and hold the arm where it is; suction stays as it is."""
        self._call(lambda: self._preempt_all("stopped"))

    def snapshot(self) -> TwinSnapshot:
        return self._call(lambda: self._engine.snapshot())

    def encode_snapshot(self, snapshot: TwinSnapshot) -> bytes:
        """``snapshot``'s portable part as bytes (NumPy's npz, no pickles), with the scene's names."""
        if not isinstance(snapshot, TwinSnapshot):
            raise RobotError(f"encode_snapshot takes a DrakeTwin.snapshot(), not {type(snapshot).__name__}")
        buffer = io.BytesIO()
        arrays: dict[str, Any] = {**snapshot.portable, _SCENE_KEY: np.array(self._fingerprint())}
        np.savez(buffer, allow_pickle=False, **arrays)
        return buffer.getvalue()

    def decode_snapshot(self, data: bytes) -> TwinSnapshot:
        """A snapshot from ``encode_snapshot``'s bytes (of this scene, from any process), for ``restore``."""
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as loaded:
                arrays = {name: loaded[name] for name in loaded.files}
        except (OSError, ValueError, EOFError) as exc:
            raise RobotError(f"not a snapshot of the twin: {exc}") from exc
        scene = [str(v) for v in arrays.pop(_SCENE_KEY, np.array([]))]
        if scene != self._fingerprint():
            raise RobotError(f"this snapshot is of {scene or 'an unknown scene'}, not {self._fingerprint()}")
        return TwinSnapshot(float(arrays["time"][0]), (), 0, arrays)

    def _fingerprint(self) -> list[str]:
        return [self.agent.name, self.scene.name, *self.scene.brick_names]

    def restore(self, snapshot: TwinSnapshot) -> None:
        """Return to ``snapshot`` exactly; running goals end PREEMPTED first. A snapshot taken during
        a move restores every pose, with the arm holding still (the move's goal is gone)."""
        if not isinstance(snapshot, TwinSnapshot):
            raise RobotError(f"restore takes a snapshot from DrakeTwin.snapshot(), not {type(snapshot).__name__}")

        def restore() -> None:
            self._preempt_all("restored a snapshot")
            try:
                self._engine.restore(snapshot)
            except (ValueError, KeyError) as exc:
                raise RobotError(str(exc)) from exc
            self._settle_until = self._settle_limit = self._engine.time
            self._publish_observation()
            self._schedule_observation()

        self._call(restore)

    def resume(
        self,
        objects: Mapping[str, Pose],
        joint_positions: Sequence[float] | None = None,
        held_object: str | None = None,
    ) -> None:
        """Put the world back where a record says it was (beyond ``Robot``: what a restarted twin
        does with the graph's latest observations): each named brick at its pose, the arm at
        ``joint_positions``, and ``held_object`` held by the vacuum. Running goals end PREEMPTED.
        Fixtures named in ``objects`` stay where the scene welds them."""
        names = self.scene.brick_names
        fixtures = {f.name for f in self.scene.fixtures}
        objects = {name: pose for name, pose in objects.items() if name not in fixtures}
        unknown = sorted(set(objects) - set(names))
        if held_object is not None and held_object not in names:
            unknown.append(held_object)
        if unknown:
            raise RobotError(f"the scene has no brick {', '.join(map(repr, unknown))}; it has {', '.join(names)}")
        q = None
        if joint_positions is not None:
            q = np.asarray([float(v) for v in joint_positions])
            if q.shape != (len(self.agent.joint_names),) or not np.all(np.isfinite(q)):
                raise RobotError(f"joint_positions must be {len(self.agent.joint_names)} finite numbers, got {q}")
        poses = {names.index(name): pose for name, pose in objects.items()}
        held = names.index(held_object) if held_object is not None else None

        def place() -> None:
            self._preempt_all("the world was put back as recorded")
            self._engine.place(poses, q, held)
            self._settle_until = self._settle_limit = self._engine.time
            self._publish_observation()
            self._schedule_observation()

        self._call(place)

    def begin_scene(self, config: TwinConfig) -> None:
        """Start anew as ``DrakeTwin(config)`` would, without building anything (beyond ``Robot``: what
        an evaluation worker does between scenes): the clock back at 0, the arm at home, nothing held,
        every movable object where ``config``'s scene puts it, the run-time knobs (``RUN_TIME_FIELDS``:
        faults, friction, mass, the camera's calibration error) taken from ``config``, and the bricks
        left to settle as at a start. Running goals end PREEMPTED. The scene must be this twin's cell
        with only the movable objects' positions and yaws changed, and every other field of ``config``
        as this twin was built with; otherwise RobotError says what differs (build a new twin then)."""
        if not isinstance(config, TwinConfig):
            raise RobotError(f"begin_scene takes a TwinConfig, not {type(config).__name__}")
        fixed = [f.name for f in fields(TwinConfig) if f.name not in RUN_TIME_FIELDS]
        changed = [name for name in fixed if getattr(config, name) != getattr(self.config, name)]
        if changed:
            raise RobotError(f"begin_scene can change {', '.join(sorted(RUN_TIME_FIELDS))}; not {', '.join(changed)}")
        scene = load_scene(config.scene_path)
        if _layout_free(scene) != _layout_free(self.scene):
            raise RobotError(
                f"scene {scene.name!r} is not {self.scene.name!r} with its movable objects moved; build a twin for it"
            )
        poses = {index: brick.initial_pose for index, brick in enumerate(scene.bricks)}

        def begin() -> None:
            self._preempt_all("a new scene began")
            self._engine.begin_scene(poses, config)
            self._settle_until = self._settle_limit = 0.0
            self._settle(config.settle_time)  # the bricks come to rest before anyone looks, as at a start
            while self._must_step():
                self._engine.advance()
            self._next_observation = 0.0  # as at a start: the first control period publishes one

        self._call(begin)
        self.scene, self.config = scene, config

    def camera_frame(self) -> CameraFrame:
        return self._call(lambda: CameraFrame(self._engine.time, self._engine.render()))

    def rgbd_frame(self) -> RgbdFrame:
        """The workspace camera's color and depth images now, with its intrinsics and pose: what the
        camera perception estimates from (beyond ``Robot``; rendered only when something has moved).
        With a camera model (``TwinConfig.camera_noise``) each call is the camera's next frame."""
        return self._call(lambda: self._engine.rgbd())

    @property
    def locate_frames(self) -> int:
        """How many frames a camera locate averages (``TwinConfig.locate_frames``; 1 on exact frames)."""
        return self._call(lambda: self._engine.locate_frames)

    def close(self) -> None:
        """Stop the simulation thread (running goals end PREEMPTED "the twin closed"); idempotent."""
        if threading.current_thread() is self._thread:
            raise RobotError("close() cannot be called from the twin's own thread (a goal callback)")
        with self._cv:
            if self._closed:
                return
        self._call(lambda: self._preempt_all("the twin closed"))
        with self._cv:
            self._closed = True
            self._cv.notify_all()
        self._thread.join()
        self._fanout.close()
        atexit.unregister(self.close)

    # --- beyond Robot --------------------------------------------------------------------

    def wait_until_idle(self, timeout: float | None = None) -> bool:
        """Block until no goal runs and the scene has settled (robot time stands still); False on
        timeout (wall-clock seconds)."""
        self._call(self._update_idle)
        return self._idle.wait(timeout)

    def time(self) -> float:
        """The robot clock now, s (simulated time; it stands still while the twin is idle)."""
        engine = getattr(self, "_engine", None)
        return self._final_time if engine is None else engine.time

    def injected_faults(self) -> tuple[InjectedFault, ...]:
        """Every fault ``TwinConfig.faults`` made the twin inject so far, in order (empty without faults)."""
        return self._call(lambda: () if self._engine.faults is None else tuple(self._engine.faults.events))

    def camera_renders(self) -> dict[str, int]:
        """How many color and depth images the camera has rendered so far; a frame of a scene in which
        nothing moved since the last is given again, not rendered (``Engine.camera_image``)."""
        return self._call(lambda: {str(kind): n for kind, n in self._engine.renders.items()})

    def depth_frame(self) -> CameraFrame:
        """A fresh depth image from the workspace camera (H x W float32, m; inf out of range)."""
        return self._call(lambda: CameraFrame(self._engine.time, self._engine.render_depth()))

    @property
    def meshcat_url(self) -> str | None:
        """The live 3-D view (``TwinConfig(meshcat=True)``), on localhost only; None when off or closed."""
        return self._meshcat_url

    # --- requests ------------------------------------------------------------------------

    def _call(self, fn: Callable[[], ResultT]) -> ResultT:
        if threading.current_thread() is self._thread:
            return fn()
        future: Future[ResultT] = Future()
        with self._cv:
            if self._closed:
                raise RobotError("the twin is closed")
            self._requests.append((fn, future))
            self._cv.notify_all()
        return future.result()

    def _submit(self, handle: ThreadedGoalHandle[Any, Any]) -> None:
        with self._cv:
            if not self._closed:
                self._requests.append((lambda: self._accept(handle), handle))
                self._cv.notify_all()
                return
        handle.reject("the twin is closed")

    # --- the simulation thread -----------------------------------------------------------

    def _main(self, panda_urdf: Path, ready: Future[None]) -> None:
        try:
            self._station: Station = build_station(self.scene, self.config, panda_urdf)
            self._engine = Engine(self._station, self.config)
            meshcat = self._station.meshcat
            self._meshcat_url = None if meshcat is None else meshcat.web_url()
            self._settle(self.config.settle_time)  # the bricks come to rest before anyone looks
            while self._must_step():
                self._engine.advance()
        except RuntimeError as exc:  # Drake reports model and diagram errors as RuntimeError
            ready.set_exception(RobotError(f"could not build the twin: {exc}"))
            return
        except BaseException as exc:
            ready.set_exception(exc)
            return
        ready.set_result(None)
        self._loop()

    def _loop(self) -> None:
        requests: list[_Request] = []
        while True:
            with self._cv:
                while not self._closed and not self._requests:
                    delay = self._step_delay()
                    if delay == 0.0:
                        break
                    if delay is None:
                        self._idle.set()
                    self._cv.wait(delay)  # None: until a request arrives
                requests = list(self._requests)
                self._requests.clear()
                if self._closed:
                    break
            for fn, waiter in requests:
                self._run_request(fn, waiter)
            if not requests and self._step_delay() == 0.0:
                self._tick()
        for _, waiter in requests:  # queued while closing: nobody will run them
            if isinstance(waiter, ThreadedGoalHandle):
                waiter.reject("the twin is closed")
            else:
                waiter.set_exception(RobotError("the twin is closed"))
        self._release_drake()

    def _release_drake(self) -> None:
        """Free Drake's objects on this thread: the renderer's EGL context can only be released here."""
        self._final_time = self._engine.time
        self._meshcat_url = None
        if self._station.meshcat is not None:
            self._station.meshcat.Delete()
        del self._engine
        del self._station
        gc.collect()
        self._idle.set()

    def _run_request(self, fn: Callable[[], Any], waiter: Future[Any] | ThreadedGoalHandle[Any, Any]) -> None:
        try:
            result = fn()
        except Exception as exc:
            if isinstance(waiter, ThreadedGoalHandle):
                log.exception("the twin failed on goal %s", waiter.goal_id)
                waiter.abort(f"the twin failed: {exc}")
            else:
                waiter.set_exception(exc)
            return
        if not isinstance(waiter, ThreadedGoalHandle):
            waiter.set_result(result)

    def _update_idle(self) -> None:
        if self._must_step():
            self._idle.clear()
        else:
            self._idle.set()

    def _must_step(self) -> bool:
        now = self._engine.time
        if self._runs or now < self._settle_until - 1e-9:
            return True
        return now < self._settle_limit - 1e-9 and self._engine.moving()

    def _step_delay(self) -> float | None:
        """0: step now; a number: wait that long first (pacing); None: nothing to do, sleep."""
        if not self._must_step():
            self._pace_anchor = None
            return None
        rate = self.config.realtime_rate
        if rate is None:
            return 0.0
        wall, now = time.monotonic(), self._engine.time
        if self._pace_anchor is None or wall - self._pace_anchor[0] - (now - self._pace_anchor[1]) / rate > 0.1:
            self._pace_anchor = (wall, now)  # (re)start pacing; never burst to catch up
        due = self._pace_anchor[0] + (now - self._pace_anchor[1]) / rate
        return due - wall if due - wall > 1e-4 else 0.0

    def _tick(self) -> None:
        engine = self._engine
        self._idle.clear()
        try:
            engine.advance()
        except RuntimeError as exc:  # a Drake solver failure: end the goals, keep the thread
            log.exception("the simulation failed")
            self._preempt_all(f"the simulation failed: {exc}", abort=True)
            self._settle_until = self._settle_limit = engine.time
            return
        for server, run in list(self._runs.items()):
            if self._runs.get(server) is not run:  # ended meanwhile (a done callback stopped or restored)
                continue
            run.tick(engine)
            if run.handle.done():
                self._runs.pop(server, None)
                self._goal_ended()
        if engine.time >= self._next_observation - 1e-9:  # the fixed-rate stream, on a grid of robot time
            self._publish_observation()
            self._schedule_observation()

    def _accept(self, handle: ThreadedGoalHandle[Any, Any]) -> None:
        if handle.cancel_requested:
            handle.preempt("cancelled before it started")
            return
        active = self._runs.get(handle.server)
        if active is not None:
            handle.reject(
                f"the {handle.server} server is busy with goal {active.handle.goal_id}; "
                "cancel it or wait for its result"
            )
            return
        if handle.server == "perception":  # answered at once, and nothing moved: nothing to settle
            run_perception(self._engine, handle)
            return
        else:
            run: Run = CartesianRun(handle) if handle.server == "cartesian" else GripperRun(handle)
            run.start(self._engine)
            if not handle.done():
                self._runs[handle.server] = run
                return
        if handle.status is not GoalStatus.REJECTED:
            self._goal_ended()

    def _preempt_all(self, reason: str, abort: bool = False) -> None:
        runs = list(self._runs.values())
        self._runs.clear()
        for run in runs:
            if abort:
                self._engine.hold_here()
                run.handle.abort(reason)
            else:
                run.preempt(self._engine, reason)
        if runs:
            self._goal_ended()

    def _goal_ended(self) -> None:
        self._settle(self.config.settle_time)
        self._publish_observation()

    def _settle(self, duration: float) -> None:
        now = self._engine.time
        self._settle_until = max(self._settle_until, now + duration)
        self._settle_limit = max(self._settle_limit, now + self.config.max_settle_time)

    def _schedule_observation(self) -> None:
        period = 1.0 / self.config.observation_rate
        self._next_observation = (math.floor(self._engine.time / period + 1e-6) + 1) * period

    def _publish_observation(self) -> None:
        self._fanout.publish(self._engine.observation())


def _layout_free(scene: Scene) -> Scene:
    """``scene`` with its name and its movable objects' positions and yaws left out: the cell itself."""
    return replace(
        scene,
        name="",
        objects=tuple(o if o.fixed else replace(o, position_xy=(0.0, 0.0), yaw=0.0) for o in scene.objects),
    )
