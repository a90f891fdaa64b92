"""instructo: program robot manipulators by instructions."""

from instructo.errors import (
    GraphError,
    GraphUnavailableError,
    InstructoError,
    RobotError,
    SkillError,
    TaskFailedError,
    ValidationError,
)

__version__ = "0.1.0"

__all__ = [
    "GraphError",
    "GraphUnavailableError",
    "InstructoError",
    "RobotError",
    "SkillError",
    "TaskFailedError",
    "ValidationError",
    "__version__",
]
