"""The instruction endpoints on the real graph (a kinematic fake robot keeps them fast; the same
service on the Drake twin: test_service.py, test_page.py)."""

from __future__ import annotations

import uuid

import httpx

from ..fakes import FakeRobot


def test_a_command_queues_its_task_and_answers_at_once(api: httpx.Client, fake_robot: FakeRobot):
    fake_robot.ticks = 10**9  # goals that never finish by themselves
    queued = api.post("/api/commands/move_hand", json={"translation": [0, 0, 5]})
    assert queued.status_code == 200, queued.text
    task = queued.json()
    assert task["status"] in ("queued", "running") and task["signature"].startswith("move_hand(")
    stopped = api.post("/api/commands/stop", params={"wait": 10}).json()
    assert stopped["status"] == "succeeded" and f"#{task['seq']}" in stopped["reason"]
    assert api.get(f"/api/tasks/{task['seq']}").json()["status"] == "stopped"


def test_wait_returns_the_finished_task_with_its_frame(api: httpx.Client, fake_robot: FakeRobot):
    done = api.post("/api/commands/pickup_brick", params={"wait": 10}, json={"obj": "red", "offset": 3}).json()
    assert done["status"] == "succeeded", done
    assert done["signature"] == "pickup_brick('red', offset=3)"
    assert [s["name"] for s in done["steps"]][-1] == "Move up"
    frame = api.get(done["frame_url"])
    assert frame.status_code == 200 and frame.headers["content-type"] == "image/png"
    assert frame.content.startswith(b"\x89PNG")
    latest = api.get("/api/frame")
    assert latest.status_code == 200 and int(latest.headers["x-task-seq"]) >= done["seq"]
    api.post("/api/commands/drop_brick", params={"wait": 10}, json={})


def test_a_wrong_instruction_gets_a_400_naming_what_is_allowed_and_writes_nothing(api: httpx.Client):
    before = len(api.get("/api/tasks", params={"n": 1000}).json())
    for body, message in [
        ({"obj": "pink"}, "unknown object 'pink'; known: blue, red, yellow"),
        ({"obj": "red", "offset": 99}, "offset must be from 0 to 30 cm, got 99"),
        ({"obj": "red", "speed": 2}, "pickup_brick has no argument 'speed'; its arguments: obj, offset"),
        ({"obj": ["red"]}, "object must be an object's name or color as a string"),
    ]:
        response = api.post("/api/commands/pickup_brick", json=body)
        assert response.status_code == 400, response.text
        assert response.json() == {"error": "ValidationError", "message": response.json()["message"]}
        assert message in response.json()["message"]
    assert (
        api.post(
            "/api/commands/pickup_brick", content=b"[1, 2]", headers={"content-type": "application/json"}
        ).status_code
        == 422
    )
    assert (
        api.post(
            "/api/commands/pickup_brick", content=b"{not json", headers={"content-type": "application/json"}
        ).status_code
        == 422
    )
    assert len(api.get("/api/tasks", params={"n": 1000}).json()) == before


def test_a_retry_with_the_same_idempotency_key_makes_no_second_task(api: httpx.Client):
    key = uuid.uuid4().hex
    first = api.post("/api/commands/move_hand", json={}, headers={"Idempotency-Key": key}, params={"wait": 10}).json()
    again = api.post("/api/commands/move_hand", json={}, headers={"Idempotency-Key": key}).json()
    assert again["seq"] == first["seq"] and again["status"] == "succeeded"
    history = api.get("/api/tasks", params={"n": 5}).json()
    assert [t["seq"] for t in history].count(first["seq"]) == 1 and history[-1]["seq"] == first["seq"]


def test_text_instructions_are_parsed_and_queued_in_order(api: httpx.Client):
    text = "move_hand(translation=[0, 0, 5])\nmove_hand(translation=[0, 0, -5]); show_last_n_tasks(2); state()"
    results = api.post("/api/execute", params={"wait": 10}, json={"text": text}).json()["results"]
    assert [r["kind"] for r in results] == ["task", "task", "table", "state"]
    first, second = results[0]["task"], results[1]["task"]
    assert second["seq"] == first["seq"] + 1 and second["status"] == "succeeded"
    assert first["finished"] <= second["started"]  # run in the order the graph received them
    assert [row["seq"] for row in results[2]["table"]["rows"]] == [first["seq"], second["seq"]]
    assert set(results[3]["state"]) == {"robot", "objects"}


def test_text_is_never_executed_and_refusals_say_what_is_allowed(api: httpx.Client):
    before = api.get("/api/tasks", params={"n": 1}).json()
    for text in ["import os", "__import__('os').system('true')", "pickup_brick(open('/etc/passwd').read())"]:
        response = api.post("/api/execute", json={"text": text})
        assert response.status_code == 400
        assert "allowed: pickup_brick(obj, offset), drop_brick(" in response.json()["message"]
    assert api.get("/api/tasks", params={"n": 1}).json() == before


