"""The endpoints that look, and the OpenAPI document (fake robot; the twin: test_service.py)."""

from __future__ import annotations

import httpx

from instructo.api.commands import COMMANDS


def test_info_names_the_robot_the_graph_and_every_command(api: httpx.Client):
    info = api.get("/api/info").json()
    assert info["agent"] == "panda" and info["robot"] == "FakeRobot" and info["controller"] is True
    assert [c["name"] for c in info["commands"]] == list(COMMANDS)
    pickup = info["commands"][0]
    assert pickup["signature"] == "pickup_brick(obj, offset=3)" and pickup["doc"].startswith("Pick up a brick")


def test_history_context_and_missing_tasks(api: httpx.Client):
    done = api.post("/api/commands/pickup_brick", params={"wait": 10}, json={"obj": "blue"}).json()
    history = api.get("/api/tasks", params={"n": 3}).json()
    assert history[-1]["seq"] == done["seq"] and len(history) <= 3
    assert [t["seq"] for t in history] == sorted(t["seq"] for t in history)  # oldest first
    context = api.get(f"/api/tasks/{done['seq']}/context").json()
    assert context["skill"]["name"] == "pickup_brick" and context["agent"] == "panda"
    assert [(o["role"], o["name"]) for o in context["objects"]] == [("target", "blue")]
    assert "agent_latest" in context  # the fake robot writes no observations; the twin does (test_service.py)
    missing = api.get("/api/tasks/999999")
    assert missing.status_code == 404 and missing.json() == {"error": "NotFound", "message": "no task #999999"}
    assert api.get("/api/tasks/0").status_code == 422
    assert api.get(f"/api/tasks/{done['seq']}/frame").status_code == 200
    api.post("/api/commands/drop_brick", params={"wait": 10}, json={})


def test_scene_state_and_the_behaviour_tree(api: httpx.Client):
    state = api.get("/api/state").json()
    assert set(state["objects"]) == {"red", "blue", "yellow"} and len(state["robot"]["tip_translation"]) == 3
    tree = api.get("/api/tree").json()
    assert tree["ascii"].startswith("[o] Task controller") and tree["dot"].startswith("digraph")
    assert tree["nodes"]["name"] == "Task controller" and tree["nodes"]["children"][0]["name"] == "Chooser"
    assert tree["alive"] is True


def test_the_openapi_document_describes_every_instruction(api: httpx.Client):
    document = api.get("/openapi.json").json()
    assert document["openapi"].startswith("3.") and document["info"]["title"] == "instructo"
    paths = document["paths"]
    for name, spec in COMMANDS.items():
        operation = paths[f"/api/commands/{name}"]["post"]
        assert operation["description"], name
        assert {"200", "400", "401", "422"} <= set(operation["responses"]), name
        body = operation["requestBody"]["content"]["application/json"]["schema"]
        assert body == spec.body_schema() and body["additionalProperties"] is False, name
    schema = paths["/api/commands/pickup_brick"]["post"]["requestBody"]["content"]["application/json"]["schema"]
    assert schema["properties"]["obj"]["type"] == "string" and schema["required"] == ["obj"]
    assert schema["properties"]["offset"] == {
        "type": "number",
        "minimum": 0.0,
        "maximum": 30.0,
        "default": 3,
        **_desc(schema, "offset"),
    }
    for path in [
        "/api/execute",
        "/api/tasks",
        "/api/tasks/{seq}",
        "/api/tasks/{seq}/context",
        "/api/tasks/{seq}/frame",
        "/api/frame",
        "/api/skills",
        "/api/state",
        "/api/tree",
        "/api/info",
    ]:
        assert path in paths, path
    assert "/docs" not in paths and api.get("/docs").status_code == 404


def _desc(schema: dict, name: str) -> dict:
    return {"description": schema["properties"][name]["description"]}
