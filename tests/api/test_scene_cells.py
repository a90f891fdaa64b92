"""Sessions on different scene files over one data folder: the graph's objects are the scene's, and a
refused scene file writes nothing (real FalkorDB, real Drake twin)."""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import pytest

from instructo import Session
from instructo.errors import InstructoError
from instructo.kg import EmbeddedServer, GraphStore
from instructo.kg.falkordb_backend import FalkorDBBackend

CELL = """
table: {size: [1.2, 1.4, 0.05], center_xy: [0.35, 0.0], rgba: [0.62, 0.52, 0.40, 1]}
camera: {position: [1.45, -0.60, 0.95], target: [0.28, 0.0, 0.24]}
home_tip: {translation: [0.45, 0.0, 0.30]}
objects:
  - {name: tray, shape: box, size: [0.30, 0.20, 0.02], fixed: true, position_xy: [0.50, -0.15],
     rgba: [0.35, 0.35, 0.38, 1], places: {slot1: [-0.10, -0.05, 0.01]}}
  - {name: puck_cyan, shape: cylinder, radius: 0.02, height: 0.03, color: cyan, rgba: [0.10, 0.80, 0.85, 1],
     position_xy: [0.40, 0.20]}
"""


@pytest.fixture
def graph(graph_server: EmbeddedServer, monkeypatch: pytest.MonkeyPatch) -> str:
    # the converted Panda where the other twin tests keep it (not a fresh conversion in each data folder)
    cache = os.environ.get("INSTRUCTO_CACHE") or str(Path.home() / ".cache" / "instructo")
    monkeypatch.setenv("INSTRUCTO_CACHE", cache)
    return f"falkordb+unix://{graph_server.socket_path}?graph=cells-{uuid.uuid4().hex[:12]}"


def _store(graph_server: EmbeddedServer, graph: str) -> GraphStore:
    return GraphStore(FalkorDBBackend(graph.split("graph=")[1], unix_socket=str(graph_server.socket_path)))


def _known(session: Session) -> str:
    try:
        session.pickup_brick("nothing-such")
    except InstructoError as exc:
        return str(exc)
    raise AssertionError("an unknown object was accepted")


def test_switching_cells_retires_the_other_cells_objects(tmp_path: Path, graph: str, graph_server: EmbeddedServer):
    (tmp_path / "cell.yaml").write_text(CELL)
    with Session(data_dir=tmp_path / "data", graph=graph, robot="twin", scene=tmp_path / "cell.yaml") as s:
        known = _known(s)
        assert "puck_cyan" in known and "tray" in known and "red" not in known
    with Session(data_dir=tmp_path / "data", graph=graph, robot="twin") as s:  # the paper's cell
        known = _known(s)
        assert "red" in known and "puck_cyan" not in known and "tray" not in known
    store = _store(graph_server, graph)
    try:
        assert [o.name for o in store.objects()] == ["red", "green", "blue", "yellow", "orange", "purple"]
        retired = store.cypher("MATCH (o:RetiredObject) RETURN o.name ORDER BY o.name").rows
        assert retired == [["puck_cyan"], ["tray"]]
    finally:
        store.close()


def test_a_refused_scene_file_writes_nothing_to_the_graph(tmp_path: Path, graph: str, graph_server: EmbeddedServer):
    (tmp_path / "cell.yaml").write_text(CELL)
    with Session(data_dir=tmp_path / "data", graph=graph, robot="twin", scene=tmp_path / "cell.yaml"):
        pass
    store = _store(graph_server, graph)
    try:
        before = store.cypher("MATCH (n) RETURN count(n)").rows, [o.name for o in store.objects()]
        bad = tmp_path / "bad.yaml"
        mistakes = {
            "a colour the camera cannot segment": CELL.replace(
                "color: cyan, rgba: [0.10, 0.80, 0.85, 1]", "rgba: [1, 1, 1, 1]"
            ),
            "an unknown section": CELL + "trays: []\n",
            "a cylinder with a size": CELL.replace("radius: 0.02, height: 0.03", "size: [0.04, 0.04, 0.03]"),
        }
        for mistake, text in mistakes.items():
            bad.write_text(text)
            with pytest.raises(InstructoError):
                Session(data_dir=tmp_path / "data", graph=graph, robot="twin", scene=bad)
            after = store.cypher("MATCH (n) RETURN count(n)").rows, [o.name for o in store.objects()]
            assert after == before, mistake
    finally:
        store.close()
