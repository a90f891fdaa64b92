"""The web page in a real browser (Debian's headless Chromium, driven by Playwright) on the twin:
type an instruction, see it run, see the frame change and the history grow, stop a move."""

from __future__ import annotations

import http.server
import os
import shutil
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import pytest

from .conftest import need_twin, twin_env
from .running import TOKEN, ProcessService, serve_command, stop_graph_server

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
    # The page lives within its own Content-Security-Policy: the browser refuses nothing of it.
    page.on("console", lambda m: errors.append(m.text) if "Content Security Policy" in m.text else None)
    page.goto(f"{twin_service.url}/?token={twin_service.token}")
    page.wait_for_selector("#skills li[data-name='pickup_brick']")
    page.wait_for_selector("#conn[data-state='live']")
    yield page
    page.close()
    assert errors == [], errors


def until(page, expression: str, timeout: float = 30.0) -> None:
    """Wait until a JavaScript expression is true in the page. (Not ``wait_for_function``: it compiles
    its predicate with eval inside the page, which the page's Content-Security-Policy refuses.)"""
    deadline = time.monotonic() + timeout
    while not page.evaluate(expression):
        if time.monotonic() > deadline:
            raise AssertionError(f"not true within {timeout} s: {expression}")
        page.wait_for_timeout(50)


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
    until(page, f"document.querySelector('#frame').dataset.seq === '{first}'")
    first_src = page.get_attribute("#frame", "src")
    run(page, "move_hand(translation=[0, 0, -5])")
    page.wait_for_selector(STATUS.format(seq=first + 1, status="succeeded"), timeout=60_000)
    until(page, f"document.querySelector('#frame').dataset.seq === '{first + 1}'")
    until(page, "document.querySelector('#frame').complete && document.querySelector('#frame').naturalWidth > 0")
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
    stop.locator(".pill.succeeded").wait_for(timeout=10_000)  # the stop's own task ends a moment later
    assert f"stopped task #{seq}" in stop.inner_text()
    task = twin_api.get(f"/api/tasks/{seq}").json()
    assert task["status"] == "stopped" and task["reason"].startswith("stopped by stop()")
    done = [step["name"] for step in task["steps"]]  # the steps that finished before the stop
    assert len(done) < 6 and done == ["Locate", "Approach", "Suction on", "Descend", "Grasp", "Move up"][: len(done)]


def test_the_pause_and_resume_buttons_hold_a_move_and_finish_it_at_its_target(page, twin_api: httpx.Client):
    """The buttons come from the commands' "stepping" trait (pause, resume, step), not from their names."""
    assert page.locator("button.stepping").all_inner_texts() == ["pause", "resume", "step"]
    seq = last_seq(twin_api) + 1
    start = twin_api.get("/api/state").json()["robot"]["tip_translation"]
    run(page, "move_hand(translation=[0, -30, 0])")  # 3 s of robot time
    page.wait_for_selector(STATUS.format(seq=seq, status="running"), timeout=60_000)
    page.click("button.stepping[data-command='pause']")
    page.wait_for_selector(STATUS.format(seq=seq, status="paused"), timeout=10_000)
    held = twin_api.get("/api/state").json()["robot"]["tip_translation"]
    assert start[1] - held[1] < 0.29  # it stopped on its way
    pause = page.locator("#history tbody tr").filter(has_text="pause()").first
    pause.locator(".pill.succeeded").wait_for(timeout=10_000)  # answered once the robot holds still
    details = twin_api.get(f"/api/tasks/{pause.get_attribute('data-seq')}").json()["details"]
    assert details["task"] == seq and details["held_in_robot_s"] <= 1 / 25.0, details  # within a tick (25 Hz)
    until(page, "document.querySelector('#tree-panel').dataset.paused === 'true'")  # the live tree says so
    assert "paused by pause()" in page.inner_text("#tree-note")
    page.click("button.stepping[data-command='resume']")
    page.wait_for_selector(STATUS.format(seq=seq, status="succeeded"), timeout=60_000)
    end = twin_api.get("/api/state").json()["robot"]["tip_translation"]
    assert abs(end[1] - (start[1] - 0.30)) < 0.0025
    assert (
        twin_api.post("/api/commands/move_hand", json={"translation": [0, 30, 0]}, params={"wait": 30}).json()["status"]
        == "succeeded"
    )  # back where it was, for the tests after


