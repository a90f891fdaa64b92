"""The Session's command methods, typed: GENERATED from the command table, do not edit.

Change the spec in ``api/commands.py``, then run ``python -m instructo.api.methodgen``
(``tests/api/test_methods.py`` fails while this file is stale).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, cast

from instructo.api.results import Table, TaskResult

__all__ = ["COMMAND_NAMES", "CommandMethods"]

#: The commands these methods stand for, in the table's order.
COMMAND_NAMES = (
    "pickup_brick",
    "drop_brick",
    "move_hand",
    "move_by_object",
    "grasp",
    "release",
    "locate",
    "save_last_n_tasks",
    "do_skill_from_library",
    "forget_skill",
    "show_last_n_tasks",
    "achieve",
    "stop",
    "undo",
    "pause",
    "resume",
    "step",
    "break_before",
    "clear_breaks",
    "skills",
    "facts",
    "state",
    "recording",
)


class CommandMethods:
    """The commands of the default table as methods; ``_command`` runs one by name (``Session``'s)."""

    def _command(self, name: str, arguments: dict[str, Any], wait: bool, strict: bool) -> Any:
        raise NotImplementedError

    def pickup_brick(self, obj: str, offset: float = 3, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """Pick up a brick (by color or name): approach ``offset`` cm above its key point, descend with
        suction on until grasped, rise ``offset`` cm. Succeeds only if holding."""
        return cast(TaskResult, self._command("pickup_brick", {"obj": obj, "offset": offset}, wait, strict))

    def drop_brick(
        self, orientation: Sequence[float] = (0, 0, 0), offset: float = 3, *, wait: bool = True, strict: bool = False
    ) -> TaskResult:
        """Rotate the held brick by ``orientation`` (degrees, roll-pitch-yaw about world axes through
        the tip), lower it ``offset`` cm, release it, rise ``offset`` cm."""
        return cast(
            TaskResult, self._command("drop_brick", {"orientation": orientation, "offset": offset}, wait, strict)
        )

    def move_hand(
        self,
        orientation: Sequence[float] = (0, 0, 0),
        translation: Sequence[float] = (0, 0, 0),
        travel: str = "clear",
        *,
        wait: bool = True,
        strict: bool = False,
    ) -> TaskResult:
        """Move the tip by ``translation`` (cm, world axes: x forward, y left, z up) and rotate it by
        ``orientation`` (degrees, roll-pitch-yaw about world axes through the tip)."""
        return cast(
            TaskResult,
            self._command(
                "move_hand", {"orientation": orientation, "translation": translation, "travel": travel}, wait, strict
            ),
        )

    def move_by_object(
        self,
        obj: str,
        translation: Sequence[float] = (0, 0, 0),
        travel: str = "clear",
        *,
        wait: bool = True,
        strict: bool = False,
    ) -> TaskResult:
        """Put the tip at the object's key point plus ``translation`` (cm, world axes), keeping the
        tip's orientation.

        ``obj`` may be a place (an object's name, a dot, the place's name):
        ``move_by_object('tray.slot2', translation=[0, 0, 5])`` goes 5 cm over the tray's point slot2."""
        return cast(
            TaskResult,
            self._command("move_by_object", {"obj": obj, "translation": translation, "travel": travel}, wait, strict),
        )

    def grasp(self, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """The Gripper base skill, suction on: succeeds once the vacuum holds an object (the tip within
        2 mm of its surface for 0.1 s); fails, naming the nearest object and its distance, when nothing
        locks within the skill's timeout (2 s)."""
        return cast(TaskResult, self._command("grasp", {}, wait, strict))

    def release(self, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """The Gripper base skill, suction off: succeeds once the held object is released."""
        return cast(TaskResult, self._command("release", {}, wait, strict))

    def locate(self, obj: str, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """The Perception base skill: the result's ``value`` is the object's pose as ``state()`` gives it
        (metres: ``centroid``, ``orientation`` x y z w, ``held``) plus its ``key_point``,
        ``affordances`` and ``source`` (camera, simulator or grasp); the sighting is written to the
        graph as an observation."""
        return cast(TaskResult, self._command("locate", {"obj": obj}, wait, strict))

    def save_last_n_tasks(self, name: str, n: int, everyone: bool = False) -> TaskResult:
        """Save this session's last ``n`` robot tasks (undone ones skipped) as the object-centric skill
        ``name``; ``everyone=True`` takes them from every session on the robot."""
        return cast(
            TaskResult, self._command("save_last_n_tasks", {"name": name, "n": n, "everyone": everyone}, True, False)
        )

    def do_skill_from_library(
        self, name: str, mapping: Mapping[str, str] | None = None, *, wait: bool = True, strict: bool = False
    ) -> TaskResult:
        """Run a saved skill with its objects substituted: ``{'yellow': 'orange', 'red': 'green'}``.

        Places too, a place for a place: ``{'puck_red': 'puck_blue', 'tray.slot1': 'tray.slot4'}``."""
        return cast(
            TaskResult, self._command("do_skill_from_library", {"name": name, "mapping": mapping}, wait, strict)
        )

    def forget_skill(self, name: str) -> TaskResult:
        """Remove a saved skill from the library (built-in skills cannot be removed); the tasks that
        used it keep their history."""
        return cast(TaskResult, self._command("forget_skill", {"name": name}, True, False))

    def show_last_n_tasks(self, n: int = 10, mine: bool = False) -> Table:
        """Show the robot's last ``n`` tasks, every session's with a session column (``mine=True``: this
        session's own), and return them as dicts, oldest first; an undone task says by which undo."""
        return cast(Table, self._command("show_last_n_tasks", {"n": n, "mine": mine}, True, False))

    def achieve(self, goal: str) -> TaskResult:
        """Make the world look like ``goal`` (``'red on blue, green on yellow'``, or a tower
        ``'red on blue on yellow'``): plan the fewest steps over the built-in and saved skills from the
        facts the graph has now, print the plan and run it task by task, planning again (at most 3
        times) when a task fails or the world is not what the plan expected."""
        return cast(TaskResult, self._command("achieve", {"goal": goal}, True, False))

    def stop(self, *, wait: bool = True) -> TaskResult:
        """Interrupt the running task (and cancel queued ones); the robot holds still."""
        return cast(TaskResult, self._command("stop", {}, wait, False))

    def undo(self, *, wait: bool = True, strict: bool = False) -> TaskResult:
        """Restore the robot and scene to before the last task."""
        return cast(TaskResult, self._command("undo", {}, wait, strict))

    def pause(self, *, wait: bool = True) -> TaskResult:
        """Hold the running task where it is, within one control tick: the arm stops, the task is
        ``paused`` and keeps its target, so ``resume()`` finishes it there. Returns once the robot holds
        still; a call waiting for the task returns then too."""
        return cast(TaskResult, self._command("pause", {}, wait, False))

    def resume(self, *, wait: bool = True) -> TaskResult:
        """Go on with the paused task (a move goes on to the same target, from where the arm stopped).
        Returns when the task ends or pauses again (a breakpoint)."""
        return cast(TaskResult, self._command("resume", {}, wait, False))

    def step(self, *, wait: bool = True) -> TaskResult:
        """Run the paused task's next base-skill step (or finish the one it was paused in), then pause
        it again before the step after; returns then (or when the task ends)."""
        return cast(TaskResult, self._command("step", {}, wait, False))

    def break_before(self, skill: str, step: int, *, wait: bool = True) -> TaskResult:
        """Pause every task of ``skill`` before its step ``step`` (1-based, as ``instructo tree SKILL``
        numbers the steps), whenever it comes, until ``clear_breaks()``."""
        return cast(TaskResult, self._command("break_before", {"skill": skill, "step": step}, wait, False))

    def clear_breaks(self, *, wait: bool = True) -> TaskResult:
        """Forget every breakpoint (a paused task stays paused)."""
        return cast(TaskResult, self._command("clear_breaks", {}, wait, False))

    def skills(self) -> Table:
        """The skill library with signatures."""
        return cast(Table, self._command("skills", {}, True, False))

    def facts(self) -> Table:
        """The facts that hold now, from the graph's latest poses: on(x, y), on_table(x), clear(x),
        holding(x) or hand_empty, at(x, place)."""
        return cast(Table, self._command("facts", {}, True, False))

    def state(self) -> dict[str, Any]:
        """The robot and every object, as plain data in metres, world frame."""
        return cast(dict[str, Any], self._command("state", {}, True, False))

    def recording(self, seq: int) -> Table:
        """Task ``seq``'s recording: every status change of the controller's tree nodes while it ran, in
        order (time, node path, kind, status, step, what the node set its goal from), as plain dicts."""
        return cast(Table, self._command("recording", {"seq": seq}, True, False))
