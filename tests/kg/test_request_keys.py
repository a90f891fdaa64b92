"""Request keys on a real graph: a binding holds for its ttl, then the key binds anew."""

from __future__ import annotations

import pytest

from instructo.errors import ValidationError
from instructo.kg import GraphStore
from instructo.kg.request_keys import DEFAULT_KEY_TTL, KeyBinding


def keys(store: GraphStore) -> list[str]:
    return sorted(row[0] for row in store.cypher("MATCH (r:RequestKey) RETURN r.key").rows)


def test_a_fresh_key_stays_bound_to_its_first_request(store: GraphStore):
    first = store.request_keys.claim("k", "fp-1", "POST /a", now=1000.0)
    assert first == KeyBinding("fp-1", "POST /a", 1000.0)
    assert store.request_keys.claim("k", "fp-2", "POST /b", ttl=10, now=1010.0) == first  # 10 s old: still bound


def test_an_expired_key_binds_the_next_request_and_is_fresh_again(store: GraphStore):
    store.request_keys.claim("k", "fp-1", "POST /a", ttl=10, now=1000.0)
    again = store.request_keys.claim("k", "fp-2", "POST /b", ttl=10, now=1010.5)  # expired: no longer dedups
    assert again == KeyBinding("fp-2", "POST /b", 1010.5)
    assert store.request_keys.claim("k", "fp-3", "POST /c", ttl=10, now=1011.0) == again  # the new binding holds
    assert keys(store) == ["k"]


def test_expired_keys_are_deleted_by_the_next_claim_of_any_key(store: GraphStore):
    store.request_keys.claim("old", "fp", "POST /a", now=1000.0)
    store.request_keys.claim("recent", "fp", "POST /a", now=1000.0 + DEFAULT_KEY_TTL - 1)
    assert keys(store) == ["old", "recent"]
    store.request_keys.claim("new", "fp", "POST /a", now=1000.0 + DEFAULT_KEY_TTL + 1)  # the default ttl: 24 h
    assert keys(store) == ["new", "recent"]


@pytest.mark.parametrize("ttl", [0, -1, float("inf"), float("nan"), True])
def test_a_ttl_must_be_a_positive_number_of_seconds(store: GraphStore, ttl: float):
    with pytest.raises(ValidationError, match="positive number of seconds"):
        store.request_keys.claim("k", "fp", "POST /a", ttl=ttl)
    assert keys(store) == []
