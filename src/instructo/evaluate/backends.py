"""Where scenes run: worker processes on this machine, or Ray tasks (a local Ray, or a cluster).

Both take the same ``SceneJob``s and run them on ``SceneWorker``s (``runner.py``), which keep
their twin and graph server between scenes; each yields outcomes as they finish (for the
progress bar); the caller orders them by scene index. Processes are started with ``spawn``
(Drake and the graph client hold threads a fork would copy half-made); each keeps one worker
(``run_scene``), closed when the pool shuts down. On Ray each worker is an actor of one CPU,
given its next scene when it finishes one, and closed at the end. A local Ray is started for
the run and shut down after it, so no Ray process outlives the evaluation; with an address,
the cluster's own processes stay and only this driver disconnects.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from instructo.errors import ValidationError
from instructo.evaluate.runner import SceneJob, SceneWorker, run_scene

__all__ = ["BACKENDS", "default_workers", "run_processes", "run_ray", "run_scenes"]

BACKENDS = ("processes", "ray")


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def run_scenes(
    jobs: Sequence[SceneJob], *, backend: str = "processes", workers: int | None = None, ray_address: str | None = None
) -> Iterator[dict[str, Any]]:
    """Run every job on ``backend`` with ``workers`` at a time; yields each outcome as it finishes."""
    if backend not in BACKENDS:
        raise ValidationError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    count = workers if workers is not None else default_workers()
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValidationError(f"workers must be a whole number >= 1, got {workers!r}")
    if backend == "ray":
        return run_ray(jobs, workers=count, address=ray_address)
    if ray_address is not None:
        raise ValidationError("--ray-address needs --backend ray")
    return run_processes(jobs, workers=count)


def run_processes(jobs: Sequence[SceneJob], *, workers: int) -> Iterator[dict[str, Any]]:
    """The scenes on ``workers`` spawned processes, one scene after another each, on its kept worker."""
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)) or 1, mp_context=context) as pool:
        futures = [pool.submit(run_scene, job) for job in jobs]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()


def run_ray(jobs: Sequence[SceneJob], *, workers: int, address: str | None = None) -> Iterator[dict[str, Any]]:
    """The scenes on ``workers`` Ray actors of one CPU each (``SceneWorker``), one scene at a time each."""
    try:
        import ray
    except ImportError as exc:
        raise ValidationError(
            "the ray backend needs Ray: pip install 'instructo[cluster]' (or --backend processes)"
        ) from exc
    started_here = not ray.is_initialized()
    if started_here:
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "WARNING"}
        if address is None:  # a Ray of our own, sized to the workers asked for
            options |= {"num_cpus": workers, "object_store_memory": 200 * 1024 * 1024}
        try:
            ray.init(address=address, **options)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise ValidationError(f"could not start or reach Ray at {address or 'this machine'}: {exc}") from exc
    actor = ray.remote(num_cpus=1, max_restarts=0)(SceneWorker)
    actors = [actor.remote() for _ in range(min(workers, len(jobs)))]
    try:
        idle, queue = list(actors), list(jobs)
        pending: dict[Any, Any] = {}  # the scene's object ref -> the actor running it
        while queue or pending:
            while queue and idle:
                worker = idle.pop()
                pending[worker.run.remote(queue.pop(0))] = worker  # type: ignore[attr-defined]
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                idle.append(pending.pop(ref))
                yield ray.get(ref)
    finally:
        with contextlib.suppress(Exception):  # stop each actor's twin and graph server before Ray goes
            ray.get([worker.close.remote() for worker in actors], timeout=60)  # type: ignore[attr-defined]
        if started_here:
            ray.shutdown()