def test_text_instructions_are_all_or_nothing(api: httpx.Client):
    before = api.get("/api/tasks", params={"n": 1}).json()
    for text, refused in [
        ("move_hand(translation=[0, 0, 1]); pickup_brick('pink')", "instruction 2 of 2, pickup_brick('pink')"),
        ("move_hand(); drop_brick(offset=99); stop()", "instruction 2 of 3, drop_brick(offset=99)"),
        ("show_last_n_tasks(1); do_skill_from_library('NoSuchSkill')", "instruction 2 of 2"),
        ("move_by_object('red'); move_hand(translation=[0, 0, 500])", "each translation value must be from -100"),
    ]:
        response = api.post("/api/execute", json={"text": text})
        assert response.status_code == 400, response.text
        error = response.json()
        assert refused in error["message"] and error["message"].endswith("(nothing was queued)")
        assert error.get("queued", []) == []
    assert api.get("/api/tasks", params={"n": 1}).json() == before  # not even the first call was written


def test_a_sequence_becomes_a_skill_and_runs_on_other_objects(api: httpx.Client):
    name = f"Lift{uuid.uuid4().hex[:6]}"
    api.post("/api/commands/move_by_object", params={"wait": 10}, json={"obj": "yellow", "translation": [0, 0, 8]})
    saved = api.post("/api/commands/save_last_n_tasks", json={"name": name, "n": 1})
    assert saved.status_code == 200 and saved.json()["status"] == "succeeded"
    skills = api.get("/api/skills").json()
    assert name in [row["name"] for row in skills["rows"]] and "signature" in skills["columns"]
    run = api.post(
        "/api/commands/do_skill_from_library", params={"wait": 10}, json={"name": name, "mapping": {"yellow": "blue"}}
    ).json()
    assert run["status"] == "succeeded" and run["objects"] == [["yellow", "blue"]]
    again = api.post("/api/commands/save_last_n_tasks", json={"name": name, "n": 1})
    assert again.status_code == 400 and "already has a skill named" in again.json()["message"]


def test_undo_and_show_last_n_tasks(api: httpx.Client):
    api.post("/api/commands/move_hand", params={"wait": 10}, json={"translation": [0, 0, 3]})
    undone = api.post("/api/commands/undo", params={"wait": 10}).json()
    assert undone["status"] == "succeeded" and undone["reason"].startswith("restored the scene to before task")
    table = api.post("/api/commands/show_last_n_tasks", json={"n": 2}).json()
    assert table["columns"][:4] == ["seq", "time", "session", "signature"] and len(table["rows"]) == 2


def test_the_session_header_says_whose_task_it_is(api: httpx.Client):
    alice, bob = {"X-Instructo-Session": "alice-1"}, {"X-Instructo-Session": "bob-2"}
    mine = api.post("/api/commands/move_hand", params={"wait": 10}, json={"translation": [0, 0, 2]}, headers=alice)
    assert mine.json()["session"] == "alice-1" and mine.json()["undone_by"] is None
    api.post("/api/commands/move_hand", params={"wait": 10}, json={"translation": [0, 0, -2]}, headers=bob)
    table = api.post("/api/commands/show_last_n_tasks", json={"n": 5, "mine": True}, headers=alice).json()
    assert [r["seq"] for r in table["rows"]] == [mine.json()["seq"]]
    everyone = api.post("/api/commands/show_last_n_tasks", json={"n": 2}, headers=alice).json()
    assert [r["session"] for r in everyone["rows"]] == ["bob-2", "you"]  # his move, then her first show
    before = len(api.get("/api/tasks", params={"n": 1000}).json())
    bad = api.post("/api/commands/move_hand", json={}, headers={"X-Instructo-Session": "no spaces please"})
    assert bad.status_code == 422 and "X-Instructo-Session" in bad.text
    assert len(api.get("/api/tasks", params={"n": 1000}).json()) == before


def test_a_body_that_is_not_a_json_object_gets_422_in_words(api: httpx.Client):
    before = len(api.get("/api/tasks", params={"n": 1000}).json())
    for content, content_type in [
        (b"{not json", "application/json"),
        (b"[1, 2]", "application/json"),
        (b'"move"', "application/json"),
        (b"\xff\xfe", "application/json"),
        (b"obj=red", "application/x-www-form-urlencoded"),
        (b'{"obj": "red"}', "text/plain"),
        (b"", "application/json"),
        (b"[" * 5000 + b"]" * 5000, "application/json"),
    ]:
        for path in ("/api/commands/pickup_brick", "/api/execute", "/api/translate"):
            response = api.post(path, content=content, headers={"content-type": content_type})
            assert response.status_code == 422, (path, content[:20], content_type, response.status_code, response.text)
            assert response.json()["error"] == "ValidationError" and response.json()["message"]
    assert len(api.get("/api/tasks", params={"n": 1000}).json()) == before
