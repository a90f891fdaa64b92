"""Places are references: a puck put in a tray's slot, saved as a skill, and the skill run on the other puck
and slot (real FalkorDB, real Drake twin, a scene file written here)."""

from __future__ import annotations

import math
import os
import re
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from instructo import Session
from instructo.errors import ValidationError
from instructo.geometry import Pose
from instructo.kg import EmbeddedServer

TRAY_XY, TRAY_SIZE = (0.50, -0.15), (0.30, 0.20, 0.02)
SLOTS = {"slot1": (-0.08, 0.0, 0.01), "slot2": (0.08, 0.0, 0.01)}
CELL = f"""
table: {{size: [1.2, 1.4, 0.05], center_xy: [0.35, 0.0], rgba: [0.62, 0.52, 0.40, 1]}}
camera: {{position: [1.45, -0.60, 0.95], target: [0.28, 0.0, 0.24]}}
home_tip: {{translation: [0.45, 0.0, 0.30]}}
objects:
  - {{name: tray, shape: box, size: {list(TRAY_SIZE)}, fixed: true, position_xy: {list(TRAY_XY)},
     rgba: [0.35, 0.35, 0.38, 1], places: {{slot1: {list(SLOTS["slot1"])}, slot2: {list(SLOTS["slot2"])}}}}}
  - {{name: puck_a, shape: cylinder, radius: 0.02, height: 0.03, color: cyan, rgba: [0.10, 0.80, 0.85, 1],
     position_xy: [0.40, 0.15]}}
  - {{name: puck_b, shape: cylinder, radius: 0.02, height: 0.03, color: magenta, rgba: [0.90, 0.10, 0.70, 1],
     position_xy: [0.40, 0.25]}}
"""
# cm over the slot: the puck (3 cm) hangs under the tip, drop_brick lowers it 3 cm, then it falls 1 cm
OVER = 7


@pytest.fixture
def session(tmp_path: Path, graph_server: EmbeddedServer, monkeypatch: pytest.MonkeyPatch) -> Iterator[Session]:
    cache = os.environ.get("INSTRUCTO_CACHE") or str(Path.home() / ".cache" / "instructo")
    monkeypatch.setenv("INSTRUCTO_CACHE", cache)  # the converted Panda the other twin tests use
    graph = f"falkordb+unix://{graph_server.socket_path}?graph=places-{uuid.uuid4().hex[:12]}"
    (tmp_path / "cell.yaml").write_text(CELL)
    with Session(data_dir=tmp_path / "data", graph=graph, robot="twin", scene=tmp_path / "cell.yaml") as s:
        yield s


def slot_world(name: str) -> tuple[float, float, float]:
    """Where the tray's place ``name`` is, in W (the tray is welded at yaw 0 on a 5 cm table top)."""
    X_WO = Pose((TRAY_XY[0], TRAY_XY[1], TRAY_SIZE[2] / 2), (0, 0, 0, 1))
    return X_WO.transform_point(SLOTS[name])


def horizontal(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def test_a_puck_put_in_a_slot_is_saved_and_the_skill_puts_the_other_puck_in_another_slot(session: Session):
    assert session.pickup_brick("puck_a").ok
    moved = session.move_by_object("tray.slot1", translation=[0, 0, OVER])
    assert moved.ok, moved.reason
    assert session.state()["robot"]["tip_translation"] == pytest.approx(
        [*slot_world("slot1")[:2], slot_world("slot1")[2] + OVER / 100], abs=0.003
    )
    dropped = session.drop_brick()
    assert dropped.ok, dropped.reason
    puck_a = session.state()["objects"]["puck_a"]
    assert horizontal(puck_a["centroid"], slot_world("slot1")) < 0.005

    saved = session.save_last_n_tasks("PlacePuck", 3)
    assert saved.ok, saved.reason
    skill = session.local.store.skill("PlacePuck")
    assert skill is not None and skill.roles == ("puck_a", "tray.slot1")

    ran = session.do_skill_from_library("PlacePuck", {"puck_a": "puck_b", "tray.slot1": "tray.slot2"})
    assert ran.ok, ran.reason
    assert dict(session.local.store.task(ran.element_id).objects) == {"puck_a": "puck_b", "tray.slot1": "tray.slot2"}
    objects = session.state()["objects"]
    assert horizontal(objects["puck_b"]["centroid"], slot_world("slot2")) < 0.005
    assert horizontal(objects["puck_a"]["centroid"], slot_world("slot1")) < 0.005  # left where it was put

    not_a_place = "'tray.slot1' is a place in PlacePuck: map it to a place, not 'puck_a'"
    with pytest.raises(ValidationError, match=re.escape(not_a_place)):
        session.do_skill_from_library("PlacePuck", {"tray.slot1": "puck_a"})
    with pytest.raises(ValidationError, match=re.escape("unknown place 'tray.slot9'; tray's places: slot1, slot2")):
        session.do_skill_from_library("PlacePuck", {"tray.slot1": "tray.slot9"})


def test_unknown_places_and_skills_named_like_places_are_refused_and_write_nothing(session: Session):
    store = session.local.store
    nodes = store.cypher("MATCH (n) RETURN count(n)").rows[0][0]
    refusals = {
        "unknown place 'tray.slot9'; tray's places: slot1, slot2": lambda: session.move_by_object("tray.slot9"),
        "unknown place 'puck_a.top'; puck_a has no places": lambda: session.move_by_object("puck_a.top"),
        "unknown object 'shelf' in the place 'shelf.slot1'; objects with places: tray": lambda: session.move_by_object(
            "shelf.slot1"
        ),
        "'tray.slot1' is a place; object must be an object": lambda: session.pickup_brick("tray.slot1"),
        "a skill may not be named 'slot1': that is the name of a place (tray.slot1)": lambda: (
            session.save_last_n_tasks("slot1", 1)
        ),
        "a skill may not be named 'tray.slot2': that is the name of a place (tray.slot2)": lambda: (
            session.save_last_n_tasks("tray.slot2", 1)
        ),
    }
    for message, call in refusals.items():
        with pytest.raises(ValidationError, match=re.escape(message)):
            call()
    assert store.cypher("MATCH (n) RETURN count(n)").rows[0][0] == nodes
