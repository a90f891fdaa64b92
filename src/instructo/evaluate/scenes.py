"""Seeded, randomized variants of a scene: every movable object moved and turned a little, none
overlapping another or a fixture (fixtures stay where the scene puts them: they are calibrated).

Scene ``i`` of seed ``s`` depends on nothing but ``(s, i)`` and the base scene, so every
backend (and every process) makes the same scene ``i``. A variant is written as a scene YAML
file the twin loads (``position_xy`` in m, ``yaw_deg`` in degrees per brick).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from instructo.errors import ValidationError
from instructo.robot.twin.scene import Scene, load_scene, scene_file

__all__ = ["BrickPerturbation", "ScenePerturbation", "off_table", "overlapping", "perturb", "scene_variants"]

MAX_TRIES = 1000  # draws per scene before giving up on finding one without overlaps
CLEARANCE = 0.005  # m between the footprints' circumscribed circles


@dataclass(frozen=True)
class BrickPerturbation:
    """How one brick moved from the base scene: ``dx``, ``dy`` in m (world), ``dyaw`` in rad."""

    name: str
    dx: float
    dy: float
    dyaw: float

    @property
    def distance(self) -> float:
        return math.hypot(self.dx, self.dy)

    def as_dict(self) -> dict[str, float | str]:
        return {
            "name": self.name,
            "dx_cm": round(self.dx * 100, 4),
            "dy_cm": round(self.dy * 100, 4),
            "dyaw_deg": round(math.degrees(self.dyaw), 4),
        }


@dataclass(frozen=True)
class ScenePerturbation:
    """Scene ``index`` of a seeded set: the base scene's file and each brick's perturbation."""

    index: int
    seed: int
    base: Path
    bricks: tuple[BrickPerturbation, ...]

    @property
    def max_distance(self) -> float:
        """m: the largest move of any brick."""
        return max((b.distance for b in self.bricks), default=0.0)

    @property
    def max_turn(self) -> float:
        """rad: the largest turn of any brick."""
        return max((abs(b.dyaw) for b in self.bricks), default=0.0)

    def as_dict(self) -> dict[str, Any]:
        return {
            "max_cm": round(self.max_distance * 100, 4),
            "max_deg": round(math.degrees(self.max_turn), 4),
            "bricks": [b.as_dict() for b in self.bricks],
        }

    def scene_data(self) -> dict[str, Any]:
        """The base scene file's data with every movable object moved and turned (``yaw_deg``);
        a mesh file is named by its absolute path (the variant is written elsewhere)."""
        data: dict[str, Any] = yaml.safe_load(self.base.read_text())
        moves = {b.name: b for b in self.bricks}
        for brick in [*data.get("bricks", []), *data.get("objects", [])]:
            if "mesh" in brick:
                brick["mesh"] = str((self.base.parent / str(brick["mesh"])).resolve())
            move = moves.get(str(brick["name"]))
            if move is None:
                continue
            x, y = (float(v) for v in brick["position_xy"])
            yaw = math.radians(float(brick.pop("yaw_deg"))) if "yaw_deg" in brick else float(brick.pop("yaw", 0.0))
            brick["position_xy"] = [x + move.dx, y + move.dy]
            brick["yaw_deg"] = math.degrees(yaw + move.dyaw)
        data["name"] = f"{data.get('name', self.base.stem)}-seed{self.seed}-scene{self.index}"
        return data

    def write(self, path: Path) -> Path:
        """Write the variant as a scene file the twin loads; returns ``path``."""
        path.write_text(yaml.safe_dump(self.scene_data(), sort_keys=False))
        return path


def perturb(
    index: int, *, seed: int, jitter: float, turn: float, base: Path | str | None = None
) -> ScenePerturbation:
    """Scene ``index``: every brick moved by up to ``jitter`` m (uniform in a disc) and turned by up to
    ``turn`` rad (uniform), with no two footprints overlapping. Depends only on (seed, index, base)."""
    if not (math.isfinite(jitter) and jitter >= 0 and math.isfinite(turn) and turn >= 0):
        raise ValidationError(f"jitter and turn must be finite and >= 0, got {jitter!r}, {turn!r}")
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ValidationError(f"scene index must be a whole number >= 0, got {index!r}")
    base_path = scene_file(base)  # a path, or a shipped cell by name ("tray")
    scene = load_scene(base_path)
    rng = np.random.default_rng([seed, index])
    for _ in range(MAX_TRIES):
        bricks = []
        for brick in scene.bricks:
            radius = jitter * math.sqrt(float(rng.uniform()))
            angle = float(rng.uniform(0.0, 2.0 * math.pi))
            dyaw = float(rng.uniform(-turn, turn))
            bricks.append(BrickPerturbation(brick.name, radius * math.cos(angle), radius * math.sin(angle), dyaw))
        candidate = ScenePerturbation(index, seed, base_path, tuple(bricks))
        if not overlapping(scene, candidate) and not off_table(scene, candidate):
            return candidate
    raise ValidationError(
        f"no scene with every brick on the table and none overlapping in {MAX_TRIES} draws at jitter "
        f"{jitter * 100:.1f} cm; use a smaller one"
    )


def scene_variants(
    n: int, *, seed: int, jitter: float, turn: float, base: Path | str | None = None
) -> list[ScenePerturbation]:
    """Scenes 0 .. n-1 of ``seed`` (see ``perturb``)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValidationError(f"the number of scenes must be a whole number >= 1, got {n!r}")
    return [perturb(i, seed=seed, jitter=jitter, turn=turn, base=base) for i in range(n)]


def _placed(scene: Scene, perturbation: ScenePerturbation) -> list[tuple[str, tuple[float, float], float]]:
    """(name, centre xy, circumscribed radius of the footprint) of every movable object after the
    perturbation, then of every fixture (where the scene has it)."""
    moves: Mapping[str, BrickPerturbation] = {b.name: b for b in perturbation.bricks}
    placed = []
    for brick in (*scene.bricks, *scene.fixtures):
        move = moves.get(brick.name)
        x, y = brick.position_xy
        if move is not None:
            x, y = x + move.dx, y + move.dy
        placed.append((brick.name, (x, y), math.hypot(brick.size[0], brick.size[1]) / 2.0))
    return placed


def off_table(scene: Scene, perturbation: ScenePerturbation) -> list[str]:
    """Objects whose footprint (any yaw) is not wholly on the table top."""
    (cx, cy), (sx, sy) = scene.table.center_xy, scene.table.size[:2]
    return [
        name
        for name, (x, y), r in _placed(scene, perturbation)
        if abs(x - cx) > sx / 2.0 - r or abs(y - cy) > sy / 2.0 - r
    ]


def overlapping(scene: Scene, perturbation: ScenePerturbation) -> list[tuple[str, str]]:
    """Pairs of a moved object and another object whose footprints' circumscribed circles (any yaw)
    come within ``CLEARANCE`` (two fixtures are where the scene file says, and it was checked)."""
    placed = _placed(scene, perturbation)
    fixed = {f.name for f in scene.fixtures}
    return [
        (a, b)
        for (a, pa, ra), (b, pb, rb) in itertools.combinations(placed, 2)
        if not (a in fixed and b in fixed) and math.dist(pa, pb) < ra + rb + CLEARANCE
    ]
