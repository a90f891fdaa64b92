"""`instructo tree SKILL`: a saved skill's tree out of a real graph as BehaviorTree.CPP v4 XML, dot and svg."""

from __future__ import annotations

import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from instructo.api.commands import BUILT_IN_SKILLS
from instructo.cli import main
from instructo.kg import AgentRecord, ObjectRecord, SkillRecord, TaskRequest, TaskStatus, open_store
from instructo.skills.custom import skill_from_tasks
from instructo.skills.export import numbered
from instructo.skills.library import ensure_library

CALLS = (
    ("pickup_brick", "pickup_brick('red', offset=3)", {"offset": 0.03}, (("target", "red"),)),
    ("move_by_object", "move_by_object('blue', translation=[0, 0, 8])", {"translation": [0, 0, 0.08]},
     (("reference", "blue"),)),
    ("drop_brick", "drop_brick(offset=3)", {"offset": 0.03, "orientation": [0, 0, 0]}, ()),
)


@pytest.fixture
def saved(tmp_path: Path) -> SkillRecord:
    """PileBrickOnBrick saved in an embedded graph in ``tmp_path`` from three succeeded tasks."""
    with open_store(data_dir=tmp_path) as store:
        store.add_agent(AgentRecord("panda"))
        for name in ("red", "blue"):
            store.add_object(ObjectRecord(name, name, (0.04, 0.04, 0.05), affordances=((0, 0, 0.025),)))
        library = {s.name: s for s in ensure_library(store, BUILT_IN_SKILLS)}
        tasks = []
        for skill, signature, params, objects in CALLS:
            request = TaskRequest(skill, signature, "panda", params, objects, status=TaskStatus.SUCCEEDED)
            tasks.append(store.insert_task(request))
        store.add_skill(skill_from_tasks("PileBrickOnBrick", tasks, library))
        stored = store.skill("PileBrickOnBrick")
    assert stored is not None
    return stored


def expected_names(skill: SkillRecord) -> list[str]:
    """The skill's node names in the order the graph keeps its tree, the skill itself first."""
    return [skill.name] + [node.name for node, _, _ in numbered(skill.children)]


def test_the_xml_is_behaviortree_cpp_v4_and_lists_the_skills_nodes_in_order(
    tmp_path: Path, saved: SkillRecord, capsys: pytest.CaptureFixture[str]
):
    out = tmp_path / "PileBrickOnBrick.xml"
    assert main(["tree", "PileBrickOnBrick", "--data-dir", str(tmp_path), "--out", str(out)]) == 0
    root = ET.parse(out).getroot()  # well formed, or this raises
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    assert root.get("main_tree_to_execute") == "PileBrickOnBrick"
    (tree,) = root.findall("BehaviorTree")
    nodes = list(tree.iter())[1:]  # document order, below <BehaviorTree>
    assert [n.get("name") for n in nodes] == expected_names(saved)
    assert len(nodes) == 1 + len(list(numbered(saved.children)))
    steps = [n for n in nodes if n.get("step") is not None]
    assert [int(n.get("step", 0)) for n in steps] == list(range(1, len(steps) + 1))
    assert len(steps) == 6 + 3 + 3  # pickup_brick, move_by_object, drop_brick
    assert {n.tag for n in steps} == {"Perception", "Cartesian", "Gripper"}
    # each task of the skill is a Sequence under the skill's, named by its call
    assert [n.get("name") for n in nodes[0]] == [signature for _, signature, _, _ in CALLS]
    declared = {e.get("ID") for e in root.find("TreeNodesModel") or []}
    assert {n.tag for n in nodes if n.tag != "Sequence"} <= declared  # Groot2 knows every node it shows
    approach = next(n for n in steps if n.get("name") == "Approach")
    assert approach.get("target", "").startswith("json:{") and '"object":"red"' in approach.get("target", "")


def test_dot_and_svg_draw_the_same_nodes(tmp_path: Path, saved: SkillRecord, capsys: pytest.CaptureFixture[str]):
    assert main(["tree", "PileBrickOnBrick", "--data-dir", str(tmp_path), "--format", "dot"]) == 0
    dot = capsys.readouterr().out
    assert dot.startswith("digraph PileBrickOnBrick {")
    labels = re.findall(r'label="([^"]*)"', dot)  # the nodes in the order they are drawn
    assert "3. Suction on (Gripper)" in labels and "12. Rise (Cartesian)" in labels
    numbered_labels = [label for label in labels if label.split(".")[0].isdigit()]
    assert [int(label.split(".")[0]) for label in numbered_labels] == list(range(1, 13))
    if shutil.which("dot") is None:
        pytest.skip("Graphviz's dot is not installed (the Debian package graphviz; make system-deps installs it)")
    svg = tmp_path / "tree.svg"
    assert main(["tree", "PileBrickOnBrick", "--data-dir", str(tmp_path), "--format", "svg", "--out", str(svg)]) == 0
    drawn = ET.parse(svg).getroot()
    assert drawn.tag.endswith("svg")
    texts = [t.text for t in drawn.iter() if t.tag.endswith("text")]
    assert "3. Suction on (Gripper)" in texts


def test_svg_without_graphviz_says_which_package_to_install(
    tmp_path: Path, saved: SkillRecord, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
):
    monkeypatch.setenv("PATH", str(tmp_path / "no-programs-here"))
    assert main(["tree", "PileBrickOnBrick", "--data-dir", str(tmp_path), "--format", "svg"]) == 2
    assert "sudo apt-get install graphviz" in capsys.readouterr().err


def test_an_unknown_skill_is_refused_naming_those_with_trees(tmp_path: Path, saved: SkillRecord, capsys):
    assert main(["tree", "Nope", "--data-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no skill named 'Nope'" in err and "PileBrickOnBrick" in err and "pickup_brick" in err
