"""Ship a reference policy from several training seeds (``truckgym publish-reference``).

An RL result is a distribution over seeds (Agarwal et al. 2021, the reason ``rliable`` is in
the benchmark), so a reference policy is trained with several seeds and the one shipped is
chosen on a **validation** suite (``long_downgrade_validation`` in ``assets/agents/suites.yaml``:
episodes of the training distribution with their own seeds and combinations), never on the
held-out suite the benchmark reports: the choice must not see the episodes it is judged on.

Given the ``truckgym train`` output directories of the seeds (each finished: ``model.zip``
beside its ``config.yaml``), :func:`run`

1. reads each seed's training cost from its logs, every ``--resume`` part included: agent and
   env steps, wall time (SB3's ``time/time_elapsed`` at the end of each part), env steps per
   second, episodes, and the agent steps trained after the last checkpoint of a part that was
   stopped (thrown away by the resume, but paid for);
2. runs every seed's final model on the validation suite through :func:`truckgym.agents.
   benchmark.run` (one controller with one run per seed; episodes already logged in
   ``OUT/validation/episodes.jsonl`` for the same models are reused) and takes the seed with
   the highest IQM return there (ties: the lower seed);
3. writes ``OUT``: the chosen seed's ``model.zip``, ``vecnormalize.pkl`` and ``config.yaml``
   (its header lists every command that produced the directory), ``seeds/seed_<k>/`` with each
   seed's model, config and logs (progress CSVs, monitor CSVs, evaluations), ``seeds.csv`` /
   ``seeds.md`` (the per-seed table: cost, the training evaluations, the validation IQM with
   its 95 % interval), ``validation/`` (the benchmark's own output), ``learning_curves.png``
   (every seed) and ``README.md``.
"""

from __future__ import annotations

import argparse
import csv
import logging
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

log = logging.getLogger(__name__)

DEFAULT_SUITE = "long_downgrade_validation"

#: the per-seed table of a reference: (column, Markdown header, format)
COLUMNS = (
    ("seed", "seed", "{:d}"),
    ("agent_steps", "agent steps", "{:d}"),
    ("env_steps", "env steps", "{:d}"),
    ("discarded_agent_steps", "discarded agent steps", "{:d}"),
    ("parts", "parts", "{:d}"),
    ("wall_time_s", "wall time [s]", "{:.0f}"),
    ("env_steps_per_s", "env steps/s", "{:.0f}"),
    ("episodes", "episodes", "{:d}"),
    ("last_eval_return", "last training eval", "{:.2f}"),
    ("best_eval_return", "best training eval", "{:.2f}"),
    ("validation_iqm", "validation IQM", "{:.2f}"),
    ("validation_iqm_low", "IQM 95% CI low", "{:.2f}"),
    ("validation_iqm_high", "IQM 95% CI high", "{:.2f}"),
    ("validation_completion", "validation completed [%]", "{:.1f}"),
    ("shipped", "shipped", "{}"),
)


@dataclass(frozen=True)
class Part:
    """One ``truckgym train`` invocation of a seed: from ``start`` agent steps (the checkpoint
    it resumed from, 0 for the first) to ``end``, in ``wall_s`` seconds."""

    start: int  # [agent steps]
    end: int  # [agent steps]
    wall_s: float  # [s]


def _last_row(path: Path) -> dict:
    last = None
    with path.open(newline="") as fh:
        for row in csv.DictReader(fh):
            if row.get("time/total_timesteps"):
                last = row
    if last is None:
        raise ValueError(f"{str(path)!r} has no logged iteration")
    return last


def training_parts(run_dir: Path) -> list[Part]:
    """The parts of a training run, in order, from its ``progress*.csv`` files
    (``progress_until_<n>.csv``: a part that a ``--resume`` from the checkpoint at n ended)."""
    earlier = sorted(
        run_dir.glob("progress_until_*.csv"), key=lambda p: int(p.stem.rsplit("_", 1)[1])
    )
    files = [*earlier, run_dir / "progress.csv"]
    if not files[-1].is_file():
        raise ValueError(f"{str(files[-1])!r} does not exist: not a truckgym train directory")
    parts, start = [], 0
    for k, path in enumerate(files):
        row = _last_row(path)
        parts.append(
            Part(start, int(float(row["time/total_timesteps"])), float(row["time/time_elapsed"]))
        )
        if k < len(earlier):
            start = int(path.stem.rsplit("_", 1)[1])  # the next part resumed from here
    return parts


