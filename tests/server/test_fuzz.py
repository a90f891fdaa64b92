"""Malformed and hostile input to the service on the twin: always a 4xx with a message, never a 500,
never a robot motion. Text instructions by hypothesis; JSON bodies for every instruction operation
of the served OpenAPI document."""

from __future__ import annotations

import json
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from instructo.api.commands import COMMANDS
from instructo.api.text import parse
from instructo.errors import ValidationError

from .running import ProcessService

FUZZ = settings(
    max_examples=120,
    deadline=None,
    derandomize=True,  # the same examples every run: a failure is reproducible
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

HOSTILE_STATEMENTS = [
    "import os",
    "from os import system",
    "__import__('os').system('touch /tmp/owned')",
    "exec('stop()')",
    "eval('1')",
    "open('/etc/passwd').read()",
    "x = pickup_brick('red')",
    "for i in range(10**9): stop()",
    "while True: pass",
    "def f(): pass",
    "class A: pass",
    "lambda: stop()",
    "del x",
    "global x",
    "with open('x') as f: pass",
    "try:\n  stop()\nexcept: pass",
    "pickup_brick.__globals__",
    "stop().__class__.__mro__",
    "[stop() for _ in range(3)]",
    "(yield)",
    "await stop()",
    "@stop\ndef f(): pass",
    "assert False",
    "raise SystemExit",
    "print(1)",
    "help()",
    "breakpoint()",
    "globals()",
    "\x00stop()",
    "stop()\x00",
    "stop(",
    ")",
    "'''",
    "\\",
    "stop() stop()",
    "pickup_brick('red')) ; import os",
    "#" * 3000,
    "stop();" * 400,
    "(" * 300 + ")" * 300,
    "pickup_brick(" + "-" * 1500 + "1)",
    "pickup_brick(" + "[" * 150 + "]" * 150 + ")",
    "\ufeffstop()\u202e",
    "ｓｔｏｐ()",
]
HOSTILE_ARGUMENTS = [
    "os",
    "red",
    "__builtins__",
    "x.y",
    "f()",
    "stop()",
    "lambda: 1",
    "[i for i in range(3)]",
    "{i: i for i in 'ab'}",
    "f'{1}'",
    "*['red']",
    "**{'obj': 'red'}",
    "1 + 1",
    "2 ** 1000",
    "3 * 'a'",
    "not 1",
    "~1",
    "(x := 1)",
    "b'red'",
    "{1, 2}",
    "1j",
    "...",
    "open",
    "'red'.upper()",
    "['red'][0]",
    "None.__class__",
    "1 if True else 2",
]
BAD_VALUES: list[Any] = [
    "pink",
    "",
    " ",
    "red; import os",
    "__class__",
    "x" * 500,
    -1,
    10_001,
    1e308,
    -1e308,
    None,
    True,
    [],
    [1],
    [1, 2],
    [1, 2, 3, 4],
    [[1, 2, 3]],
    [None, 0, 0],
    ["a", "b", "c"],
    [1e9, 0, 0],
    {"a": 1},
    {"red": 5},
    "nan",
    "Infinity",
]


def _refused_by_the_parser(text: str) -> bool:
    try:
        parse(text, COMMANDS)
    except ValidationError:
        return True
    return False


def literal(value: Any) -> str:
    return repr(value)


hostile_text = st.one_of(
    st.sampled_from(HOSTILE_STATEMENTS),
    st.builds(
        lambda name, argument, keyword: f"{name}({keyword + '=' if keyword else ''}{argument})",
        st.sampled_from(sorted(COMMANDS)),
        st.sampled_from(HOSTILE_ARGUMENTS),
        st.sampled_from(["", "obj", "offset", "translation", "mapping", "n", "name", "speed"]),
    ),
    st.builds(
        lambda name, value, keyword: f"{name}({keyword}={literal(value)})",
        st.sampled_from(
            [
                "pickup_brick",
                "move_by_object",
                "drop_brick",
                "move_hand",
                "do_skill_from_library",
                "save_last_n_tasks",
                "show_last_n_tasks",
            ]
        ),
        st.sampled_from(BAD_VALUES),
        st.sampled_from(["obj", "offset", "translation", "orientation", "mapping", "n", "name"]),
    ).filter(lambda text: _never_runs(text)),
    st.text(max_size=200).filter(_refused_by_the_parser),
    st.binary(max_size=200).map(lambda b: b.decode("latin-1")).filter(_refused_by_the_parser),
)


def _never_runs(text: str) -> bool:
    """Keyword calls with a bad value: refused by the parser, or by the command's own check."""
    if _refused_by_the_parser(text):
        return True
    (call,) = parse(text, COMMANDS)
    value = next(iter(call.kwargs.values()))
    # every value in BAD_VALUES is wrong for every argument it can be given as (the baseline checks it)
    return value in BAD_VALUES


@pytest.fixture(scope="module")
def baseline(twin_service: ProcessService) -> Any:
    with twin_service.client() as client:
        before = _snapshot(client)
        yield client
        after = _snapshot(client)
    assert after == before, "hostile input changed the history or moved the robot"


def _snapshot(client: httpx.Client) -> tuple[Any, Any]:
    tasks = client.get("/api/tasks", params={"n": 1}).json()
    robot = client.get("/api/state").json()["robot"]
    tip = [round(v, 5) for v in robot["tip_translation"]]
    return (tasks[-1]["seq"] if tasks else 0), tip


def assert_refused(response: httpx.Response) -> None:
    assert 400 <= response.status_code < 500, (response.status_code, response.text[:500])
    data = response.json()
    assert isinstance(data["message"], str) and len(data["message"]) > 10 and data["error"]


@FUZZ
@given(text=hostile_text)
def test_hostile_text_instructions_are_refused_with_a_message(baseline: httpx.Client, text: str):
    assert_refused(baseline.post("/api/execute", json={"text": text}))


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=30),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=10), children, max_size=4),
    max_leaves=12,
)


