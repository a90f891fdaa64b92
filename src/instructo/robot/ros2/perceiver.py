"""``CameraPerceiver``: what the perception node answers, from camera frames and the robot's state, without ROS.

    Locate goal (name) ─► a fixture?   ─► its calibrated pose from the scene         (source "scene")
                        ─► held?       ─► X_WT X_TO, the grasp kept since it began   (source "grasp")
                        ─► a marker?   ─► instructo.perception.markers.locate_marker (source "camera")
                        ─► otherwise   ─► instructo.perception.locate on the frame   (source "camera")
                                          the held object's outline cut out, objects that look alike
                                          told apart by their last sightings
    the vacuum and tip_pose topics ─► grasp(held, X_WT): X_TO = X_WT^-1 X_WO when a grasp begins
    objects() ─► every object's latest pose (sightings, grasps, fixtures)

The same estimator the twin's Locate runs (``instructo.robot.twin.goals.run_perception``), with the same
rules: it never guesses, and a goal it cannot answer ends ABORTED with the estimator's reason and
``code`` (not_visible, occluded, ambiguous, bad_fit). Thread-safe: one lock over the sightings and
the grasp (the executor's goals and the state callbacks both touch them).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from instructo.errors import PerceptionError
from instructo.geometry import Pose, as_vector3
from instructo.perception import LocateParams, ObjectModel, RgbdFrame, key_point, locate
from instructo.perception.markers import MarkerSpec, locate_marker, marker_summary
from instructo.robot.interface import ActionResult, GoalStatus, ObjectState, PerceivedObject
from instructo.robot.sighting import from_camera

__all__ = ["CameraPerceiver", "Fixture"]


@dataclass(frozen=True)
class Fixture:
    """An object welded in the cell: its pose is calibrated (the scene's), never looked for."""

    model: ObjectModel
    pose: Pose  # X_WO


class CameraPerceiver:
    """Locates ``models`` in camera frames (by colour, or by their fiducial in ``markers``, by name);
    ``fixtures`` answer with their scene pose."""

    def __init__(
        self,
        models: Sequence[ObjectModel],
        fixtures: Mapping[str, Fixture] | None = None,
        *,
        markers: Mapping[str, MarkerSpec] | None = None,
        params: LocateParams | None = None,
    ) -> None:
        self.models = {m.name: m for m in models}
        self.fixtures = dict(fixtures or {})
        self.markers = dict(markers or {})
        unknown = set(self.markers) - set(self.models)
        if unknown:
            raise ValueError(f"markers of objects it does not look for: {', '.join(sorted(unknown))}")
        if not self.models and not self.fixtures:
            raise ValueError("the perception node needs at least one object to look for")
        self.params = params
        self._lock = threading.Lock()
        self._seen: dict[str, Pose] = {}  # name -> the latest X_WO (camera, grasp or release)
        self._held: str | None = None
        self._X_TO: Pose | None = None  # the held object in the tool frame, from the grasp's start
        self._tip: Pose | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return (*self.models, *self.fixtures)

    # --- the robot's state ---------------------------------------------------------------

    def grasp(self, held: str | None, tip: Pose | None) -> None:
        """The vacuum holds ``held`` (None: nothing) with the tool at ``tip`` (X_WT; None: not known yet).
        A grasp that begins fixes X_TO from the object's latest sighting; while it lasts the object
        moves with the tool; when it ends the object stays where the tool last had it (until seen)."""
        with self._lock:
            if tip is not None:
                self._tip = tip
            if held != self._held:
                if self._held is not None and self._X_TO is not None and self._tip is not None:
                    self._seen[self._held] = _compose(self._tip, self._X_TO)  # released: where it was let go
                self._held, self._X_TO = held, None
                if held is not None and held in self._seen and self._tip is not None:
                    self._X_TO = _compose(_inverse(self._tip), self._seen[held])
            elif held is not None and self._X_TO is None and held in self._seen and self._tip is not None:
                self._X_TO = _compose(_inverse(self._tip), self._seen[held])  # the tool's pose came late

    def objects(self) -> list[ObjectState]:
        """Every object whose pose is known now: the movable ones first (scene order), then the fixtures."""
        with self._lock:
            held = self._held_pose()
            states = []
            for name in self.models:
                pose = held if name == self._held and held is not None else self._seen.get(name)
                if pose is not None:
                    states.append(ObjectState(name, pose, name == self._held))
        return states + [ObjectState(name, f.pose, False) for name, f in self.fixtures.items()]

    def last_seen(self) -> dict[str, Pose]:
        with self._lock:
            return dict(self._seen)

    # --- goals ---------------------------------------------------------------------------

    def check(self, name: str) -> ActionResult[PerceivedObject] | None:
        """A result that needs no frame (unknown object: REJECTED; a fixture; the held object), or None."""
        if name in self.fixtures:
            fixture = self.fixtures[name]
            return ActionResult(
                GoalStatus.SUCCEEDED,
                "a fixture: pose from the scene",
                _perceived(fixture.model, fixture.pose, False, "scene"),
            )
        if name not in self.models:
            known = ", ".join(self.names)
            return ActionResult(GoalStatus.REJECTED, f"unknown object {name!r}; the perception node knows: {known}")
        with self._lock:
            if name == self._held:
                pose = self._held_pose()
                if pose is not None:
                    value = _perceived(self.models[name], pose, True, "grasp")
                    return ActionResult(GoalStatus.SUCCEEDED, "held: pose from the grasp", value)
        return None

    def locate(
        self, name: str, frame: RgbdFrame, last_seen: Mapping[str, Pose] | None = None
    ) -> ActionResult[PerceivedObject]:
        """``name`` in ``frame``: SUCCEEDED with the camera's PerceivedObject, or ABORTED with the reason
        and code. ``last_seen``: where the caller's world model last had objects (this node's own sightings
        fill in the rest)."""
        early = self.check(name)
        if early is not None:
            return early
        with self._lock:
            seen = {**self._seen, **dict(last_seen or {})}
            held, held_pose = self._held, self._held_pose()
        exclude = []
        if held is not None and held_pose is not None and held in self.models:
            exclude.append((self.models[held], held_pose))
        # objects seen by their marker, not their colour, are nobody's look-alike (a grey part has no hue)
        others = [m for n, m in self.models.items() if n not in (name, held) and n not in self.markers]
        marker = self.markers.get(name)
        try:
            if marker is not None:
                estimate = locate_marker(frame, self.models[name], marker)
            else:
                estimate = locate(
                    frame, self.models[name], exclude=exclude, lookalikes=others, last_seen=seen, params=self.params
                )
        except PerceptionError as exc:
            return ActionResult(GoalStatus.ABORTED, str(exc), None, exc.kind)
        with self._lock:
            self._seen[name] = estimate.pose
        summary = estimate.summary() if marker is None else marker_summary(estimate, marker)
        return ActionResult(GoalStatus.SUCCEEDED, summary, from_camera(estimate))

    # --- lock held -----------------------------------------------------------------------

    def _held_pose(self) -> Pose | None:
        if self._held is None or self._X_TO is None or self._tip is None:
            return None
        return _compose(self._tip, self._X_TO)


def _perceived(model: ObjectModel, X_WO: Pose, held: bool, source: str) -> PerceivedObject:
    R, p = _matrix(X_WO)
    affordances = tuple(as_vector3(R @ np.asarray(a, dtype=float) + p) for a in model.affordances)
    return PerceivedObject(model.name, X_WO, affordances, key_point(affordances), held, source)


def _matrix(X: Pose) -> tuple[np.ndarray, np.ndarray]:
    return Rotation.from_quat(X.orientation).as_matrix(), np.asarray(X.translation, dtype=float)


def _pose(R: np.ndarray, p: np.ndarray) -> Pose:
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return Pose(as_vector3([float(v) for v in p]), (float(x), float(y), float(z), float(w)))


def _compose(X_AB: Pose, X_BC: Pose) -> Pose:
    R_AB, p_AB = _matrix(X_AB)
    R_BC, p_BC = _matrix(X_BC)
    return _pose(R_AB @ R_BC, R_AB @ p_BC + p_AB)


def _inverse(X_AB: Pose) -> Pose:
    R, p = _matrix(X_AB)
    return _pose(R.T, -R.T @ p)