def seed_cost(run_dir: Path) -> dict:
    """A finished seed's training cost and training evaluations (see the module docstring)."""
    from truckgym.agents.config import TrainConfig
    from truckgym.agents.plots import read_evaluations, read_monitor
    from truckgym.agents.train_seeds import best_eval_return

    cfg = TrainConfig.load(run_dir / "config.yaml")
    parts = training_parts(run_dir)
    trained = sum(p.end - p.start for p in parts)  # [agent steps] every part's own
    wall = sum(p.wall_s for p in parts)  # [s]
    final = parts[-1].end
    repeat = int(cfg.action_repeat)
    steps, _ = read_monitor(run_dir / "monitor")
    _, res = read_evaluations(run_dir)  # every part: the last part may have had none
    last = float(np.mean(res[-1])) if res.size else float("nan")
    return {
        "seed": int(cfg.seed),
        "agent_steps": final,
        "env_steps": final * repeat,
        "discarded_agent_steps": trained - final,
        "parts": len(parts),
        "wall_time_s": wall,
        "env_steps_per_s": trained * repeat / wall if wall > 0 else float("nan"),
        "episodes": int(steps.size),
        "last_eval_return": last,
        "best_eval_return": best_eval_return(run_dir),
    }


#: the ``truckgym train`` options a command repeats when the run's value is not the
#: hyperparameter file's: (TrainConfig field, option)
_OPTIONS = (
    ("timesteps", "--timesteps"),
    ("n_envs", "--n-envs"),
    ("eval_freq", "--eval-freq"),
    ("eval_episodes", "--eval-episodes"),
    ("checkpoint_freq", "--checkpoint-freq"),
    ("vec_env", "--vec-env"),
    ("action_repeat", "--action-repeat"),
)


def train_commands(run_dir: Path, cfg) -> list[str]:
    """The ``truckgym train`` commands that produced ``run_dir``, one per part, with every
    option of :data:`_OPTIONS` whose value differs from the packaged hyperparameter file's
    (a run from another file names it with ``--config``)."""
    from truckgym.agents.config import resolve_config

    base = (
        f"truckgym train --algo {cfg.algo} --env {cfg.env} --seed {cfg.seed} "
        f"--out runs/{cfg.algo}_{cfg.env.split('/')[-1]}/seed_{cfg.seed}"
    )
    packaged = not cfg.source or str(cfg.source).startswith("truckgym.assets/")
    if not packaged:
        base += f" --config {cfg.source}"
    try:
        default = resolve_config(cfg.algo, cfg.env, config=None if packaged else cfg.source)
    except (OSError, ValueError):  # the file is gone: every option, as the run had it
        default = None
    for name, flag in _OPTIONS:
        value = getattr(cfg, name)
        if default is None or value != getattr(default, name):
            base += f" {flag} {value}"
    for name, flag in (("hyperparams", "--hyperparams"), ("env_kwargs", "--env-kwargs")):
        given, filed = dict(getattr(cfg, name)), {} if default is None else getattr(default, name)
        changed = {k: v for k, v in given.items() if k not in filed or filed[k] != v}
        if changed:  # one YAML flow mapping, quoted for the shell
            base += f" {flag} '{yaml.safe_dump(changed, default_flow_style=True).strip()}'"
    parts = training_parts(run_dir)
    return [base] + [f"{base} --resume" for _ in parts[1:]]