def test_errors_show_in_words_and_the_console_remembers(page):
    run(page, "import os")
    page.wait_for_selector("#error:not([hidden])")
    assert "import statements are not instructions; allowed: pickup_brick(obj, offset)" in page.inner_text("#error")
    run(page, "pickup_brick('pink')")
    until(page, "document.querySelector('#error-text').textContent.includes(\"unknown object 'pink'\")")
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
    until(page, "document.querySelector('#log').innerText.includes('not understood')")
    assert last_seq(twin_api) == seq


def test_the_console_takes_locate_grasp_release_and_forget_skill(page, twin_api: httpx.Client):
    page.wait_for_selector("#skills li[data-name='grasp']")  # the base-skill instructions are in the library
    seq = last_seq(twin_api) + 1
    run(page, "locate('red')")
    page.wait_for_selector(STATUS.format(seq=seq, status="succeeded"), timeout=60_000)
    until(page, "document.querySelector('#log').innerText.includes('red at 55.0, 20.0, 2.5 cm')")
    assert "key point 55.0, 20.0, 5.0 cm" in page.inner_text("#log")
    assert twin_api.get(f"/api/tasks/{seq}").json()["value"]["key_point"][2] > 0.049
    run(page, "release()")  # nothing held: done at once
    page.wait_for_selector(STATUS.format(seq=seq + 1, status="succeeded"), timeout=60_000)
    run(page, "save_last_n_tasks('blue', 1)")
    until(page, "document.querySelector('#error-text').textContent.includes(\"a skill may not be named 'blue'\")")
    run(page, "save_last_n_tasks('PageRelease', 1)")
    page.wait_for_selector("#skills li[data-name='PageRelease']", timeout=10_000)
    run(page, "forget_skill('PageRelease')")
    page.wait_for_selector("#skills li[data-name='PageRelease']", state="detached", timeout=10_000)
    run(page, "forget_skill('pickup_brick')")
    until(page, "document.querySelector('#error-text').textContent.includes('cannot be removed')")


@contextmanager
def another_site(html: str) -> Iterator[str]:
    """A page served from another port of 127.0.0.1, as any local program or dev server could."""

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            body = html.encode()
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(5)


def test_another_page_on_this_machine_cannot_frame_the_logged_in_app(page, browser, twin_service: ProcessService):
    assert page.locator("#console").count() == 1  # logged in: the browser holds the page's cookie
    html = f'<!doctype html><title>elsewhere</title><iframe id="app" src="{twin_service.url}/"></iframe>'
    with another_site(html) as url:
        evil = browser.new_page()
        messages: list[str] = []
        evil.on("console", lambda m: messages.append(m.text))
        try:
            evil.goto(url)
            until(evil, "document.querySelector('#app') !== null")
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and not any("frame-ancestors" in m for m in messages):
                evil.wait_for_timeout(100)
            assert any("frame-ancestors 'none'" in m for m in messages), messages
            framed = [f for f in evil.frames if f is not evil.main_frame]
            assert framed and all(f.query_selector("#console") is None for f in framed)  # nothing of the app
        finally:
            evil.close()


LIVE = """(() => {
  const live = document.querySelector('#live');
  if (live.hidden || !live.complete || !live.naturalWidth) return null;
  const canvas = document.createElement('canvas');
  canvas.width = 80;
  canvas.height = 60;
  const context = canvas.getContext('2d');
  context.drawImage(live, 0, 0, 80, 60);
  let sum = 0;
  for (const value of context.getImageData(0, 0, 80, 60).data) sum = (sum * 31 + value) >>> 0;
  return [live.dataset.seq, live.dataset.moving, sum, document.querySelector('#frame-caption').textContent,
          Number(live.dataset.received)];
})()"""


def test_the_camera_pane_shows_the_robot_moving_while_a_task_runs(page, twin_api: httpx.Client):
    first = last_seq(twin_api) + 1
    run(page, "; ".join(["move_hand(translation=[0, 0, 10])", "move_hand(translation=[0, 0, -10])"] * 2))
    samples: list[tuple[float, list]] = []
    deadline = time.monotonic() + 150
    while time.monotonic() < deadline and page.locator(STATUS.format(seq=first + 3, status="succeeded")).count() == 0:
        sample = page.evaluate(LIVE)
        if sample is not None and sample[1] == "true":
            samples.append((time.monotonic(), sample))
        page.wait_for_timeout(50)
    assert page.locator(STATUS.format(seq=first + 3, status="succeeded")).count() == 1
    frames = {sample[0]: (at, sample) for at, sample in samples}  # the first time each frame was seen
    assert len(frames) >= 4, samples
    # (How many a second the service sends is test_live.py's, and its speed a bench's: here, that the
    # page shows a stream of them while the arm moves.)
    assert len({sample[2] for _, sample in frames.values()}) >= 3  # and the pictures differ: it moves
    assert all("live" in sample[3] and "move_hand" in sample[3] for _, sample in frames.values())
    until(page, f"document.querySelector('#frame').dataset.seq === '{first + 3}'")
    # an image has no size until its picture has loaded (a loaded machine takes a moment): then it shows
    until(page, "document.querySelector('#frame').complete && document.querySelector('#frame').naturalWidth > 0")
    assert page.is_visible("#frame") and not page.is_visible("#live")  # at rest: the picture after the task


