"""The exceptions instructo raises.

    InstructoError                 root: catch this to catch everything of ours
    ├── ValidationError            bad input to an instruction, a skill or the graph; nothing was written
    ├── GraphError                 the knowledge graph refused or failed a query
    │   └── GraphUnavailableError  no graph server could be reached (the message says where we looked)
    ├── RobotError                 the robot (or its twin) could not be built, started or commanded
    │   └── PerceptionError        the camera could not locate an object (not visible, hidden, ambiguous)
    ├── SkillError                 a skill could not be set up from its data (the task fails with this reason)
    │   └── PlanningError          a goal was refused before anything moved (``kind`` says why, ``facts`` which)
    ├── TaskFailedError            a task did not succeed and the caller asked for strict=True
    └── ServiceError               the remote service (instructo serve) could not be reached or refused us

Foreign errors (redis, Drake, OS) are translated at the boundary with ``raise ... from exc``.
"""

from __future__ import annotations


class InstructoError(Exception):
    """Root of every error instructo raises on purpose."""


class ValidationError(InstructoError, ValueError):
    """An argument is not allowed; the message says what is."""


class GraphError(InstructoError):
    """The knowledge graph refused or failed a query."""


class GraphUnavailableError(GraphError):
    """No graph server answered where we looked."""


class RobotError(InstructoError):
    """The robot or its digital twin could not do what was asked."""


class PerceptionError(RobotError):
    """The camera could not locate an object; ``kind`` says why and the message says so in words.

    Kinds: ``not_visible`` (no or too few pixels of its color), ``occluded`` (partly hidden beyond what
    the fit tolerates), ``ambiguous`` (more than one object of its color, or its marker seen twice),
    ``bad_fit`` (its pixels do not fit its box), ``oblique`` (its marker's face turns too far from the
    camera).
    """

    def __init__(self, message: str, *, kind: str) -> None:
        super().__init__(message)
        self.kind = kind


class SkillError(InstructoError):
    """A skill could not be set up or checked; the message is the task's failure reason."""


class PlanningError(SkillError):
    """A goal was refused before any skill ran; the message names the facts and says what is allowed.

    Kinds: ``unreadable`` (goal text that is no fact), ``unknown_object`` (a fact about an object not in
    the world), ``bad_arity`` (a predicate used with two numbers of arguments), ``bad_action`` (a skill's
    model is not over its parameters, or two skills share a name), ``no_skill`` (no skill makes the
    predicate true), ``contradictory`` (goal facts that cannot hold together, like a cycle of ``on``),
    ``unreachable`` (the planner proved the goal cannot be reached from the state), ``timeout`` (the
    planner found no plan in time). ``facts`` are the offending facts as text (``on(red, blue)``).
    """

    def __init__(self, message: str, *, kind: str, facts: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.kind = kind
        self.facts = facts


class TaskFailedError(InstructoError):
    """A task ended without success (raised only when the caller asked for strict=True)."""

    def __init__(self, message: str, *, status: str = "failed", reason: str = "") -> None:
        super().__init__(message)
        self.status = status
        self.reason = reason


class ServiceError(InstructoError):
    """The remote programming service could not be reached, refused the token, or failed a request."""

    def __init__(self, message: str, *, status_code: int | None = None) -> None:
        super().__init__(message)
        self.status_code = status_code