def _check_runs(runs) -> list[Path]:
    if isinstance(runs, (str, Path)):
        runs = [runs]
    dirs = [Path(r) for r in runs]
    if not dirs:
        raise ValueError("runs must name at least one truckgym train output directory")
    for d in dirs:
        for name in ("model.zip", "config.yaml", "progress.csv"):
            if not (d / name).is_file():
                raise ValueError(f"runs: {str(d / name)!r} does not exist (an unfinished seed?)")
    from truckgym.agents.config import TrainConfig

    cfgs = [TrainConfig.load(d / "config.yaml") for d in dirs]
    for name in ("algo", "env", "env_kwargs", "hyperparams", "action_repeat", "timesteps"):
        values = {yaml.safe_dump(getattr(c, name)) for c in cfgs}
        if len(values) > 1:
            raise ValueError(f"runs: the seeds differ in {name}; a reference is one configuration")
    seeds = [int(c.seed) for c in cfgs]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"runs: seeds {seeds} repeat")
    return dirs


def _copy_seed(src: Path, dst: Path) -> None:
    dst.mkdir(parents=True, exist_ok=True)
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml", "learning_curve.png"):
        if (src / name).is_file():
            shutil.copy2(src / name, dst / name)
    for path in src.glob("progress*.csv"):
        shutil.copy2(path, dst / path.name)
    for mon in [src / "monitor", *src.glob("monitor_until_*")]:
        if mon.is_dir():
            shutil.copytree(mon, dst / mon.name, dirs_exist_ok=True)
    if (src / "eval").is_dir():
        (dst / "eval").mkdir(exist_ok=True)
        for path in (src / "eval").glob("evaluations*.npz"):
            shutil.copy2(path, dst / "eval" / path.name)


