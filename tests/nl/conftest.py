"""One sentence encoder for the whole test run (loading it takes a fraction of a second, once)."""

from __future__ import annotations

import pytest

from instructo.nl.encoder import SentenceEncoder, load_encoder


@pytest.fixture(scope="session")
def encoder() -> SentenceEncoder:
    return load_encoder()
