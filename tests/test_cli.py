from __future__ import annotations

from pathlib import Path

import pytest

from instructo.cli import format_table, main


def test_graph_command_prints_query_rows(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert (
        main(
            [
                "graph",
                "--data-dir",
                str(tmp_path),
                "MATCH (c:Counter) RETURN c.name AS counter ORDER BY counter",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert out.splitlines()[0] == "counter" and "element" in out and "(2 rows)" in out


def test_graph_command_is_read_only_unless_asked(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert main(["graph", "--data-dir", str(tmp_path), "CREATE (:Note {text: $t})", "--param", 't="hi"']) == 2
    assert "read-only" in capsys.readouterr().err
    assert main(["graph", "--data-dir", str(tmp_path), "--write", "CREATE (:Note {text: $t})", "--param", "t=hi"]) == 0
    assert main(["graph", "--data-dir", str(tmp_path), "--json", "MATCH (n:Note) RETURN n.text AS text"]) == 0
    assert capsys.readouterr().out.strip().endswith('{"text": "hi"}')


def test_unreachable_graph_is_reported_plainly(capsys: pytest.CaptureFixture[str]):
    assert main(["graph", "--graph", "falkordb://127.0.0.1:1/x", "RETURN 1"]) == 2
    assert capsys.readouterr().err.startswith("instructo: no graph server answers at falkordb://127.0.0.1:1/x")


def test_format_table_aligns_columns():
    table = format_table(["a", "long name"], [[1, "x"], [2.5, {"k": 1}]])
    assert table.splitlines() == ["a    long name", "---  ---------", "1    x", '2.5  {"k": 1}', "(2 rows)"]


def test_serve_refuses_a_bad_port_or_token_plainly(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert main(["serve", "--data-dir", str(tmp_path), "--port", "70000"]) == 2
    assert capsys.readouterr().err.startswith("instructo: port must be a number from 0 to 65535, got 70000")
    assert main(["serve", "--data-dir", str(tmp_path), "--token", "short"]) == 2
    assert "a service token must be at least 16 printable characters" in capsys.readouterr().err


def test_the_demo_passes_with_camera_perception(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    from instructo.kg import open_store
    from instructo.robot.twin import TwinConfig

    assert TwinConfig().perception == "camera"  # what the demo's twin locates the bricks with
    data = tmp_path / "data"
    assert main(["demo", "--data-dir", str(data), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert out.count(" cm from its goal") == 3 and "MISSED" not in out and "Done:" in out
    assert (tmp_path / "out" / "report.html").exists()
    with open_store(data_dir=data) as store:
        sources = {r.source for r in store.observations.history("yellow", limit=100_000)}
    assert {"reset", "camera"} <= sources  # it started afresh, and saw the bricks through the camera