# --- the monitor: the tree live, breakpoints from the page, replay, the page opens on the present ---

STEP = "#steps li.step[data-step='{step}']"


def screenshot_dir(tmp_path: Path) -> Path:
    """Where the monitor tests leave their pictures: ``INSTRUCTO_SCREENSHOTS=docs/images`` renews docs'."""
    return Path(os.environ.get("INSTRUCTO_SCREENSHOTS") or tmp_path)


def tree_requests(page) -> list[str]:
    seen: list[str] = []
    page.on("request", lambda request: seen.append(request.url) if request.url.endswith("/api/tree") else None)
    return seen


def test_the_tree_streams_live_and_a_click_on_a_step_pauses_the_skill_there(
    page, twin_api: httpx.Client, tmp_path: Path
):
    """The page draws the running task's tree from the stream's status changes (it asks /api/tree for
    the tree's shape only when a task begins), lists the skill's steps, and a click on step 2 sets
    break_before('PageThree', 2): the next application pauses there, and resume() ends it."""
    asked = tree_requests(page)
    seq = last_seq(twin_api) + 1
    run(page, "move_hand(translation=[0, 0, 4]); move_hand(translation=[0, 6, 0]); move_hand(translation=[0, -6, -4])")
    page.wait_for_selector(STATUS.format(seq=seq + 2, status="succeeded"), timeout=90_000)
    run(page, "save_last_n_tasks('PageThree', 3)")
    page.wait_for_selector("#skills li[data-name='PageThree']", timeout=10_000)
    applied = last_seq(twin_api) + 1
    run(page, "do_skill_from_library('PageThree')")
    running = "document.querySelector(\"#tree li.RUNNING[data-path$='/Cartesian controller']\") !== null"
    until(page, running, timeout=60_000)  # a node's status as the controller ticks, from the stream
    page.wait_for_selector(STATUS.format(seq=applied, status="succeeded"), timeout=60_000)
    until(page, f"document.querySelector('#tree-panel').dataset.task === '{applied}'")
    until(page, "document.querySelectorAll('#steps li.step.success').length === 3")
    assert page.locator("#steps li.step .name").all_inner_texts() == ["Move hand"] * 3
    assert page.locator("#steps li.step.open").count() == 0  # finished steps are one line each
    page.click(f"{STEP.format(step=1)} .toggle")  # opened on demand: its base skill's nodes, with the goal
    opened = page.inner_text(STEP.format(step=1))
    assert "ready?" in opened and "from the tip" in opened, opened
    events = twin_api.get(f"/api/tasks/{applied}/recording").json()
    assert len(asked) <= 6 < len(events)  # a few shapes, not a tree a tick

    page.click(f"{STEP.format(step=2)} .line")
    page.wait_for_selector(f"{STEP.format(step=2)} .bp.set", timeout=10_000)
    assert twin_api.get("/api/tree").json()["breakpoints"] == ["PageThree step 2 'Move hand'"]
    paused = last_seq(twin_api) + 1
    run(page, "do_skill_from_library('PageThree')")
    page.wait_for_selector(STATUS.format(seq=paused, status="paused"), timeout=60_000)
    until(page, "document.querySelector('#tree-panel').dataset.paused === 'true'")
    page.wait_for_selector(f"{STEP.format(step=1)}.success", timeout=10_000)
    page.wait_for_selector(f"{STEP.format(step=2)}.paused", timeout=10_000)
    assert "not begun" in page.inner_text(STEP.format(step=2))  # paused before it: none of its nodes ran
    assert "paused before step 2/3" in page.inner_text("#tree-note")
    page.locator("#tree-panel").screenshot(path=str(screenshot_dir(tmp_path) / "monitor-paused.png"))
    page.click("button.stepping[data-command='resume']")
    page.wait_for_selector(STATUS.format(seq=paused, status="succeeded"), timeout=60_000)
    assert twin_api.post("/api/commands/clear_breaks", json={}, params={"wait": 10}).json()["status"] == "succeeded"


