"""Idempotency keys on the real service and graph: one client's, and bound to one request."""

from __future__ import annotations

import time
import uuid

import httpx
import pytest

from instructo.api.session import Session
from instructo.errors import ValidationError
from instructo.server.idempotency import TTL_ENV, key_ttl

from .running import ThreadService


def other_client(service: ThreadService, address: str) -> httpx.Client:
    """The same token from another machine (another loopback address here)."""
    return httpx.Client(
        base_url=service.url,
        headers={"Authorization": f"Bearer {service.token}"},
        transport=httpx.HTTPTransport(local_address=address),
        timeout=30,
    )


def count(api: httpx.Client) -> int:
    return len(api.get("/api/tasks", params={"n": 1000}).json())


def test_a_retry_with_the_same_key_and_request_gets_the_first_task(api: httpx.Client):
    key = {"Idempotency-Key": uuid.uuid4().hex}
    first = api.post("/api/commands/move_hand", json={"translation": [0, 0, 1], "orientation": [0, 0, 0]}, headers=key)
    before = count(api)
    again = api.post(  # the same data: spacing and key order do not make it another request
        "/api/commands/move_hand",
        content=b'{ "orientation": [0, 0, 0],\n "translation": [0, 0, 1] }',
        headers={**key, "Content-Type": "application/json"},
        params={"wait": 10},
    )
    assert first.status_code == again.status_code == 200
    assert again.json()["seq"] == first.json()["seq"] and again.json()["status"] == "succeeded"
    assert count(api) == before


def test_a_key_reused_for_another_request_is_refused_and_writes_nothing(api: httpx.Client):
    key = {"Idempotency-Key": uuid.uuid4().hex}
    first = api.post("/api/commands/move_hand", json={"translation": [0, 0, 1]}, headers=key, params={"wait": 10})
    assert first.status_code == 200
    before = count(api)
    for path, body in [
        ("/api/commands/move_hand", {"translation": [0, 0, 2]}),  # another body
        ("/api/commands/pickup_brick", {"obj": "red"}),  # another command
        ("/api/execute", {"text": "move_hand(translation=[0, 0, 1])"}),
    ]:
        refused = api.post(path, json=body, headers=key)
        assert refused.status_code == 409, refused.text
        assert refused.json()["error"] == "Conflict"
        assert "first used for another request (POST /api/commands/move_hand" in refused.json()["message"]
        assert "send a new key with a new request" in refused.json()["message"]
    assert count(api) == before


def test_keys_are_each_clients_own(fake_service: ThreadService, api: httpx.Client):
    key = {"Idempotency-Key": "retry-1"}  # a key two clients may well both choose
    mine = api.post("/api/commands/move_hand", json={"translation": [0, 0, 1]}, headers=key, params={"wait": 10})
    with other_client(fake_service, "127.0.0.21") as theirs:
        same = theirs.post("/api/commands/move_hand", json={"translation": [0, 0, 1]}, headers=key)
        other = theirs.post(
            "/api/commands/move_hand", json={"translation": [0, 0, 3]}, headers={"Idempotency-Key": "x"}
        )
    assert mine.status_code == same.status_code == other.status_code == 200
    assert same.json()["seq"] != mine.json()["seq"]  # their own task, not mine
    assert same.json()["signature"] == "move_hand(translation=[0, 0, 1])"
    api.get(f"/api/tasks/{other.json()['seq']}", params={"wait": 10})


def test_a_key_stays_bound_after_a_restart_of_the_service(fake_session: Session, api: httpx.Client):
    key = {"Idempotency-Key": uuid.uuid4().hex}
    first = api.post("/api/commands/move_hand", json={"translation": [0, 0, 1]}, headers=key, params={"wait": 10})
    with ThreadService(fake_session) as restarted, restarted.client() as client:  # a new service, the same graph
        assert (
            client.post("/api/commands/move_hand", json={"translation": [0, 0, 1]}, headers=key).json()["seq"]
            == (first.json()["seq"])
        )
        assert client.post("/api/commands/move_hand", json={"translation": [0, 0, 9]}, headers=key).status_code == 409


def test_text_instructions_with_a_key_are_queued_once(api: httpx.Client):
    key = {"Idempotency-Key": uuid.uuid4().hex}
    text = {"text": "move_hand(translation=[0, 0, 1]); move_hand(translation=[0, 0, -1])"}
    first = api.post("/api/execute", json=text, headers=key, params={"wait": 10}).json()["results"]
    before = count(api)
    again = api.post("/api/execute", json=text, headers=key).json()["results"]
    assert [r["task"]["seq"] for r in again] == [r["task"]["seq"] for r in first]
    assert count(api) == before


def test_a_key_expires_after_its_ttl_and_then_stands_for_a_new_request(
    fake_session: Session, monkeypatch: pytest.MonkeyPatch
):
    monkeypatch.setenv(TTL_ENV, "1")
    key, move = {"Idempotency-Key": uuid.uuid4().hex}, {"translation": [0, 0, 1]}
    with ThreadService(fake_session) as service, service.client() as client:
        first = client.post("/api/commands/move_hand", json=move, headers=key).json()["seq"]
        assert client.post("/api/commands/move_hand", json=move, headers=key).json()["seq"] == first  # fresh
        time.sleep(1.2)
        again = client.post("/api/commands/move_hand", json=move, headers=key, params={"wait": 10}).json()["seq"]
        assert again != first  # expired: no longer dedups, a new task
        assert client.post("/api/commands/move_hand", json=move, headers=key).json()["seq"] == again
        other = client.post("/api/commands/move_hand", json={"translation": [0, 0, 2]}, headers=key)
        assert other.status_code == 409  # bound to its new request


def test_the_ttl_comes_from_the_environment_else_24_hours():
    assert key_ttl({}) == 24 * 3600
    assert key_ttl({TTL_ENV: " 90 "}) == 90
    for wrong in ("0", "-5", "soon", "inf"):
        with pytest.raises(ValidationError, match=TTL_ENV):
            key_ttl({TTL_ENV: wrong})
