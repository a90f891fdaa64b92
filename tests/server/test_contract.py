"""The service against its own OpenAPI document (schemathesis, valid and invalid requests): no server
error, invalid requests refused, and every answer as the document says (status, content type, body)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from schemathesis import GenerationMode
from schemathesis.specs.openapi.checks import positive_data_acceptance

from instructo import Session

from ..fakes import FakeRobot
from .running import ThreadService

EXAMPLES = 25  # per operation, valid and invalid requests: the whole document in under a minute


@pytest.fixture(scope="module")
def live(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ThreadService]:
    objects = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025)}
    with (
        Session(data_dir=tmp_path_factory.mktemp("contract"), robot=FakeRobot(objects, ticks=1), echo=False) as s,
        ThreadService(s) as service,
    ):
        with service.client() as client:  # the sentence model loads on the first sentence: not inside a timed check
            assert client.post("/api/translate", json={"text": "stop"}).status_code == 200
        yield service


def test_every_operation_keeps_to_the_document(live: ThreadService):
    auth = {"Authorization": f"Bearer {live.token}"}
    schema = schemathesis.openapi.from_url(f"{live.url}/openapi.json", headers=auth)
    failures: list[str] = []
    checked = 0
    for found in schema.get_all_operations():
        operation = found.ok()
        cases = st.one_of(operation.as_strategy(), operation.as_strategy(GenerationMode.NEGATIVE))

        @given(case=cases)
        @settings(max_examples=EXAMPLES, deadline=None, database=None, suppress_health_check=list(HealthCheck))
        def check(case: schemathesis.Case) -> None:
            # A schema-valid call may still name an object the graph does not know (400, with words):
            # the document cannot list the objects of a graph that changes, so that one check is left out.
            case.call_and_validate(headers=auth, excluded_checks=[positive_data_acceptance])

        try:
            check()
        except Exception as exc:
            failures.append(f"{operation.label}: {exc}"[:1500])
        checked += 1
    assert checked >= 20
    assert not failures, "\n\n".join(failures)
