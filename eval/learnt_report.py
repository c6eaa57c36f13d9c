"""The report of ``truckgym learnt-limits``: ``report.md`` (the settled speeds per slope, the
policy's maximum slope per JTG design speed beside JTG D20's and the constant-speed sweep's) and
the figure ``learnt_limits.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.learnt_policy import vehicle_note


def plot_limits(path: Path, slope_rows: list[dict], sweep_limits: dict) -> Path:
    """``learnt_limits.png``: the policy's settled speed per slope (median, interquartile range,
    range over the seeds, failure rates) against JTG D20's design speed at its maximum grade
    and, with a sweep, the constant-speed sweep's maximum slope per speed."""
    plt = rp.pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    s = np.array([r["slope_pct"] for r in slope_rows])
    med = np.array([r["settled_median_kmh"] for r in slope_rows])
    for lo, hi, alpha, label in (
        ("settled_min_kmh", "settled_max_kmh", 0.15, "policy: range over seeds"),
        ("settled_p25_kmh", "settled_p75_kmh", 0.3, "policy: interquartile range"),
    ):
        ax.fill_between(
            s,
            [r[lo] for r in slope_rows],
            [r[hi] for r in slope_rows],
            color="tab:red",
            alpha=alpha,
            label=label,
        )
    ax.plot(s, med, "o-", color="tab:red", label="policy: median settled speed")
    for r in slope_rows:
        if r["failure_rate"] > 0:
            y = r["settled_median_kmh"] if math.isfinite(r["settled_median_kmh"]) else 10.0
            ax.annotate(
                f"{100 * r['failure_rate']:.0f} % failed",
                (r["slope_pct"], y),
                textcoords="offset points",
                xytext=(0, -14),
                ha="center",
                fontsize=7,
                color="tab:red",
            )
    jtg_rows, _ = tables.jtg_limits()
    ax.step(
        [j.max_grade_pct for j in jtg_rows],
        [j.design_speed for j in jtg_rows],
        "k-",
        where="post",
        label="JTG D20: design speed at its max grade",
    )
    ax.plot([j.max_grade_pct for j in jtg_rows], [j.design_speed for j in jtg_rows], "ks", ms=4)
    if sweep_limits:
        xs = [m.value for m in sweep_limits.values()]
        top = any(m.bound != "=" for m in sweep_limits.values())
        ax.plot(
            xs,
            list(sweep_limits),
            "d",
            color="tab:blue",
            mfc="none",
            label="constant-speed sweep: max slope per speed"
            + (" (≥ / <: the grid's end)" if top else ""),
        )
    ax.set_xlabel("slope [%]")
    ax.set_ylabel("speed [km/h]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Speed the policy settles at on the descent vs JTG D20", fontsize=9)
    return rp.save(fig, path)


def write_report(
    path, policy, slope_rows, limits, sweep_limits, rule, *, tol, rc, adh, seeds, wall, fig, sweep
) -> Path:
    """``report.md``: the policy and the road, the settled speeds per slope and, per JTG design
    speed, the policy's maximum slope beside JTG's and the sweep's."""
    jtg_rows, _ = tables.jtg_limits()
    L = ["# Learnt limits vs JTG D20", ""]
    L += [
        f"Policy: `{policy.path}` ({policy.algo}, "
        f"{'deterministic' if policy.deterministic else 'stochastic'} actions, observation "
        f"normalisation: {'vecnormalize.pkl' if policy.vecnormalize else 'none'}; env "
        f"arguments from its config and `--vehicle` / `--payload`: "
        f"{dict(policy.env_kwargs) or 'none'}). Truck: "
        f"{vehicle_note(policy.env_kwargs)}. Road: "
        f"`LongDownhillEnv`, class {rc or 'smooth'}, adhesion {adh}; {seeds} seed(s) per "
        f"slope; wall time {wall:.0f} s.",
        "",
        "Settled speed of a run: the median speed over the second half of the descent "
        "(front axle). A failure is any end but the road's end (the time limit included).",
        "",
    ]
    L += [
        rp.md_table(
            [
                "slope [%]",
                "median settled speed [km/h]",
                "interquartile [km/h]",
                "range [km/h]",
                "failure rate",
            ],
            [
                [
                    f"{r['slope_pct']:g}",
                    rp.fmt(r["settled_median_kmh"], 1),
                    f"{rp.fmt(r['settled_p25_kmh'], 1)}-{rp.fmt(r['settled_p75_kmh'], 1)}",
                    f"{rp.fmt(r['settled_min_kmh'], 1)}-{rp.fmt(r['settled_max_kmh'], 1)}",
                    f"{100 * r['failure_rate']:.0f} %",
                ]
                for r in slope_rows
            ],
        ),
        "",
    ]
    L += [
        "## Per JTG design speed",
        "",
        f"**Rule.** The policy holds design speed V on a slope when no run failed and its "
        f"median settled speed is at least V - {tol:g} km/h; its maximum slope for V is the "
        "steepest slope of the grid it holds, provided it holds every gentler grid slope. "
        "'≥ x': it holds the steepest grid slope; '< x': not even the gentlest. The sweep "
        f"column applies slope-table's rule ({rule.text()})"
        + (f" to `{sweep}`." if sweep else "; no sweep given (`--sweep slope_table.csv`)."),
        "",
    ]
    body = []
    for j in jtg_rows:
        m = limits[j.design_speed]
        s = sweep_limits.get(j.design_speed)
        body.append(
            [
                f"{j.design_speed:g}",
                f"{j.max_grade_pct:g}",
                m.text(),
                m.minus(j.max_grade_pct),
                s.text() if s else "-",
                m.minus_limit(s) if s else "-",
            ]
        )
    L += [
        rp.md_table(
            [
                "design speed [km/h]",
                "JTG max grade [%]",
                "policy max slope [%]",
                "policy - JTG [pp]",
                "sweep max slope [%]",
                "policy - sweep [pp]",
            ],
            body,
        ),
        "",
        f"JTG source: {tables.jtg_source_note()}.",
        "",
        f"![learnt limits]({fig.name})",
        "",
    ]
    path.write_text("\n".join(L) + "\n")
    return path


__all__ = ["plot_limits", "write_report"]
