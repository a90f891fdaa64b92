"""Service benchmark: many remote clients queueing instructions at once on the Drake twin.

Starts ``instructo serve`` (the real twin) in a temporary folder; 20 clients (threads, one HTTP
connection each) send 10 instructions each without waiting, while another client reads the task
history every 50 ms. Then it waits for the queue to drain and checks the graph: every
acknowledged task is there once, each client's tasks have increasing numbers and ran in that
order. Prints one JSON object: counts, acknowledgement latency and history latency (p50/p95/p99/max
in ms), and how long the queue took to run.

Then the stream under load: with the history made up to 950 tasks, 100 WebSocket clients connect
with ``?since=0`` at once and replay it, while another client sends ``stop`` every 50 ms:
``stop_ms`` is its latency meanwhile (target p99 < 100 ms), ``stop_idle_ms`` without the clients.

The instructions are moves of a fraction of a millimetre (distinct, so each is recognisable):
within the controller's tolerance, each succeeds at its first tick, so the figures are the
service's and the graph's, not the arm's travel time.

    python bench/service.py [--clients 20] [--each 10] [--replay-clients 100] [--history 950] [--url URL --token T]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path
from typing import Any

import httpx

from instructo.api import commands

_BANNER = re.compile(r"page:\s+(http://\S+?)/\?token=(\S+)")


def instruction(client: int, index: int) -> dict[str, Any]:
    """A move well inside the tolerance (< 0.3 mm), unique to (client, index)."""
    return {"translation": [round(0.001 * (client + 1), 3), round(0.001 * (index + 1), 3), 0]}


def signature(client: int, index: int) -> str:
    """The signature the graph will hold for that instruction (as the API writes it)."""
    return commands.command("move_hand").signature(instruction(client, index))


def milliseconds(samples: list[float]) -> dict[str, float]:
    ms = sorted(s * 1000 for s in samples) or [0.0]
    return {
        "p50": round(statistics.median(ms), 2),
        "p95": round(ms[int(0.95 * (len(ms) - 1))], 2),
        "p99": round(ms[int(0.99 * (len(ms) - 1))], 2),
        "max": round(ms[-1], 2),
        "n": len(samples),
    }


def fill_history(url: str, token: str, tasks: int) -> int:
    """At least ``tasks`` tasks in the history (quick meta instructions make up the rest); how many."""
    with httpx.Client(base_url=url, headers={"Authorization": f"Bearer {token}"}, timeout=60) as http:
        while True:
            last = http.get("/api/tasks", params={"n": 1}).json()
            have = last[-1]["seq"] if last else 0
            if have >= tasks:
                return have
            batch = min(50, tasks - have)
            response = http.post("/api/execute", json={"text": "; ".join(["show_last_n_tasks(1)"] * batch)})
            response.raise_for_status()


def stop_while_replaying(url: str, token: str, clients: int = 100, history: int = 950) -> dict[str, Any]:
    """``POST /api/commands/stop`` latency while ``clients`` WebSocket clients replay the whole history.

    Each client connects with ``?since=0`` (all at once, from one event loop in a thread of its own)
    and reads until the replay ends; meanwhile this thread sends a stop every 50 ms."""
    import asyncio

    from websockets.asyncio.client import connect

    tasks = fill_history(url, token, history)
    headers = {"Authorization": f"Bearer {token}"}
    ws_url = url.replace("http://", "ws://") + "/api/stream?since=0"
    received: list[int] = []
    replay_times: list[float] = []
    failures: list[str] = []

    async def client() -> None:
        began = time.perf_counter()
        count = 0
        try:
            async with connect(ws_url, additional_headers=headers, max_size=None, open_timeout=60) as ws:
                async for message in ws:
                    event = json.loads(message)
                    if event["type"] == "tasks":
                        count += len(event["tasks"])
                    elif event["type"] == "replayed":
                        break
        except Exception as exc:  # a failed client is a figure, not a crash of the benchmark
            failures.append(f"{type(exc).__name__}: {exc}")
        received.append(count)
        replay_times.append(time.perf_counter() - began)

    async def all_clients() -> None:
        await asyncio.gather(*(client() for _ in range(clients)))

    def stops(samples: list[float], until: threading.Event | None, count: int = 0) -> None:
        with httpx.Client(base_url=url, headers=headers, timeout=60) as http:
            while (until is not None and not until.is_set()) or len(samples) < count:
                began = time.perf_counter()
                response = http.post("/api/commands/stop")
                samples.append(time.perf_counter() - began)
                if response.status_code != 200:
                    failures.append(f"stop: {response.status_code} {response.text[:200]}")
                time.sleep(0.05)

    idle: list[float] = []
    stops(idle, None, 20)
    loaded: list[float] = []
    finished = threading.Event()
    stopper = threading.Thread(target=stops, args=(loaded, finished), daemon=True)
    began = time.perf_counter()
    stopper.start()
    asyncio.run(all_clients())
    replay_s = time.perf_counter() - began
    finished.set()
    stopper.join()
    return {
        "history_tasks": tasks,
        "replay_clients": clients,
        "replayed_per_client_min": min(received, default=0),
        "replay_s": round(replay_s, 2),
        "replay_client_s": milliseconds(replay_times),
        "stop_idle_ms": milliseconds(idle),
        "stop_ms": milliseconds(loaded),
        "replay_errors": failures[:5],
    }


def run_clients(url: str, token: str, clients: int = 20, each: int = 10, timeout: float = 300.0) -> dict[str, Any]:
    """The scenario; returns the figures (see the module docstring)."""
    headers = {"Authorization": f"Bearer {token}"}
    acks: dict[int, list[int]] = {c: [] for c in range(clients)}
    ack_times: list[float] = []
    history_times: list[float] = []
    errors: list[str] = []
    sending = threading.Event()
    start = threading.Barrier(clients + 1)

    def send(client: int) -> None:
        with httpx.Client(base_url=url, headers=headers, timeout=30) as http:
            start.wait()
            for index in range(each):
                began = time.perf_counter()
                response = http.post(
                    "/api/commands/move_hand",
                    json=instruction(client, index),
                    headers={"Idempotency-Key": f"bench-{run}-{client}-{index}"},
                )
                ack_times.append(time.perf_counter() - began)
                if response.status_code != 200:
                    errors.append(f"client {client} #{index}: {response.status_code} {response.text[:200]}")
                    continue
                acks[client].append(response.json()["seq"])

    def read_history() -> None:
        with httpx.Client(base_url=url, headers=headers, timeout=30) as http:
            while sending.is_set():
                began = time.perf_counter()
                response = http.get("/api/tasks", params={"n": 50})
                history_times.append(time.perf_counter() - began)
                if response.status_code != 200:
                    errors.append(f"history: {response.status_code}")
                time.sleep(0.05)

    run = uuid.uuid4().hex[:8]
    with httpx.Client(base_url=url, headers=headers, timeout=30) as http:
        before = http.get("/api/tasks", params={"n": 1}).json()
        first_seq = before[-1]["seq"] + 1 if before else 1
        sending.set()
        reader = threading.Thread(target=read_history, daemon=True)
        reader.start()
        senders = [threading.Thread(target=send, args=(c,), daemon=True) for c in range(clients)]
        for thread in senders:
            thread.start()
        start.wait()
        began = time.perf_counter()
        for thread in senders:
            thread.join()
        sent_s = time.perf_counter() - began
        last = max((seq for seqs in acks.values() for seq in seqs), default=first_seq)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if http.get(f"/api/tasks/{last}", params={"wait": 20}).json()["status"] in (
                "succeeded",
                "failed",
                "stopped",
            ):
                break
        drained_s = time.perf_counter() - began
        sending.clear()
        reader.join()
        tasks = http.get("/api/tasks", params={"n": min(1000, clients * each + 50)}).json()

    by_seq = {t["seq"]: t for t in tasks if t["seq"] >= first_seq}
    acked = [seq for seqs in acks.values() for seq in seqs]
    lost = [seq for seq in acked if seq not in by_seq]
    signatures = [t["signature"] for t in by_seq.values()]
    expected = {signature(c, i) for c in range(clients) for i in range(each)}
    order_kept = all(
        seqs == sorted(seqs)
        and [by_seq[s]["signature"] for s in seqs if s in by_seq] == [signature(c, i) for i in range(len(seqs))]
        and all(
            by_seq[a]["started"] is not None
            and by_seq[b]["started"] is not None
            and by_seq[a]["started"] < by_seq[b]["started"]
            for a, b in itertools.pairwise(seqs)
        )
        for c, seqs in acks.items()
    )
    statuses: dict[str, int] = {}
    for task in by_seq.values():
        statuses[task["status"]] = statuses.get(task["status"], 0) + 1
    return {
        "clients": clients,
        "instructions_each": each,
        "acknowledged": len(acked),
        "in_graph": len(by_seq),
        "lost": len(lost),
        "duplicated": len(signatures) - len(set(signatures)) + len(acked) - len(set(acked)),
        "unexpected": len(set(signatures) - expected),
        "order_kept_per_client": order_kept,
        "statuses": statuses,
        "errors": errors[:5],
        "ack_latency_ms": milliseconds(ack_times),
        "history_latency_ms": milliseconds(history_times),
        "send_s": round(sent_s, 2),
        "queue_drained_s": round(drained_s, 2),
        "tasks_per_s": round(len(acked) / drained_s, 1) if drained_s else None,
    }


def start_service(data_dir: Path) -> tuple[subprocess.Popen[str], str, str]:
    command = [sys.executable, "-m", "instructo.cli", "serve", "--port", "0", "--data-dir", str(data_dir)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert process.stdout is not None
    for line in process.stdout:
        match = _BANNER.search(line)
        if match:
            threading.Thread(target=process.stdout.read, daemon=True).start()
            return process, match.group(1), match.group(2)
    raise SystemExit("instructo serve exited before it served")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--each", type=int, default=10)
    parser.add_argument("--url", help="an instructo service already running (default: start one on the twin)")
    parser.add_argument("--token")
    parser.add_argument("--replay-clients", type=int, default=100, help="stream clients replaying the history")
    parser.add_argument("--history", type=int, default=950, help="tasks in the history they replay")
    args = parser.parse_args()
    if args.url:
        token = args.token or os.environ.get("INSTRUCTO_TOKEN", "")
        report = run_clients(args.url, token, args.clients, args.each)
        report |= stop_while_replaying(args.url, token, args.replay_clients, args.history)
        print(json.dumps(report, indent=2))
        return
    with tempfile.TemporaryDirectory(prefix="instructo-bench-") as data_dir:
        print("starting instructo serve on the twin ...", file=sys.stderr)
        began = time.perf_counter()
        process, url, token = start_service(Path(data_dir))
        try:
            with httpx.Client(base_url=url, headers={"Authorization": f"Bearer {token}"}) as http:
                while True:
                    try:
                        if http.get("/api/info").status_code == 200:
                            break
                    except httpx.TransportError:
                        time.sleep(0.05)
            report = {"service_start_s": round(time.perf_counter() - began, 2)}
            report |= run_clients(url, token, args.clients, args.each)
            report |= stop_while_replaying(url, token, args.replay_clients, args.history)
        finally:
            process.terminate()
            process.wait(60)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
