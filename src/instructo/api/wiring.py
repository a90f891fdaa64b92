"""The local parts wired once: the graph, the robot (or twin), the built-in library, the controller.

    wire(data_dir, graph, robot, ...)
      1. open the graph store (the embedded server, or an external graph)
      2. make the robot: "twin" (started here), "ros2:NS", a Robot object (the caller's), or None
      3. register the robot and its objects in the graph, and begin its world (api/world.py)
      4. write the built-in skills the graph's library lacks (from the command table)
      5. start the task controller on the robot
    -> LocalParts(store, robot, controller, frames_dir, ...), frozen: what the backend and a service use

Whatever fails half-way closes what was opened before it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from instructo.api.world import object_record, start_world
from instructo.errors import ValidationError
from instructo.kg import GraphStore, open_store
from instructo.kg.connect import default_data_dir
from instructo.kg.records import AgentRecord, SkillRecord
from instructo.robot.interface import Robot
from instructo.skills.library import ensure_library
from instructo.storage.frames import FrameBound

if TYPE_CHECKING:
    from instructo.controller.loop import TaskController


@dataclass(frozen=True)
class LocalParts:
    """What a local session is made of. ``owns_robot``: the robot was started here (closed here);
    ``resumed``: when the world a twin resumed was recorded (ISO time), None if it started fresh."""

    store: GraphStore
    robot: Robot | None
    controller: TaskController | None
    agent: str
    data_dir: Path
    frames_dir: Path
    library: tuple[SkillRecord, ...]
    owns_robot: bool
    resumed: str | None


def wire(
    data_dir: str | Path | None,
    graph: str | None,
    robot: str | Robot | None,
    *,
    built_in_skills: Sequence[SkillRecord],
    scene: str | Path | None = None,
    realtime: float | None = None,
    meshcat: bool = False,
    agent: str | None = None,
    frame_bound: FrameBound | None = None,
    world: str = "auto",
) -> LocalParts:
    """The parts, started (see the module's recipe); ``world``: where a twin begins (api/world.py)."""
    folder = Path(data_dir) if data_dir is not None else default_data_dir()
    store = open_store(graph, data_dir=folder)  # 1
    made: Robot | None = None
    controller: TaskController | None = None
    try:
        made = make_robot(robot, folder, scene, realtime, meshcat)  # 2
        resumed = None
        if made is not None:  # 3
            spec, observation = made.agent, made.observe()
            store.register_scene(
                AgentRecord(spec.name, spec.joint_names, observation.tip.translation, observation.tip.orientation),
                [object_record(o) for o in made.objects()],
            )
            name = spec.name
            if robot == "twin" or world != "auto":
                resumed = start_world(store, made, world)
        else:
            name = agent or only_agent(store)
        library = tuple(ensure_library(store, built_in_skills))  # 4
        if made is not None:  # 5
            from instructo.controller.loop import TaskController

            controller = TaskController(
                store,
                made,
                agent=name,
                frames_dir=folder / "frames",
                undo_dir=folder / "undo" / name,
                frame_bound=frame_bound,
            ).start()
    except BaseException:
        if controller is not None:
            controller.close()
        if made is not None and isinstance(robot, str):
            made.close()
        store.close()
        raise
    return LocalParts(
        store=store,
        robot=made,
        controller=controller,
        agent=name,
        data_dir=folder,
        frames_dir=folder / "frames",
        library=library,
        owns_robot=isinstance(robot, str),
        resumed=resumed,
    )


def make_robot(
    robot: str | Robot | None, data_dir: Path, scene: str | Path | None, realtime: float | None, meshcat: bool
) -> Robot | None:
    """The robot a session asked for: started here for "twin" and "ros2:NS", as given otherwise."""
    if robot is None:
        return None
    if robot == "twin":
        from instructo.robot.twin import DrakeTwin, TwinConfig

        cache = os.environ.get("INSTRUCTO_CACHE") or data_dir / "cache"
        twin: Robot = DrakeTwin(TwinConfig(scene=scene, cache_dir=cache, realtime_rate=realtime, meshcat=meshcat))
        return twin
    if isinstance(robot, str) and robot.startswith("ros2:"):
        from instructo.robot.ros2 import robot_from_spec

        return robot_from_spec(robot)
    if isinstance(robot, str):
        raise ValidationError(f"robot must be 'twin', 'ros2:NAMESPACE', a Robot object or None, not {robot!r}")
    return robot


def only_agent(store: GraphStore) -> str:
    """The one robot the graph knows (a session without a robot of its own serves that one)."""
    agents = [a.name for a in store.agents()]
    if len(agents) != 1:
        raise ValidationError(
            f"the graph at {store.location} has agents {agents or 'none'}; pass agent= one of them"
            if agents
            else f"the graph at {store.location} knows no robot yet; start one with "
            "Session(robot='twin') or `instructo serve`"
        )
    return agents[0]
