"""The built-in library in the real graph: written from the command table, reworded when the table changed."""

from __future__ import annotations

import dataclasses

from instructo.api.commands import BUILT_IN_SKILLS, COMMANDS
from instructo.kg import GraphStore
from instructo.kg.records import SkillKind
from instructo.skills.library import Control, control_of, ensure_library


def test_a_graph_with_an_older_tables_words_is_reworded_and_keeps_its_saved_skills(store: GraphStore):
    older = [
        dataclasses.replace(s, signature="show_last_n_tasks(n=10)", description="List the last n tasks")
        if s.name == "show_last_n_tasks"
        else dataclasses.replace(s, params={}) if s.name == "stop" else s
        for s in BUILT_IN_SKILLS
    ]
    ensure_library(store, older)  # as an older instructo left the graph
    assert store.skill("show_last_n_tasks").signature == "show_last_n_tasks(n=10)"
    assert control_of(store.skill("stop")) is None
    library = {s.name: s for s in ensure_library(store, BUILT_IN_SKILLS)}
    assert library["show_last_n_tasks"].signature == COMMANDS["show_last_n_tasks"].shown_signature()
    assert library["show_last_n_tasks"].description == COMMANDS["show_last_n_tasks"].summary
    assert control_of(library["stop"]) is Control.STOP and control_of(library["undo"]) is Control.UNDO
    assert library["pickup_brick"].children == next(s for s in BUILT_IN_SKILLS if s.name == "pickup_brick").children
    assert all(s.kind is not SkillKind.CUSTOM for s in library.values())


def test_every_command_with_a_library_kind_has_its_record():
    names = {s.name for s in BUILT_IN_SKILLS}
    assert {spec.name for spec in COMMANDS.values() if spec.skill_kind is not None} <= names
    assert {"skills", "state", "do_skill_from_library"}.isdisjoint(names)  # queries, and the saved skills' runner
