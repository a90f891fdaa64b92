"""The web page in a real browser (Debian's headless Chromium, driven by Playwright) on the twin:
type an instruction, see it run, see the frame change and the history grow, stop a move."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from .running import ProcessService

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
STATUS = "#history tr[data-seq='{seq}'] .pill.{status}"


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator:
    if not Path(CHROMIUM).exists():
        pytest.fail(f"the browser tests need Debian's chromium at {CHROMIUM} (make system-deps installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    profile = tmp_path_factory.mktemp("chromium-profile")  # a fresh --user-data-dir
    with sync_api.sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(profile),
            executable_path=CHROMIUM,
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1400, "height": 1000},
        )
        try:
            yield context
        finally:
            context.close()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture
def page(browser, twin_service: ProcessService):
    page = browser.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(f"{twin_service.url}/?token={twin_service.token}")
    page.wait_for_selector("#skills li[data-name='pickup_brick']")
    page.wait_for_selector("#conn[data-state='live']")
    yield page
    page.close()
    assert errors == [], errors


def last_seq(client: httpx.Client) -> int:
    tasks = client.get("/api/tasks", params={"n": 1}).json()
    return tasks[-1]["seq"] if tasks else 0


def run(page, text: str) -> None:
    page.fill("#input", text)
    page.press("#input", "Enter")


def test_type_an_instruction_see_it_run_the_frame_change_and_the_history_grow(
    page, twin_api: httpx.Client, tmp_path: Path
):
    assert page.url.endswith("/")  # the token went into a cookie, out of the address bar
    rows_before = page.locator("#history tbody tr").count()
    first = last_seq(twin_api) + 1
    run(page, "move_hand(translation=[0, 0, 5])")
    page.wait_for_selector(STATUS.format(seq=first, status="succeeded"), timeout=60_000)
    page.wait_for_function(f"document.querySelector('#frame').dataset.seq === '{first}'")
    first_src = page.get_attribute("#frame", "src")
    run(page, "move_hand(translation=[0, 0, -5])")
    page.wait_for_selector(STATUS.format(seq=first + 1, status="succeeded"), timeout=60_000)
    page.wait_for_function(f"document.querySelector('#frame').dataset.seq === '{first + 1}'")
    page.wait_for_function(
        "document.querySelector('#frame').complete && document.querySelector('#frame').naturalWidth > 0"
    )
    second_src = page.get_attribute("#frame", "src")
    assert first_src != second_src
    assert twin_api.get(first_src).content != twin_api.get(second_src).content  # the picture itself changed
    assert page.locator("#history tbody tr").count() >= rows_before + 2
    assert "move_hand(translation=[0, 0, -5])" in page.inner_text(f"#history tr[data-seq='{first + 1}']")
    assert page.inner_text("#log").count("succeeded") >= 2
    assert "Task controller" in page.inner_text("#tree")
    assert "red" in page.inner_text("#scene")
    page.screenshot(path=str(tmp_path / "page.png"), full_page=True)


def test_the_stop_button_stops_a_running_move(page, twin_api: httpx.Client):
    seq = last_seq(twin_api) + 1
    run(page, "pickup_brick('purple', offset=10)")  # several moves, seconds long
    page.wait_for_selector(STATUS.format(seq=seq, status="running"), timeout=60_000)
    page.click("#stop")
    page.wait_for_selector(STATUS.format(seq=seq, status="stopped"), timeout=10_000)
    stop = page.locator("#history tbody tr").filter(has_text="stop()").first
    assert f"stopped task #{seq}" in stop.inner_text()
    task = twin_api.get(f"/api/tasks/{seq}").json()
    assert task["status"] == "stopped" and task["reason"].startswith("stopped by stop()")
    done = [step["name"] for step in task["steps"]]  # the steps that finished before the stop
    assert len(done) < 6 and done == ["Locate", "Approach", "Suction on", "Descend", "Grasp", "Move up"][: len(done)]


def test_errors_show_in_words_and_the_console_remembers(page):
    run(page, "import os")
    page.wait_for_selector("#error:not([hidden])")
    assert "import statements are not instructions; allowed: pickup_brick(obj, offset)" in page.inner_text("#error")
    run(page, "pickup_brick('pink')")
    page.wait_for_function("document.querySelector('#error-text').textContent.includes(\"unknown object 'pink'\")")
    page.press("#input", "ArrowUp")
    assert page.input_value("#input") == "pickup_brick('pink')"
    page.press("#input", "ArrowUp")
    assert page.input_value("#input") == "import os"
    page.press("#input", "ArrowDown")
    page.press("#input", "ArrowDown")
    assert page.input_value("#input") == ""
    page.click("#skills li[data-name='move_by_object']")
    assert page.input_value("#input") == "move_by_object(obj, translation=[0, 0, 0], travel='clear')"


def test_plain_english_in_the_console_shows_the_calls_then_runs_them(page, twin_api: httpx.Client):
    seq = last_seq(twin_api) + 1
    run(page, "move the hand up 3 cm")
    page.wait_for_selector(STATUS.format(seq=seq, status="succeeded"), timeout=60_000)
    log = page.inner_text("#log")
    assert "means: move_hand(translation=[0, 0, 3])" in log
    assert twin_api.get(f"/api/tasks/{seq}").json()["signature"] == "move_hand(translation=[0, 0, 3])"
    run(page, "pick up the pink brick")  # nothing such: no call, words in the page, nothing queued
    page.wait_for_function("document.querySelector('#log').innerText.includes('not understood')")
    assert last_seq(twin_api) == seq
