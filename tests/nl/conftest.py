"""One sentence encoder and one translator for the whole test run (each loads once), and a scene."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

import instructo.nl as nl
from instructo.api.commands import BUILT_IN_SKILLS
from instructo.kg.records import ObjectRecord, SkillKind, SkillRecord
from instructo.nl import EmbeddingTranslator, Vocabulary
from instructo.nl.encoder import SentenceEncoder, load_encoder

#: The paper's bricks: short ones 5 cm tall, tall ones 10 cm (metres, as the graph stores them).
BRICKS = {"red": 0.05, "green": 0.05, "blue": 0.05, "yellow": 0.10, "orange": 0.10, "purple": 0.10}


@pytest.fixture(scope="session")
def encoder() -> SentenceEncoder:
    return load_encoder()


@pytest.fixture(scope="session")
def translator(encoder: SentenceEncoder, tmp_path_factory: pytest.TempPathFactory) -> EmbeddingTranslator:
    return EmbeddingTranslator(encoder, cache_dir=tmp_path_factory.mktemp("nl-cache"))


@pytest.fixture
def default_is_shared(translator: EmbeddingTranslator, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Session.translate and say use the process-wide translator: make it the test run's one."""
    monkeypatch.setattr(nl, "_default", translator)
    yield


def custom_skill(name: str, *roles: str) -> SkillRecord:
    return SkillRecord(
        name, SkillKind.CUSTOM, f"do_skill_from_library({name!r}, {{...}})", params={}, roles=tuple(roles)
    )


def scene(held: str | None = None, last: tuple[str, ...] = (), skills: tuple[SkillRecord, ...] = ()) -> Vocabulary:
    objects = tuple(ObjectRecord(n, n, (0.04, 0.04, h)) for n, h in BRICKS.items())
    saved = skills or (custom_skill("AlignBrick", "yellow", "red"),)
    return Vocabulary(objects=objects, skills=(*BUILT_IN_SKILLS, *saved), last_objects=last, held=held)


def tray_cell(held: str | None = None) -> Vocabulary:
    """A cell of several shapes: a tray (a fixture with places), two short pucks, a tall cylinder, a box."""
    objects = (
        ObjectRecord(
            "tray", "gray", (0.30, 0.20, 0.02), fixed=True, places=(("slot1", (-0.1, 0, 0.01)), ("slot2", (0, 0, 0.01)))
        ),
        ObjectRecord("puck_red", "red", (0.04, 0.04, 0.03), shape="cylinder"),
        ObjectRecord("puck_blue", "blue", (0.04, 0.04, 0.03), shape="cylinder"),
        ObjectRecord("column", "green", (0.04, 0.04, 0.10), shape="cylinder"),
        ObjectRecord("crate", "yellow", (0.05, 0.05, 0.05)),
    )
    return Vocabulary(objects=objects, skills=BUILT_IN_SKILLS, held=held)
