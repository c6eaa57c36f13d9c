"""Where the evaluator's independent runs execute: this process, local processes, or Ray.

Every sweep of :mod:`truckgym.eval` is a list of independent tasks (a picklable argument each)
mapped by a top-level function. :func:`run_tasks` runs them

* ``backend="local"``, ``jobs=1``: one after the other in this process (tests, debugging);
* ``backend="local"``, ``jobs=N``: on a pool of N worker processes (``forkserver``: a clean
  interpreter per worker, as SB3's ``SubprocVecEnv`` uses; never a fork of a process that holds
  PyBullet clients);
* ``backend="ray"``: as Ray tasks (one CPU each) on the cluster at ``address`` (``None``: a new
  local Ray instance; ``"auto"``: the cluster this machine belongs to). Ray is the optional
  extra ``pip install "truckgym[ray]"``; the workers must be able to import ``truckgym``
  (same environment on every node, or a Ray ``runtime_env``).

Results come back in the order of the tasks whatever order they finish in; a tqdm bar counts
them. ``fresh_process=True`` gives every task a new worker process (local pool) - the ``bullet``
tire model loads a terrain whose meshes PyBullet never frees (120 MB per road, docs/envs.md).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from tqdm import tqdm

log = logging.getLogger(__name__)

BACKENDS = ("local", "ray")


def default_jobs() -> int:
    """Worker processes by default: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_backend(backend: str, jobs: int | None, address: str | None) -> tuple[str, int]:
    """Validated ``(backend, jobs)``; errors name the argument."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if jobs is None:
        jobs = default_jobs()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if address is not None and backend != "ray":
        raise ValueError(
            f"address is only used with backend='ray', got address={address!r} "
            f"with backend={backend!r}"
        )
    if address is not None and (not isinstance(address, str) or not address.strip()):
        raise ValueError(
            f"address must be a Ray address such as 'auto' or 'host:6379', got {address!r}"
        )
    return backend, jobs


def run_tasks(
    fn: Callable[[Any], Any],
    tasks: Sequence[Any],
    *,
    backend: str = "local",
    jobs: int | None = None,
    address: str | None = None,
    desc: str = "runs",
    fresh_process: bool = False,
) -> list[Any]:
    """``[fn(t) for t in tasks]`` on the chosen backend (see the module notes)."""
    backend, jobs = check_backend(backend, jobs, address)
    tasks = list(tasks)
    if not tasks:
        return []
    if backend == "ray":
        return _run_ray(fn, tasks, address, desc)
    if jobs == 1 and not fresh_process:
        return [fn(t) for t in tqdm(tasks, desc=desc, unit="run", disable=None)]
    ctx = multiprocessing.get_context("forkserver")
    out: list[Any] = [None] * len(tasks)
    workers = min(jobs, len(tasks))
    kwargs = {"max_tasks_per_child": 1} if fresh_process else {}
    log.info("%d %s on %d local worker process(es)", len(tasks), desc, workers)
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, **kwargs) as pool:
        futures = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
        with tqdm(total=len(tasks), desc=desc, unit="run", disable=None) as bar:
            for fut in as_completed(futures):
                out[futures[fut]] = fut.result()
                bar.update()
    return out


def _call(fn, task):
    """The Ray task: ``fn(task)`` (any picklable callable, builtins included)."""
    return fn(task)


def _run_ray(fn, tasks: list, address: str | None, desc: str) -> list:
    try:
        import ray
    except ImportError as exc:
        raise ImportError(
            'backend="ray" needs Ray: pip install "truckgym[ray]" (or "ray[default]>=2.9")'
        ) from exc
    started = False
    if not ray.is_initialized():
        if address is None:  # a new local instance, without the dashboard's web server
            ray.init(include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
        started = True
    try:
        remote = ray.remote(num_cpus=1)(_call)
        fn_ref = ray.put(fn)
        refs = [remote.remote(fn_ref, t) for t in tasks]
        index = {ref: i for i, ref in enumerate(refs)}
        out: list[Any] = [None] * len(tasks)
        pending = list(refs)
        log.info(
            "%d %s as Ray tasks (cluster CPUs: %s)",
            len(tasks),
            desc,
            ray.cluster_resources().get("CPU"),
        )
        with tqdm(total=len(tasks), desc=desc, unit="run", disable=None) as bar:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    out[index[ref]] = ray.get(ref)
                    bar.update()
        return out
    finally:
        if started:
            ray.shutdown()


__all__ = ["BACKENDS", "check_backend", "default_jobs", "run_tasks"]
