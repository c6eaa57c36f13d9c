"""Plots of the agents package: the learning curve of a training run."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


def _monitor_rows(monitor_dir: Path) -> list[tuple[float, float, int]]:
    rows = []
    for path in sorted(monitor_dir.glob("*.monitor.csv")):
        with path.open() as fh:
            fh.readline()  # the JSON header line
            rows += [(float(r["t"]), float(r["r"]), int(r["l"])) for r in csv.DictReader(fh)]
    return sorted(rows)  # wall-clock order over the envs


def read_monitor(monitor_dir: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(cumulative env steps at each episode end, episode return) over every SB3 Monitor CSV of
    ``monitor_dir``, merged in wall-clock order. A resumed run's earlier parts
    (``monitor_until_{n}`` beside it, renamed by ``--resume``) come first."""
    monitor_dir = Path(monitor_dir)
    parts = sorted(
        monitor_dir.parent.glob(f"{monitor_dir.name}_until_*"),
        key=lambda p: int(p.name.rsplit("_", 1)[1]),
    )
    rows = [row for d in [*parts, monitor_dir] for row in _monitor_rows(d)]
    if not rows:
        return np.zeros(0), np.zeros(0)
    _, r, length = np.array(rows).T
    return np.cumsum(length), r


def read_evaluations(run_dir: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The seeded evaluations of a training run in training order, every ``--resume`` part
    included (``eval/evaluations_until_<n>.npz`` by n, then ``eval/evaluations.npz``): their agent
    steps (n,) and episode returns (n, episodes); empty arrays without any."""
    run_dir = Path(run_dir)
    files = sorted(
        run_dir.glob("eval/evaluations_until_*.npz"), key=lambda p: int(p.stem.rsplit("_", 1)[1])
    )
    files += [p for p in [run_dir / "eval" / "evaluations.npz"] if p.is_file()]
    ts, res = [], []
    for path in files:
        with np.load(path) as d:
            if d["results"].size:
                ts.append(np.asarray(d["timesteps"]))
                res.append(np.asarray(d["results"], dtype=float))
    if not ts:
        return np.zeros(0, dtype=int), np.zeros((0, 0))
    return np.concatenate(ts), np.concatenate(res)


def plot_learning_curve(
    run_dir: str | Path,
    out: str | Path | None = None,
    window: int = 20,
    repeat: int = 1,
    title: str | None = None,
) -> Path:
    """``learning_curve.png`` of a ``truckgym train`` output directory: training episode
    returns (and their running mean over ``window`` episodes) and the seeded evaluations'
    mean return with its spread, against env steps (``repeat``: env steps per agent step, for
    the evaluations' agent-step counts). ``ValueError`` without any episode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    steps, returns = read_monitor(run_dir / "monitor")
    ts, res = read_evaluations(run_dir)
    if steps.size == 0 and not ts.size:
        raise ValueError(f"no finished episode in {str(run_dir)!r}")
    fig, ax = plt.subplots(figsize=(7.0, 4.0), dpi=110)
    if steps.size:
        ax.plot(steps, returns, ".", ms=2.5, color="0.7", label="training episodes")
        w = min(window, steps.size)
        run = np.convolve(returns, np.ones(w) / w, mode="valid")
        ax.plot(steps[w - 1 :], run, color="C0", label=f"training, mean of {w}")
    if ts.size:
        mean, std = res.mean(axis=1), res.std(axis=1)
        label = f"evaluation ({res.shape[1]} seeded episodes, deterministic)"
        ax.errorbar(ts * repeat, mean, yerr=std, fmt="o-", color="C3", capsize=3, label=label)
    ax.set_xlabel("env steps")
    ax.set_ylabel("episode return")
    ax.set_title(run_dir.name if title is None else title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path = Path(out) if out is not None else run_dir / "learning_curve.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


__all__ = ["plot_learning_curve", "read_evaluations", "read_monitor"]
