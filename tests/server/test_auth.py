"""The token: made once with mode 0600, asked of every request, refusals logged."""

from __future__ import annotations

import json
import logging
import os
import stat
from pathlib import Path

import httpx
import pytest
import websockets.sync.client
from websockets.exceptions import InvalidStatus

from instructo.errors import ValidationError
from instructo.server.auth import TOKEN_FILE, load_or_create_token

from .running import ThreadService


def test_a_token_is_made_once_and_kept_readable_only_by_its_owner(tmp_path: Path):
    token, created = load_or_create_token(tmp_path)
    assert created and len(token) >= 40
    path = tmp_path / TOKEN_FILE
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert load_or_create_token(tmp_path) == (token, False)  # the next start reuses it
    assert load_or_create_token(tmp_path, "given-token-0123456789") == ("given-token-0123456789", False)
    assert path.read_text().strip() == token  # a given token is not stored


def test_a_token_file_others_may_read_is_refused(tmp_path: Path):
    load_or_create_token(tmp_path)
    os.chmod(tmp_path / TOKEN_FILE, 0o644)
    with pytest.raises(ValidationError, match="may be read by other users \\(mode 0644\\)"):
        load_or_create_token(tmp_path)


def test_a_short_token_is_refused(tmp_path: Path):
    with pytest.raises(ValidationError, match="at least 16 printable characters"):
        load_or_create_token(tmp_path, "secret")


@pytest.mark.parametrize("path", ["/api/info", "/api/tasks", "/openapi.json", "/static/app.js", "/api/tasks/1/frame"])
def test_every_request_without_the_right_token_gets_401_and_is_logged(
    fake_service: ThreadService, path: str, caplog: pytest.LogCaptureFixture
):
    with caplog.at_level(logging.WARNING, logger="instructo.server"):
        missing = httpx.get(fake_service.url + path)
        wrong = httpx.get(fake_service.url + path, headers={"Authorization": "Bearer not-the-token-at-all"})
        wrong_query = httpx.get(fake_service.url + path, params={"token": "not-the-token-at-all"})
    for response in (missing, wrong, wrong_query):
        assert response.status_code == 401
        assert response.headers["www-authenticate"].startswith("Bearer")
        assert response.json()["error"] == "Unauthorized"
    assert "no token" in missing.json()["message"] and "wrong token" in wrong.json()["message"]
    refusals = [r.getMessage() for r in caplog.records if r.getMessage().startswith("refused")]
    assert len(refusals) == 3 and all(f"GET {path} from 127.0.0.1:" in r for r in refusals)
    assert not any("not-the-token" in r for r in refusals)  # a wrong token is not written to the log


def test_instructions_need_the_token_too(fake_service: ThreadService):
    before = fake_service.session.local.store.count_tasks()
    response = httpx.post(fake_service.url + "/api/commands/move_hand", json={})
    assert response.status_code == 401 and fake_service.session.local.store.count_tasks() == before


def test_the_page_asks_for_the_token_then_keeps_it_in_a_cookie(fake_service: ThreadService):
    with httpx.Client(base_url=fake_service.url) as browser:
        asked = browser.get("/", headers={"Accept": "text/html"})
        assert asked.status_code == 401 and '<input id="token" name="token"' in asked.text
        login = browser.get("/", params={"token": fake_service.token})
        assert login.status_code == 303 and login.headers["location"] == "/"
        assert "HttpOnly" in login.headers["set-cookie"] and "SameSite=Strict" in login.headers["set-cookie"]
        page = browser.get("/")
        assert page.status_code == 200 and "<title>instructo</title>" in page.text
        assert browser.get("/api/info").status_code == 200
        origin = {"Origin": fake_service.url}
        assert browser.post("/api/commands/move_hand", json={}, headers=origin).status_code == 200
        elsewhere = browser.post("/api/commands/move_hand", json={}, headers={"Origin": "http://evil.example"})
        assert elsewhere.status_code == 403  # another site in the same browser cannot drive the robot


def test_the_stream_needs_the_token(fake_service: ThreadService):
    ws_url = fake_service.url.replace("http", "ws") + "/api/stream"
    with pytest.raises(InvalidStatus) as refused:
        websockets.sync.client.connect(ws_url, open_timeout=5)
    assert refused.value.response.status_code == 401
    with websockets.sync.client.connect(f"{ws_url}?token={fake_service.token}", open_timeout=5) as ws:
        assert json.loads(ws.recv(timeout=5))["type"] == "hello"