def test_the_replay_of_a_finished_task_shows_its_changes_in_order_with_its_frames(
    page, twin_api: httpx.Client, tmp_path: Path
):
    seq = last_seq(twin_api) + 1
    run(page, "move_hand(translation=[0, 0, 6])")
    page.wait_for_selector(STATUS.format(seq=seq, status="succeeded"), timeout=60_000)
    run(page, "move_hand(translation=[0, 0, -6])")
    page.wait_for_selector(STATUS.format(seq=seq + 1, status="succeeded"), timeout=60_000)
    page.click(f"#history tr[data-seq='{seq + 1}'] td.sig")
    until(page, "document.querySelectorAll('#replay-events li[data-index]').length > 0", timeout=20)
    recorded = twin_api.get(f"/api/tasks/{seq + 1}/recording").json()
    shown = page.evaluate("[...document.querySelectorAll('#replay-events li')].map(li => li.textContent)")
    assert len(shown) == len(recorded)
    for text, event in zip(shown, recorded, strict=True):  # the recorded order, each change as it was
        assert f"{event['name']} {event['status']}" in text
    slider = page.locator("#replay-slider")
    assert slider.get_attribute("max") == str(len(recorded) - 1)
    labels, sources, tips = [], [], []
    for position in range(len(recorded)):
        slider.fill(str(position))
        until(page, f"document.querySelector('#replay-panel').dataset.position === '{position}'")
        labels.append(page.get_attribute("#replay-frame", "data-label"))
        sources.append(page.get_attribute("#replay-frame", "src"))
        tips.append(page.inner_text("#replay-poses tbody tr:first-child"))
        now = page.inner_text("#replay-events li.now")
        assert f"{recorded[position]['name']} {recorded[position]['status']}" in now
    assert labels[0] == "before" and labels[-1] == "after"  # the frames: the scene it found, then left
    assert sources[0].endswith(f"/api/tasks/{seq}/frame") and sources[-1].endswith(f"/api/tasks/{seq + 1}/frame")
    assert len(set(tips)) > 1  # the tip's position moves with the slider
    assert page.locator("#replay-map polyline.tip-path").count() == 1
    assert page.locator("#replay-tree li.SUCCESS").count() > 0
    slider.fill(str(len(recorded) // 2))
    box = page.locator("#replay-panel").bounding_box()
    scrolled = page.evaluate("window.scrollY")
    clip = {"x": box["x"], "y": box["y"] + scrolled, "width": box["width"], "height": box["height"]}
    page.screenshot(path=str(screenshot_dir(tmp_path) / "monitor-replay.png"), full_page=True, clip=clip)


def test_the_page_opens_on_the_present_scene_not_an_earlier_sessions_frame(browser, tmp_path_factory):
    """An earlier service left a task and its frame in the tray scene; the page of a service on the
    default scene, on the same data folder, shows the camera now and marks that task as earlier."""
    need_twin()
    data = tmp_path_factory.mktemp("earlier")
    tray = Path(__file__).parents[2] / "src/instructo/robot/twin/scenes/tray.yaml"
    earlier = ProcessService(serve_command(data, "--token", TOKEN, "--scene", str(tray)), data, env=twin_env()).start()
    try:
        with earlier.client() as client:
            old = client.post("/api/commands/move_hand", json={"translation": [0, 0, 3]}, params={"wait": 60}).json()
            assert old["status"] == "succeeded" and old["frame_url"]
            assert client.get(old["frame_url"]).status_code == 200
    finally:
        earlier.stop()
        stop_graph_server(data)
    service = ProcessService(serve_command(data, "--token", TOKEN, "--world", "fresh"), data, env=twin_env()).start()
    page = browser.new_page()
    try:
        page.goto(f"{service.url}/?token={service.token}")
        page.wait_for_selector(f"#history tr[data-seq='{old['seq']}'].earlier", timeout=30_000)
        until(page, "!document.querySelector('#live').hidden && document.querySelector('#live').naturalWidth > 0")
        assert page.is_hidden("#frame")  # not the earlier run's picture
        assert "scene default" in page.inner_text("#frame-caption") and "scene default" in page.inner_text("#agent")
        assert "every session's" in page.inner_text("#history-count")
        assert page.get_attribute("#frame", "src") != old["frame_url"]
        page.screenshot(path=str(tmp_path_factory.mktemp("opened") / "opened.png"))
    finally:
        page.close()
        service.stop()
        stop_graph_server(data)
