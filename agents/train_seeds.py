"""Several seeds of one training configuration, side by side (``truckgym train --seeds 0 1 2``).

An RL result is a distribution over seeds, so the reference policies are trained with several
(docs/agents.md). Each seed is an independent :func:`truckgym.agents.train.run` into
``OUT/seed_<k>``, and the seeds go through the evaluator's backend
(:func:`truckgym.eval.backend.run_tasks`): local worker processes (``--jobs``) or Ray tasks on a
cluster (``--backend ray --address``). On a 2-core machine two seeds at a time, each stepping its
envs in its own process (``vec_env: dummy`` unless given: the cores already run one seed each),
use the cores as well as one seed with two worker envs. With ``--resume`` every seed continues
from its newest checkpoint, and a seed without one starts afresh, so a stopped batch is resumed
with the command that started it.

Written to ``OUT``: ``seeds.csv`` and ``seeds.md``, one row per seed (agent and env steps, wall
time, env steps/s, episodes, the last and the best seeded evaluation's mean return).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

#: the per-seed table: (column, Markdown header, format)
SEED_COLUMNS = (
    ("seed", "seed", "{:d}"),
    ("timesteps", "agent steps", "{:d}"),
    ("env_steps", "env steps", "{:d}"),
    ("wall_time_s", "wall time [s]", "{:.0f}"),
    ("env_steps_per_s", "env steps/s", "{:.0f}"),
    ("episodes", "episodes", "{:d}"),
    ("last_eval_mean_return", "last eval return", "{:.2f}"),
    ("best_eval_mean_return", "best eval return", "{:.2f}"),
    ("out", "output", "{}"),
)


@dataclass(frozen=True)
class SeedRun:
    """One seed's training run: the keywords of :func:`truckgym.agents.train.run` (all but
    ``seed``, ``out`` and ``resume``)."""

    seed: int
    out: str
    resume: bool = False
    options: dict = field(default_factory=dict)


def check_seeds(seeds) -> list[int]:
    """``seeds`` as a list of distinct integers >= 0 (``ValueError`` naming ``seeds``)."""
    try:
        values = list(seeds)
    except TypeError:
        raise ValueError(f"seeds must be a list of integers >= 0, got {seeds!r}") from None
    if not values or any(
        isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0 for s in values
    ):
        raise ValueError(f"seeds must be a non-empty list of integers >= 0, got {seeds!r}")
    if len(set(values)) != len(values):
        raise ValueError(f"seeds must be distinct, got {seeds!r}")
    return [int(s) for s in values]


def best_eval_return(out: Path) -> float:
    """The best mean return of the seeded evaluations in ``out/eval`` (NaN if none), every part
    of a resumed run included."""
    from truckgym.agents.plots import read_evaluations

    _, res = read_evaluations(out)
    return float(np.max(res.mean(axis=1))) if res.size else float("nan")


def train_seed(task: SeedRun) -> dict:
    """Train one seed (the backend's task function); its row of the per-seed table."""
    from truckgym.agents.callbacks import latest_checkpoint
    from truckgym.agents.train import run

    out = Path(task.out)
    resume = task.resume and latest_checkpoint(out / "checkpoints") is not None
    if task.resume and not resume:
        log.info("seed %d: no checkpoint in %s, starting afresh", task.seed, out)
    summary = run(seed=task.seed, out=str(out), resume=resume, **task.options)
    return {
        "seed": task.seed,
        "timesteps": summary["timesteps"],
        "env_steps": summary["env_steps"],
        "wall_time_s": summary["wall_time_s"],
        "env_steps_per_s": summary["env_steps_per_s"],
        "episodes": summary["episodes"],
        "last_eval_mean_return": summary.get("last_eval_mean_return", float("nan")),
        "best_eval_mean_return": best_eval_return(out),
        "out": str(out),
    }


def write_table(rows: list[dict], out: Path) -> tuple[Path, Path]:
    """``seeds.csv`` and ``seeds.md`` of the per-seed rows."""
    import csv

    from truckgym.eval.report import write_markdown

    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "seeds.csv"
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[c for c, _, _ in SEED_COLUMNS])
        writer.writeheader()
        writer.writerows({c: r[c] for c, _, _ in SEED_COLUMNS} for r in rows)
    lines = [
        "# Training seeds",
        "",
        "| " + " | ".join(h for _, h, _ in SEED_COLUMNS) + " |",
        "|" + "---|" * len(SEED_COLUMNS),
    ]
    for r in rows:
        cells = [
            "-" if isinstance(r[c], float) and not np.isfinite(r[c]) else fmt.format(r[c])
            for c, _, fmt in SEED_COLUMNS
        ]
        lines.append("| " + " | ".join(cells) + " |")
    md_path = write_markdown(out / "seeds.md", lines)
    return csv_path, md_path


def run_seeds(
    seeds,
    *,
    out: str,
    resume: bool = False,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
    **options,
) -> dict:
    """Train every seed of ``seeds`` into ``out/seed_<k>`` through the backend; returns the
    per-seed rows, the table paths and the batch's wall time [s]. ``options`` are the other
    keywords of :func:`truckgym.agents.train.run`."""
    from truckgym.eval.backend import check_backend, run_tasks

    seeds = check_seeds(seeds)
    backend, jobs = check_backend(backend, jobs, address)
    options = dict(options)
    if options.get("vec_env") is None and (backend == "ray" or jobs > 1):
        options["vec_env"] = "dummy"  # the seeds are the parallelism
    if len(seeds) > 1 or backend == "ray":
        options["progress"] = False  # the backend's bar counts the seeds
    root = Path(out)
    tasks = [SeedRun(s, str(root / f"seed_{s}"), resume, options) for s in seeds]
    t0 = time.perf_counter()
    rows = run_tasks(
        train_seed, tasks, backend=backend, jobs=jobs, address=address, desc="training seeds"
    )
    wall = time.perf_counter() - t0
    csv_path, md_path = write_table(rows, root)
    log.info("%d seed(s) trained in %.0f s -> %s", len(rows), wall, md_path)
    return {"seeds": rows, "csv": csv_path, "markdown": md_path, "wall_time_s": wall}


__all__ = ["SEED_COLUMNS", "SeedRun", "best_eval_return", "check_seeds", "run_seeds", "train_seed"]
