"""The behaviour-tree task controller: the main tree (Fig. 4), the chooser, Algorithm 1, the loop
and its parts (task queue, undo history, frame recorder; the world model it writes is skills.world)."""

from instructo.controller.loop import ControllerStatus, TaskController, TickRecord
from instructo.controller.tree import MainTree

__all__ = ["ControllerStatus", "MainTree", "TaskController", "TickRecord"]