def plot_seed_curves(run_dirs: list[Path], out: Path, window: int = 20) -> Path:
    """Every seed's training return (running mean over ``window`` episodes) and its seeded
    evaluations, against env steps, in one figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from truckgym.agents.config import TrainConfig
    from truckgym.agents.plots import read_evaluations, read_monitor

    fig, ax = plt.subplots(figsize=(7.5, 4.2), dpi=110)
    for k, d in enumerate(run_dirs):
        cfg = TrainConfig.load(d / "config.yaml")
        colour = f"C{k % 10}"
        steps, returns = read_monitor(d / "monitor")
        if steps.size:
            w = min(window, steps.size)
            mean = np.convolve(returns, np.ones(w) / w, mode="valid")
            ax.plot(steps[w - 1 :], mean, color=colour, alpha=0.5, lw=1.0)
        ts, res = read_evaluations(d)  # in training order: no sorting needed
        if ts.size:
            ax.plot(
                ts * int(cfg.action_repeat),
                res.mean(axis=1),
                "o-",
                color=colour,
                ms=4,
                label=f"seed {cfg.seed}: evaluation",
            )
    ax.plot([], [], color="0.4", alpha=0.5, label=f"training, mean of {window} episodes")
    ax.set_xlabel("env steps")
    ax.set_ylabel("episode return")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def run(
    runs,
    out: str,
    suite: str = DEFAULT_SUITE,
    jobs: int = 2,
    progress: bool = True,
    *,
    scenarios: int | None = None,
) -> dict:
    """Choose and ship the best-on-validation seed of ``runs`` into ``out``; the per-seed rows,
    the chosen seed and the paths written."""
    from truckgym.agents import benchmark
    from truckgym.agents.benchmark_report import markdown_table, write_csv
    from truckgym.agents.config import TrainConfig

    dirs = _check_runs(runs)
    rows = [seed_cost(d) for d in dirs]
    out_dir = Path(out)
    spec = "sb3:" + "+".join(str((d / "model.zip").resolve()) for d in dirs)
    res = benchmark.run(
        controllers=[spec],
        suite=suite,
        jobs=jobs,
        out=str(out_dir / "validation"),
        progress=progress,
        scenarios=scenarios,
        # the episodes already in validation/episodes.jsonl under the same key (same models,
        # suite seeds, versions) are reused: a stopped or repeated publish drives only the rest
        resume=True,
    )
    per_run = {r["run"]: r for r in res["seeds"]}
    if len(dirs) == 1:  # the benchmark's seed table needs two runs; one run is its summary
        per_run = {0: res["summary"][0]}
    for k, row in enumerate(rows):
        v = per_run[k]
        row["validation_iqm"] = float(v["iqm_return"])
        row["validation_iqm_low"] = float(v["iqm_return_low"])
        row["validation_iqm_high"] = float(v["iqm_return_high"])
        row["validation_completion"] = float(v["completion_rate"])
    best = max(range(len(rows)), key=lambda k: (rows[k]["validation_iqm"], -rows[k]["seed"]))
    for k, row in enumerate(rows):
        row["shipped"] = "yes" if k == best else ""
    src = dirs[best]
    cfg = TrainConfig.load(src / "config.yaml")
    for d, row in zip(dirs, rows, strict=True):
        _copy_seed(d, out_dir / "seeds" / f"seed_{row['seed']}")
    for name in ("model.zip", "vecnormalize.pkl"):
        if (src / name).is_file():
            shutil.copy2(src / name, out_dir / name)
    commands = []
    for d in dirs:
        commands += train_commands(d, TrainConfig.load(d / "config.yaml"))
    seeds_arg = " ".join(f"runs/{cfg.algo}_{cfg.env.split('/')[-1]}/seed_{r['seed']}" for r in rows)
    commands.append(f"truckgym publish-reference --runs {seeds_arg} --suite {suite} --out {out}")
    header = [
        f"# Reference {cfg.algo.upper()} policy for {cfg.env}: seed {cfg.seed} of "
        f"{', '.join(str(r['seed']) for r in rows)}, the best IQM return on the {suite} suite.",
        "# Produced by (each seed's parts in order, then the choice):",
        *(f"#   {c}" for c in commands),
    ]
    text = (src / "config.yaml").read_text()
    (out_dir / "config.yaml").write_text("\n".join(header) + "\n" + text)
    write_csv(out_dir / "seeds.csv", [{c: r[c] for c, _, _ in COLUMNS} for r in rows])
    table = markdown_table(rows, COLUMNS)
    curves = plot_seed_curves(dirs, out_dir / "learning_curves.png")
    total_wall = sum(r["wall_time_s"] for r in rows)
    total_env = sum(
        (r["agent_steps"] + r["discarded_agent_steps"]) * int(cfg.action_repeat) for r in rows
    )
    lines = [
        f"# Reference {cfg.algo.upper()} policy, {cfg.env}",
        "",
        f"Seed {cfg.seed} of {len(rows)}, chosen by the highest IQM return on the `{suite}` suite "
        f"({len(res['rows']) // len(rows)} scenarios, one episode each; `validation/`). The "
        "held-out suite played no part in the choice.",
        "",
        table,
        "",
        f"Training cost, all seeds: {total_env:,} env steps in {total_wall:,.0f} s "
        f"({total_env / total_wall:.0f} env steps/s per seed on average). Discarded agent steps: "
        "trained after a stopped part's last checkpoint and thrown away by the resume. Training "
        "evaluations: each seed's own seeded episodes (seed + 10000), so they compare a seed's "
        "checkpoints, not the seeds.",
        "",
        "Produced by:",
        "",
        "```bash",
        *commands,
        "```",
        "",
    ]
    (out_dir / "seeds.md").write_text(f"# Seeds\n\n{table}")
    (out_dir / "README.md").write_text("\n".join(lines))
    log.info("shipped seed %d into %s\n%s", cfg.seed, out_dir, table)
    return {
        "rows": rows,
        "best_seed": int(cfg.seed),
        "paths": {
            "out": out_dir,
            "readme": out_dir / "README.md",
            "seeds": out_dir / "seeds.csv",
            "curves": curves,
            "validation": res["paths"]["summary_md"],
        },
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--runs", nargs="+", required=True, help="the seeds' truckgym train output directories"
    )
    parser.add_argument("--out", required=True, help="the reference directory to write")
    parser.add_argument(
        "--suite", default=DEFAULT_SUITE, help="the validation suite that chooses the seed"
    )
    parser.add_argument(
        "--scenarios", type=int, default=None, help="only N scenarios of the suite, spread evenly"
    )
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (1: in process)")
    parser.add_argument(
        "--no-progress", dest="progress", action="store_false", help="no progress bar"
    )


__all__ = [
    "COLUMNS",
    "DEFAULT_SUITE",
    "Part",
    "plot_seed_curves",
    "run",
    "seed_cost",
    "training_parts",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
