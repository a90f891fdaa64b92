from __future__ import annotations

import pytest

from instructo.nl.clauses import split_clauses


@pytest.mark.parametrize(
    ("text", "clauses"),
    [
        ("pick up the red brick and put it on the blue one", ["pick up the red brick", "put it on the blue one"]),
        ("move 5 cm up and 2 cm left", ["move 5 cm up and 2 cm left"]),
        ("grab it, lift it 3 cm and drop it", ["grab it", "lift it 3 cm", "drop it"]),
        ("go up 2 cm then turn 90 degrees", ["go up 2 cm", "turn 90 degrees"]),
        ("Pick the red one. Drop it!", ["Pick the red one", "Drop it"]),
        ("move 0.5 m forward", ["move 0.5 m forward"]),
        ("please, now stop", ["stop"]),
        ("and then", []),
    ],
)
def test_clauses(text: str, clauses: list[str]):
    assert split_clauses(text) == clauses