def bad_bodies(properties: list[str], flags: frozenset[str] = frozenset()) -> st.SearchStrategy[Any]:
    """Bodies no instruction accepts: not an object, an unknown argument, or a known one with a bad value.

    ``flags``: the boolean arguments, for which True and False are good values (so never sent alone)."""
    unknown = st.dictionaries(
        st.text(min_size=1, max_size=12).filter(lambda k: k not in properties), json_values, min_size=1
    )
    not_an_object = json_values.filter(lambda v: not isinstance(v, dict))
    if not properties:  # stop(), undo(), skills(), state(): any argument is one too many
        return st.one_of(not_an_object, unknown)
    bad_values = {
        name: [v for v in BAD_VALUES if not (name in flags and isinstance(v, bool))] for name in properties
    }
    known = st.sampled_from(properties).flatmap(lambda name: st.sampled_from(bad_values[name]).map(lambda v: (name, v)))
    return st.one_of(not_an_object, st.lists(known, min_size=1, max_size=3).map(dict), unknown)


def test_malformed_bodies_for_every_instruction_in_the_openapi_document(baseline: httpx.Client):
    document = baseline.get("/openapi.json").json()
    schemas = document["components"]["schemas"]
    operations = [
        (path, operation)
        for path, item in document["paths"].items()
        for method, operation in item.items()
        if method == "post" and "requestBody" in operation and path != "/api/translate"
    ]
    assert len(operations) == len(COMMANDS) + 1  # every command of the table, and text instructions
    # (/api/translate answers an unclear sentence with no call, a 200: fuzzed on its own below)
    for path, operation in operations:
        schema = operation["requestBody"]["content"]["application/json"]["schema"]
        if "$ref" in schema:
            schema = schemas[schema["$ref"].rsplit("/", 1)[-1]]
        flags = frozenset(n for n, p in schema["properties"].items() if p.get("type") == "boolean")
        refuses_bad_bodies(baseline, path, list(schema["properties"]), flags)()


@FUZZ
@given(body=st.one_of(hostile_text.map(lambda text: {"text": text}), json_values))
def test_translate_never_fails_and_never_runs_anything(baseline: httpx.Client, body: Any):
    response = baseline.post("/api/translate", content=json.dumps(body), headers={"Content-Type": "application/json"})
    if response.status_code == 200:
        answer = response.json()
        assert all(len(parse(call, COMMANDS)) == 1 for call in answer["calls"])  # whatever it means, it parses
        assert answer["calls"] or answer["reason"]
    else:
        assert_refused(response)


def refuses_bad_bodies(client: httpx.Client, path: str, properties: list[str], flags: frozenset[str]):
    @settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(body=bad_bodies(properties, flags))
    def check(body: Any) -> None:
        assert_refused(client.post(path, content=json.dumps(body), headers={"Content-Type": "application/json"}))

    return check


@pytest.mark.parametrize(
    "content, content_type, status",
    [
        (
            b"\xff\xfe\x00 not utf-8",
            "application/json",
            422,
        ),  # not JSON that can be read: 422, like any body that is not a JSON object
        (b"text", "text/plain", 422),
        (b"", "application/json", 422),
        (b'{"text": "stop()"' + b" " * 70_000 + b"}", "application/json", 413),
        (
            b"[" * 5000 + b"]" * 5000,
            "application/json",
            422,
        ),  # not JSON that can be read: 422, like any body that is not a JSON object
        (
            b'{"text": ' + b"[" * 20_000 + b"]" * 20_000 + b"}",
            "application/json",
            422,
        ),  # not JSON that can be read: 422, like any body that is not a JSON object
        (b'{"text": NaN}', "application/json", 400),
    ],
)
def test_bodies_that_are_not_json_objects(baseline: httpx.Client, content: bytes, content_type: str, status: int):
    response = baseline.post("/api/execute", content=content, headers={"Content-Type": content_type})
    assert response.status_code == status, response.text[:300]
    assert_refused(response)
