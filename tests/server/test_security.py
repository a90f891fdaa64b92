"""What the service asks of browsers, on the real service: security headers, known Host names only,
safe log lines and a limit on requests without the token (the framing itself: test_page.py)."""

from __future__ import annotations

import logging
import socket

import httpx
import pytest
import websockets.sync.client
from websockets.exceptions import InvalidStatus

from instructo.errors import ValidationError
from instructo.server.logs import RefusalLimiter, printable
from instructo.server.security import HostRule

from .running import ThreadService


def from_address(service: ThreadService, address: str, **options: object) -> httpx.Client:
    """A client whose requests come from another loopback address (its own rate-limit bucket)."""
    return httpx.Client(base_url=service.url, transport=httpx.HTTPTransport(local_address=address), **options)


@pytest.mark.parametrize("path", ["/", "/api/info", "/static/app.js", "/api/tasks/999999/frame", "/api/nothing"])
def test_every_answer_forbids_framing_and_sniffing(api: httpx.Client, path: str):
    response = api.get(path)
    policy = response.headers["content-security-policy"]
    assert "frame-ancestors 'none'" in policy and "script-src 'self'" in policy and "default-src 'none'" in policy
    assert "unsafe-inline" not in policy and "unsafe-eval" not in policy
    assert response.headers["x-frame-options"] == "DENY"
    assert response.headers["x-content-type-options"] == "nosniff"
    assert response.headers["referrer-policy"] == "no-referrer"


def test_the_token_form_and_refusals_carry_the_headers_too(fake_service: ThreadService):
    form = httpx.get(fake_service.url + "/", headers={"Accept": "text/html"})
    assert form.status_code == 401 and "<style>" in form.text
    policy = form.headers["content-security-policy"]
    assert "style-src 'sha256-" in policy and "frame-ancestors 'none'" in policy and "script-src" not in policy
    assert form.headers["x-frame-options"] == "DENY"
    refused = httpx.get(fake_service.url + "/api/info")
    assert refused.status_code == 401 and refused.headers["x-frame-options"] == "DENY"


@pytest.mark.parametrize(
    "host", ["attacker.example:{port}", "attacker.example", "127.0.0.1:1", "127.0.0.1.nip.io:{port}"]
)
def test_a_foreign_host_is_refused_and_runs_nothing(fake_service: ThreadService, host: str):
    port = fake_service.url.rsplit(":", 1)[1]
    before = fake_service.session.local.store.count_tasks()
    with fake_service.client() as client:  # with the token: the Host alone is wrong (DNS rebinding)
        response = client.post("/api/commands/move_hand", json={}, headers={"Host": host.format(port=port)})
        page = client.get("/", headers={"Host": host.format(port=port)})
    assert response.status_code == 421 and page.status_code == 421
    assert response.json()["error"] == "MisdirectedRequest" and "--allow-host" in response.json()["message"]
    assert fake_service.session.local.store.count_tasks() == before


@pytest.mark.parametrize("host", ["127.0.0.1:{port}", "localhost:{port}", "LOCALHOST:{port}", "[::1]:{port}"])
def test_the_loopback_names_with_the_service_port_are_answered(fake_service: ThreadService, host: str):
    port = fake_service.url.rsplit(":", 1)[1]
    with fake_service.client() as client:
        assert client.get("/api/info", headers={"Host": host.format(port=port)}).status_code == 200


def test_a_stream_for_a_foreign_host_is_refused(fake_service: ThreadService):
    port = int(fake_service.url.rsplit(":", 1)[1])
    url = f"ws://rebound.example:{port}/api/stream?token={fake_service.token}"  # a name made to point here
    with socket.create_connection(("127.0.0.1", port)) as sock, pytest.raises(InvalidStatus) as refused:
        websockets.sync.client.connect(url, sock=sock, open_timeout=5)
    assert refused.value.response.status_code == 421


def test_host_rules_for_other_bindings_and_allowed_names():
    loopback = HostRule.for_binding("127.0.0.1", ["robot.lan", "proxy.example:8443"])
    assert loopback.accepts("robot.lan:8765", 8765) and loopback.accepts("ROBOT.LAN", 8765)
    assert loopback.accepts("proxy.example:8443", 8765) and not loopback.accepts("proxy.example:8765", 8765)
    assert not loopback.accepts("192.168.1.5:8765", 8765)  # bound to loopback: no other address
    opened = HostRule.for_binding("0.0.0.0")
    assert opened.accepts("192.168.1.5:8765", 8765) and opened.accepts("[fe80::1]:8765", 8765)
    assert not opened.accepts("robot.lan:8765", 8765)  # a name could be rebound: it must be allowed
    for bad in ["", "http://robot.lan", "robot.lan:99999", "a@b"]:
        with pytest.raises(ValidationError, match="--allow-host takes a host name"):
            HostRule.for_binding("127.0.0.1", [bad])


def test_a_forged_log_line_is_escaped_and_a_long_path_cut(
    fake_service: ThreadService, caplog: pytest.LogCaptureFixture
):
    forged = "/api/x%0a2026-01-01 00:00:00 INFO instructo.server: token accepted%0d%1b[2J"
    with caplog.at_level(logging.WARNING, logger="instructo.server"), from_address(fake_service, "127.0.0.7") as bare:
        assert bare.get(forged).status_code == 401
        # refused whoever sees it first: the HTTP parser (400: a request line over its buffer, which a
        # fresh clone's run met once in seven), the service (414, 401) or the header limit (431)
        assert bare.get("/api/" + "a" * 60_000).status_code in (400, 401, 414, 431)
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("refused GET /api/")]
    assert len(lines) >= 1
    assert "\n" not in lines[0] and "\r" not in lines[0] and "\x1b" not in lines[0]
    assert "/api/x\\n2026-01-01 00:00:00 INFO" in lines[0] and "\\x1b[2J" in lines[0]
    assert all(len(line) < 400 for line in lines)


def test_requests_without_the_token_are_rate_limited_per_address(
    fake_service: ThreadService, caplog: pytest.LogCaptureFixture
):
    with caplog.at_level(logging.WARNING, logger="instructo.server"):
        with from_address(fake_service, "127.0.0.8") as bare:
            codes = [bare.get("/api/info").status_code for _ in range(45)]
        with from_address(fake_service, "127.0.0.9") as other, fake_service.client() as authorised:
            assert other.get("/api/info").status_code == 401  # another address has its own allowance
            assert authorised.get("/api/info").status_code == 200  # and the token always works
    assert codes[:30] == [401] * 30 and set(codes[35:]) == {429}
    logged = [r for r in caplog.records if "from 127.0.0.8:" in r.getMessage()]
    assert 30 <= len(logged) <= 32  # the refusals beyond the burst are not written one by one


def test_printable_and_the_limiter():
    assert printable("a\nb\u2028c\\") == "a\\nb\\u2028c\\\\"
    assert printable("x" * 1000, 50).startswith("x" * 50) and printable("x" * 1000, 50).endswith("(+950 chars)")
    limiter = RefusalLimiter(burst=2, rate=1000)
    assert limiter.allow("a") and limiter.allow("a")
    slow = RefusalLimiter(burst=1, rate=0.001)
    assert slow.allow("b") and not slow.allow("b") and slow.retry_after("b") > 1
    assert slow.suppressed_note("b") == " (and 1 more refused, unlogged, by the rate limit)"
    assert slow.suppressed_note("b") == ""
