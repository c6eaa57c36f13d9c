"""The benchmark's report: the summary per controller (means over its episodes, the IQM of the
return with its bootstrap interval, the long-descent safety counts), the per-seed table of a
learnt controller with several seeds, their Markdown and CSV forms, and the figure.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from truckgym.agents.statistics import (
    DEFAULT_REPS,
    DEFAULT_SEED,
    descent_counts,
    improvement_probability,
    iqm_interval,
    score_matrix,
)
from truckgym.envs.episode import FAILURES

#: summary columns: (CSV name, Markdown header, format)
COLUMNS = (
    ("controller", "controller", "{}"),
    ("episodes", "episodes", "{:d}"),
    ("completion_rate", "completed [%]", "{:.1f}"),
    ("mean_return", "mean return", "{:.2f}"),
    ("mean_speed_kmh", "mean speed [km/h]", "{:.1f}"),
    ("travel_time_s", "travel time [s]", "{:.1f}"),
    ("a_w_z", "cab a_w z [m/s^2]", "{:.3f}"),
    ("a_v", "cab a_v [m/s^2]", "{:.3f}"),
    ("max_ltr", "max LTR", "{:.3f}"),
    ("max_brake_temperature", "max brake T [C]", "{:.1f}"),
    ("failures", "failures", "{}"),
    ("time_limit", "time limit", "{:d}"),
    # the statistics over seeds x scenarios and the long-descent counts (appended)
    ("runs", "runs", "{:d}"),
    ("iqm_return", "IQM return", "{:.2f}"),
    ("iqm_return_low", "IQM 95% CI low", "{:.2f}"),
    ("iqm_return_high", "IQM 95% CI high", "{:.2f}"),
    ("finished_rate", "finished [%]", "{:.1f}"),
    ("brake_limit_violations", "brake T over limit", "{:d}"),
    ("brake_failures", "brake failures", "{:d}"),
    ("emergency_stops", "emergency stops", "{:d}"),
    ("stop_overruns", "stop overruns", "{:d}"),
    ("max_stop_overrun_m", "max stop overrun [m]", "{:.1f}"),
    # the interval of the runs-only bootstrap (rliable's default): the seeds' share alone
    ("iqm_runs_low", "IQM 95% CI over runs low", "{:.2f}"),
    ("iqm_runs_high", "IQM 95% CI over runs high", "{:.2f}"),
)
#: the probability-of-improvement table: (CSV name, header, format)
IMPROVEMENT_COLUMNS = (
    ("controller", "controller X", "{}"),
    ("other", "controller Y", "{}"),
    ("scenarios", "scenarios", "{:d}"),
    ("probability", "P(X > Y)", "{:.3f}"),
    ("probability_low", "95% CI low", "{:.3f}"),
    ("probability_high", "95% CI high", "{:.3f}"),
    ("wins", "scenarios X better", "{:d}"),
    ("losses", "scenarios X worse", "{:d}"),
)
#: the per-seed table of the controllers with several runs: (CSV name, header, format)
SEED_COLUMNS = (
    ("controller", "controller", "{}"),
    ("run", "run", "{:d}"),
    ("run_spec", "model", "{}"),
    ("episodes", "episodes", "{:d}"),
    ("iqm_return", "IQM return", "{:.2f}"),
    ("iqm_return_low", "IQM 95% CI low", "{:.2f}"),
    ("iqm_return_high", "IQM 95% CI high", "{:.2f}"),
    ("mean_return", "mean return", "{:.2f}"),
    ("completion_rate", "completed [%]", "{:.1f}"),
    ("finished_rate", "finished [%]", "{:.1f}"),
    ("brake_failures", "brake failures", "{:d}"),
    ("stop_overruns", "stop overruns", "{:d}"),
)


def summarise(
    rows: list[dict],
    controllers: list[str],
    *,
    reps: int = DEFAULT_REPS,
    bootstrap_seed: int = DEFAULT_SEED,
) -> list[dict]:
    """One summary row per controller (raw numbers; :func:`format_row` formats them): the
    means over its episodes, and the IQM of the return over runs x scenarios with its
    stratified-bootstrap interval (:mod:`truckgym.agents.statistics`, ``reps`` samples,
    seeded by ``bootstrap_seed``)."""
    out = []
    for spec in controllers:
        mine = [r for r in rows if r["controller"] == spec]
        scores = score_matrix(mine)
        point, lo, hi = iqm_interval(scores, reps=reps, seed=bootstrap_seed)
        _, runs_lo, runs_hi = iqm_interval(
            scores, reps=reps, seed=bootstrap_seed, task_bootstrap=False
        )
        done = [r for r in mine if r["completed"]]
        fails = {k: sum(r["end"] == k for r in mine) for k in FAILURES}
        out.append(
            {
                "controller": spec,
                "episodes": len(mine),
                "completion_rate": 100.0 * len(done) / len(mine),
                "mean_return": float(np.mean([r["return"] for r in mine])),
                "mean_speed_kmh": float(np.mean([r["mean_speed_kmh"] for r in mine])),
                "travel_time_s": (
                    float(np.mean([r["travel_time_s"] for r in done])) if done else float("nan")
                ),
                "a_w_z": float(np.mean([r["a_w_z"] for r in mine])),
                "a_v": float(np.mean([r["a_v"] for r in mine])),
                "max_ltr": float(max(r["max_ltr"] for r in mine)),
                "max_brake_temperature": float(max(r["max_brake_temperature"] for r in mine)),
                "failures": ", ".join(f"{k} {n}" for k, n in fails.items() if n) or "-",
                "time_limit": sum(r["end"] == "time_limit" for r in mine),
                "runs": len({r["run"] for r in mine}),
                "iqm_return": point,
                "iqm_return_low": lo,
                "iqm_return_high": hi,
                **descent_counts(mine),
                "iqm_runs_low": runs_lo,
                "iqm_runs_high": runs_hi,
            }
        )
    return out


def improvement_table(
    rows: list[dict],
    controllers: list[str],
    *,
    reps: int = DEFAULT_REPS,
    bootstrap_seed: int = DEFAULT_SEED,
) -> list[dict]:
    """P(X > Y) with its interval (:func:`~truckgym.agents.statistics.improvement_probability`)
    for every controller X with several runs (a learnt controller's seeds) against every other
    controller Y, scenario by scenario over the scenarios both drove; and the number of
    scenarios on which X's mean return over its runs is above (below) Y's."""
    out = []
    by = {c: [r for r in rows if r["controller"] == c] for c in controllers}
    for x in controllers:
        if len({r["run"] for r in by[x]}) < 2:
            continue
        for y in controllers:
            if y == x:
                continue
            tasks = sorted({r["scenario"] for r in by[x]} & {r["scenario"] for r in by[y]})
            if not tasks:
                continue
            sx = score_matrix([r for r in by[x] if r["scenario"] in tasks])
            sy = score_matrix([r for r in by[y] if r["scenario"] in tasks])
            p, lo, hi = improvement_probability(sx, sy, reps=reps, seed=bootstrap_seed)
            dx, dy = sx.mean(axis=0), sy.mean(axis=0)
            out.append(
                {
                    "controller": x,
                    "other": y,
                    "scenarios": len(tasks),
                    "probability": p,
                    "probability_low": lo,
                    "probability_high": hi,
                    "wins": int(np.sum(dx > dy)),
                    "losses": int(np.sum(dx < dy)),
                }
            )
    return out


def seed_table(
    rows: list[dict],
    controllers: list[str],
    *,
    reps: int = DEFAULT_REPS,
    bootstrap_seed: int = DEFAULT_SEED,
) -> list[dict]:
    """One row per run of every controller with more than one (a learnt controller's seeds):
    its IQM over the scenarios with the interval of a bootstrap over them, its mean return,
    completion, finished rate, brake failures and stop overruns."""
    out = []
    for spec in controllers:
        mine = [r for r in rows if r["controller"] == spec]
        runs = sorted({r["run"] for r in mine})
        if len(runs) < 2:
            continue
        for run in runs:
            rr = [r for r in mine if r["run"] == run]
            point, lo, hi = iqm_interval(score_matrix(rr), reps=reps, seed=bootstrap_seed)
            counts = descent_counts(rr)
            out.append(
                {
                    "controller": spec,
                    "run": run,
                    "run_spec": rr[0]["run_spec"],
                    "episodes": len(rr),
                    "iqm_return": point,
                    "iqm_return_low": lo,
                    "iqm_return_high": hi,
                    "mean_return": float(np.mean([r["return"] for r in rr])),
                    "completion_rate": 100.0 * sum(r["completed"] for r in rr) / len(rr),
                    "finished_rate": counts["finished_rate"],
                    "brake_failures": counts["brake_failures"],
                    "stop_overruns": counts["stop_overruns"],
                }
            )
    return out


def vehicles(rows: list[dict]) -> str:
    """The vehicles the episodes drove, each with its payload (or payload range)."""
    out = []
    for name in sorted({r["vehicle"] for r in rows}):
        f = [r["payload"] for r in rows if r["vehicle"] == name]
        lo, hi = min(f), max(f)
        out.append(f"`{name}` at payload {lo:g}" + (f"-{hi:g}" if hi > lo else ""))
    return ", ".join(out)


def format_row(row: dict, columns=COLUMNS) -> dict[str, str]:
    return {name: fmt.format(row[name]) for name, _, fmt in columns}


def markdown_table(summary: list[dict], columns=COLUMNS) -> str:
    head = [h for _, h, _ in columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in summary:
        f = format_row(row, columns)
        lines.append("| " + " | ".join(f[name] for name, _, _ in columns) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def plot(rows: list[dict], controllers: list[str], path: Path) -> Path:
    """Return, mean speed and max brake temperature against the slope (LongDownhill
    scenarios, mean over classes and surfaces), seat a_v by roughness class (all)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10.0, 7.0), dpi=100)
    panels = (
        ("return", "episode return"),
        ("mean_speed_kmh", "mean speed [km/h]"),
        ("max_brake_temperature", "max brake temperature [C]"),
    )
    sloped = [r for r in rows if r["slope"] != ""]
    for ax, (key, ylabel) in zip(axes.flat[:3], panels, strict=True):
        for c in controllers:
            mine = [r for r in sloped if r["controller"] == c]
            slopes = sorted({float(r["slope"]) for r in mine})
            ys = [np.mean([r[key] for r in mine if float(r["slope"]) == s]) for s in slopes]
            ax.plot([100 * s for s in slopes], ys, "o-", label=c)
        ax.set_xlabel("descent slope [%] (LongDownhill)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    ax = axes.flat[3]
    classes = sorted({r["roughness_class"] for r in rows if r["roughness_class"] != ""})
    width = 0.8 / max(1, len(controllers))
    for i, c in enumerate(controllers):
        ys = [
            np.mean([r["a_v"] for r in rows if r["controller"] == c and r["roughness_class"] == k])
            for k in classes
        ]
        ax.bar(np.arange(len(classes)) + i * width, ys, width, label=c)
    ax.set_xticks(np.arange(len(classes)) + 0.4 - width / 2, classes)
    ax.set_xlabel("ISO 8608 class (all scenarios)")
    ax.set_ylabel("seat a_v [m/s^2]")
    ax.grid(alpha=0.3, axis="y")
    axes.flat[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


__all__ = [
    "COLUMNS",
    "SEED_COLUMNS",
    "format_row",
    "markdown_table",
    "plot",
    "seed_table",
    "summarise",
    "vehicles",
    "write_csv",
]
