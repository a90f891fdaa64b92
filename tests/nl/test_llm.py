"""The endpoint translator: its schema and answers as data, and a real OpenAI-compatible server
where one can run here (llama-cpp-python's, serving the SmolLM2 GGUF); skipped otherwise."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator

import pytest

from instructo.api.commands import COMMANDS
from instructo.nl import check_calls
from instructo.nl.encoder import ModelUnavailableError
from instructo.nl.llm import EndpointTranslator, answer_schema, calls_from_answer, describe, system_prompt
from instructo.nl.local import gguf_path

from .conftest import scene
from .llama import llama_runs


def test_the_prompt_lists_every_command_as_the_table_declares_it():
    prompt = system_prompt()
    listed = [line[2:].split(":")[0] for line in prompt.splitlines() if line.startswith("- ")]
    assert listed == [spec.shown_signature() for spec in COMMANDS.values()]
    for spec in COMMANDS.values():
        assert f"- {spec.shown_signature()}: {spec.summary}" in prompt


def test_the_schema_allows_only_the_commands_and_the_graphs_names():
    schema = answer_schema(scene())
    options = schema["properties"]["calls"]["items"]["anyOf"]
    commands = [o["properties"]["command"]["enum"][0] for o in options]
    assert set(commands) == {
        "pickup_brick",
        "drop_brick",
        "move_hand",
        "move_by_object",
        "grasp",
        "release",
        "locate",
        "do_skill_from_library",
        "save_last_n_tasks",
        "forget_skill",
        "show_last_n_tasks",
        "achieve",
        "stop",
        "undo",
        "pause",
        "resume",
        "step",
        "break_before",
        "clear_breaks",
        "skills",
        "state",
        "facts",
        "recording",
    }
    assert set(commands) == set(COMMANDS)  # every command of the table, and only those
    pickup = options[commands.index("pickup_brick")]
    assert pickup["properties"]["obj"]["enum"] == ["blue", "green", "orange", "purple", "red", "yellow"]
    assert all(o["additionalProperties"] is False for o in options)
    skill = options[commands.index("do_skill_from_library")]
    assert skill["properties"]["name"]["enum"] == ["AlignBrick"]
    assert "AlignBrick (roles yellow, red)" in describe(scene())


def test_answers_become_calls_that_are_then_checked():
    answer = {
        "calls": [
            {"command": "pickup_brick", "obj": "red", "offset": 3},
            {"command": "move_by_object", "obj": "blue", "translation": [0, 0, 8]},
            {"command": "drop_brick", "orientation": [0, 0, 0], "offset": 3},
            {"command": "do_skill_from_library", "name": "AlignBrick", "mapping": [["yellow", "orange"]]},
        ],
        "reason": "",
    }
    calls = calls_from_answer(answer)
    assert calls[1] == "move_by_object('blue', translation=[0, 0, 8])"
    assert check_calls(calls, scene())[3] == "do_skill_from_library('AlignBrick', {'yellow': 'orange'})"
    with pytest.raises(ValueError, match="unknown command"):
        calls_from_answer({"calls": [{"command": "__import__"}]})
    with pytest.raises(ValueError, match='list "calls"'):
        calls_from_answer(["pickup_brick"])


def test_no_endpoint_is_a_clear_error(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.delenv("INSTRUCTO_LLM_URL", raising=False)
    with pytest.raises(ModelUnavailableError, match="set INSTRUCTO_LLM_URL"):
        EndpointTranslator()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def endpoint() -> Iterator[str]:
    """INSTRUCTO_LLM_URL if set; else a llama-cpp-python server on loopback, if it can run here."""
    if os.environ.get("INSTRUCTO_LLM_URL"):
        yield os.environ["INSTRUCTO_LLM_URL"]
        return
    pytest.importorskip("openai", reason="the openai client is not installed (pip install 'instructo[llm]')")
    pytest.importorskip("uvicorn", reason="llama-cpp-python's server extras are not installed")
    ok, why = llama_runs()
    if not ok:
        pytest.skip(why)
    port = _free_port()
    command = [sys.executable, "-m", "llama_cpp.server", "--model", str(gguf_path()), "--host", "127.0.0.1"]
    server = subprocess.Popen(
        [*command, "--port", str(port), "--n_ctx", "2048", "--n_threads", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    url = f"http://127.0.0.1:{port}/v1"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                urllib.request.urlopen(f"{url}/models", timeout=1).read()
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    pytest.skip("llama-cpp-python's server did not start")
                time.sleep(0.3)
        yield url
    finally:
        server.terminate()
        server.wait(timeout=10)


def test_a_real_endpoint_answers_within_the_schema(endpoint: str):
    fmt = os.environ.get("INSTRUCTO_LLM_FORMAT") or ("json_object" if "INSTRUCTO_LLM_URL" not in os.environ else None)
    translator = EndpointTranslator(endpoint, response_format=fmt)
    vocabulary = scene(held="red")
    for text in ("pick up the blue brick", "__import__('os')"):
        result = translator.translate(text, vocabulary)
        if result.calls:  # whatever a small model says, only checked calls come out
            assert check_calls(result.calls, vocabulary) == result.calls
            assert json.loads(result.details["reply"])["calls"]
        else:
            assert result.reason
    refused = translator.translate("move the hand " + "far " * 100, vocabulary)
    assert not refused.ok and "too long" in refused.reason
