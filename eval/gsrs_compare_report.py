"""The report of ``truckgym gsrs-compare``: the rows and traces of every run
(:func:`~truckgym.eval.gsrs_compare_mechanisms.cell_rows`), written as ``gsrs_compare.csv`` and
``gsrs_compare_trace.csv``, the Markdown ``report.md`` (GSRS beside our drums, both sides'
heat capacity and cooling, the difference by mechanism) and the figures ``gsrs_compare.png``
(temperatures against distance) and ``gsrs_compare_mechanisms.png`` (the decomposition at the
longest length).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from truckgym.eval import report as rp
from truckgym.eval.gsrs_compare_mechanisms import TERM_LABELS, TERMS, cell_rows, trace_rows
from truckgym.eval.gsrs_model import GsrsConstants, default_constants

log = logging.getLogger("truckgym.eval.gsrs_compare")

#: columns of gsrs_compare.csv
COLUMNS = (
    "vehicle",
    "payload",
    "gross_mass_kg",
    "weight_lb",
    "grade",
    "speed_kmh",
    "length_km",
    "speed_mph",
    "length_mi",
    "outcome",
    "mean_speed_kmh",
    "min_speed_kmh",
    "max_speed_kmh",
    "gear",
    "max_lateral_m",
    "t_gsrs_f",
    "t_mean_f",
    "t_max_f",
    "diff_mean_f",
    "diff_max_f",
    "t_gsrs_c",
    "t_mean_c",
    "t_max_c",
    "hottest_drum",
    "fade_min",
    "brake_failed",
    "p_grade_gsrs_kw",
    "p_drag_gsrs_kw",
    "p_engine_gsrs_kw",
    "p_brake_gsrs_kw",
    "p_grade_kw",
    "p_aero_kw",
    "p_rolling_kw",
    "p_tire_slip_kw",
    "p_engine_kw",
    "p_exhaust_kw",
    "p_other_kw",
    "p_brake_kw",
    "c_gsrs_kj_k",
    "c_kj_k",
    "g_gsrs_w_k",
    "g_conv_w_k",
    "g_rad_w_k",
    "g_w_k",
    "tau_gsrs_min",
    "tau_min",
    "dt_grade_f",
    "dt_drag_f",
    "dt_engine_f",
    "dt_other_f",
    "dt_power_f",
    "dt_capacity_f",
    "dt_cooling_f",
    "dt_residual_f",
    "dt_spread_f",
    "t_lumped_f",
    "wall_time_s",
)
TRACE_COLUMNS = (
    "grade",
    "speed_kmh",
    "distance_km",
    "time_s",
    "speed_kmh_now",
    "gear",
    "t_mean_f",
    "t_max_f",
    "t_gsrs_f",
)


def _f0(x) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.0f}"


def _signed(x) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:+.0f}"


def side_by_side(rows, lengths_km) -> str:
    """Per (grade, speed) and length: T_GSRS / our mean (difference) / our hottest
    (difference) [F]."""
    by = {(r["grade"], r["speed_kmh"], r["length_km"]): r for r in rows}
    cells = sorted({(r["grade"], r["speed_kmh"]) for r in rows})
    headers = ("grade", "speed [km/h]", *(f"L = {x:g} km" for x in lengths_km))
    body = []
    for g, v in cells:
        line = [f"{100 * g:g} %", f"{v:g}"]
        for x in lengths_km:
            r = by.get((g, v, x))
            if r is None or "t_mean_f" not in r:
                line.append("-" if r is None else r["outcome"])
                continue
            line.append(
                f"{_f0(r['t_gsrs_f'])} / {_f0(r['t_mean_f'])} "
                f"({_signed(r['diff_mean_f'])}) / {_f0(r['t_max_f'])} "
                f"({_signed(r['diff_max_f'])})"
            )
        body.append(line)
    return rp.md_table(headers, body)


def mechanism_table(rows, length_km: float | None = None) -> str:
    """The decomposition [F] and both sides' terms, per cell at ``length_km`` (default: every
    cell whose mean or hottest drum differs from GSRS by more than 30 F)."""
    sel = [
        r
        for r in rows
        if "t_mean_f" in r
        and (
            r["length_km"] == length_km
            if length_km is not None
            else max(abs(r["diff_mean_f"]), abs(r["diff_max_f"])) > 30.0
        )
    ]
    headers = (
        "grade",
        "speed [km/h]",
        "L [km]",
        "T_GSRS [F]",
        "T_mean - T_GSRS [F]",
        *TERM_LABELS,
        "spread (hottest - mean)",
        "P_b GSRS / ours [kW]",
        "engine brake GSRS / ours (engine + exhaust) [kW]",
        "drag GSRS / ours (aero + rolling) [kW]",
    )
    body = []
    for r in sel:
        body.append(
            (
                f"{100 * r['grade']:g} %",
                f"{r['speed_kmh']:g}",
                f"{r['length_km']:g}",
                _f0(r["t_gsrs_f"]),
                _signed(r["diff_mean_f"]),
                *(_signed(r[t]) for t in TERMS),
                _signed(r["dt_spread_f"]),
                f"{r['p_brake_gsrs_kw']:.0f} / {r['p_brake_kw']:.0f}",
                f"{r['p_engine_gsrs_kw']:.0f} / {r['p_engine_kw']:.0f} + {r['p_exhaust_kw']:.0f}",
                f"{r['p_drag_gsrs_kw']:.0f} / {r['p_aero_kw']:.0f} + {r['p_rolling_kw']:.0f}",
            )
        )
    return rp.md_table(headers, body)


def thermal_table(rows, length_km: float) -> str:
    """Heat capacity and cooling of both sides per speed (they do not depend on the grade in
    GSRS; ours at the hottest grade's run, the conductance depends on the temperature)."""
    sel = {}
    for r in rows:
        if "t_mean_f" in r and r["length_km"] == length_km:
            sel[r["speed_kmh"]] = r  # the last (steepest) grade wins
    headers = (
        "speed [km/h]",
        "C GSRS / ours [kJ/K]",
        "G GSRS / ours: convection + radiation [W/K]",
        "time constant C/G GSRS / ours [min]",
        "grade of our run",
    )
    body = [
        (
            f"{v:g}",
            f"{r['c_gsrs_kj_k']:.0f} / {r['c_kj_k']:.0f}",
            f"{r['g_gsrs_w_k']:.0f} / {r['g_conv_w_k']:.0f} + {r['g_rad_w_k']:.0f}",
            f"{r['tau_gsrs_min']:.1f} / {r['tau_min']:.1f}",
            f"{100 * r['grade']:g} %",
        )
        for v, r in sorted(sel.items())
    ]
    return rp.md_table(headers, body)


def markdown(rows, lengths_km, info: dict) -> str:
    long = max(lengths_km)
    parts = [
        "# Our brake thermal model against GSRS",
        "",
        f"`{info['vehicle']}` at {info['weight_lb']:g} lb ({info['gross_mass_kg']:.0f} kg, "
        f"payload {info['payload']:.4f}), drums from {info['t0_f']:g} F, ambient "
        f"{info['ambient_f']:g} F, constant speed on constant-grade planes, gear held, cruise "
        "controller (exhaust brake first, drums for the rest), no retarder. GSRS: "
        "`truckgym.eval.gsrs` at the same weight, T_0 and ambient, at the exact speed in mph "
        "(not rounded to whole mph).",
        "",
        "## Bottom-of-grade drum temperature [F]: GSRS / our mean (diff) / our hottest (diff)",
        "",
        side_by_side(rows, lengths_km),
        "",
        f"## Heat capacity and cooling (L = {long:g} km)",
        "",
        thermal_table(rows, long),
        "",
        f"## The difference by mechanism at L = {long:g} km [F]",
        "",
        "Power terms at GSRS's thermal constants (grade, drag, engine brake, other losses), "
        "then GSRS's heat capacity replaced by ours, then its cooling conductance; the residual "
        "is the simulation against the lumped model with all our terms.",
        "",
        mechanism_table(rows, long),
        "",
        "## Every cell differing by more than 30 F",
        "",
        mechanism_table(rows),
        "",
    ]
    return "\n".join(parts)


def figures(rows, traces, out_path: Path, lengths_km) -> list[Path]:
    """``gsrs_compare.png`` (T against distance per grade) and
    ``gsrs_compare_mechanisms.png`` (the decomposition at the longest length)."""
    plt = rp.pyplot()
    grades = sorted({r["grade"] for r in traces})
    speeds = sorted({r["speed_kmh"] for r in traces})
    ncol = min(3, len(grades))
    nrow = math.ceil(len(grades) / ncol)
    fig, axes = plt.subplots(
        nrow, ncol, figsize=(4.6 * ncol, 3.6 * nrow), squeeze=False, sharey=True
    )
    colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, max(len(speeds), 1)))
    for ax, g in zip(axes.flat, grades, strict=False):
        for col, v in zip(colors, speeds, strict=True):
            tr = [r for r in traces if r["grade"] == g and r["speed_kmh"] == v]
            if not tr:
                continue
            x = [r["distance_km"] for r in tr]
            ax.plot(
                x, [r["t_mean_f"] for r in tr], color=col, lw=1.6, label=f"{v:g} km/h ours, mean"
            )
            ax.plot(
                x,
                [r["t_max_f"] for r in tr],
                color=col,
                lw=0.9,
                ls="--",
                label=f"{v:g} km/h ours, hottest",
            )
            ax.plot(
                x, [r["t_gsrs_f"] for r in tr], color=col, lw=1.2, ls=":", label=f"{v:g} km/h GSRS"
            )
        ax.axhline(500.0, color="0.5", lw=0.8)
        ax.set_title(f"{100 * g:g} % downgrade")
        ax.set_xlabel("distance from the top [km]")
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("brake temperature [F]")
    for ax in list(axes.flat)[len(grades) :]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(
        handles,
        labels,
        loc="lower center",
        ncol=min(4, len(speeds)) * 1,
        fontsize=7,
        bbox_to_anchor=(0.5, -0.02 - 0.035 * len(speeds)),
    )
    fig.suptitle(
        "Drum temperature down constant grades: ours (mean solid, hottest dashed) and "
        "GSRS (dotted); grey: GSRS's 500 F limit",
        fontsize=9,
    )
    fig.tight_layout()
    paths = [rp.save(fig, out_path / "gsrs_compare.png")]

    long = max(lengths_km)
    sel = sorted(
        (r for r in rows if "t_mean_f" in r and r["length_km"] == long),
        key=lambda r: (r["grade"], r["speed_kmh"]),
    )
    fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * len(sel) + 2.0), 4.2))
    idx = np.arange(len(sel))
    pos, neg = np.zeros(len(sel)), np.zeros(len(sel))
    cmap = plt.get_cmap("tab10")
    for j, (term, label) in enumerate(zip(TERMS, TERM_LABELS, strict=True)):
        vals = np.array([r[term] for r in sel])
        bottom = np.where(vals >= 0.0, pos, neg)
        ax.bar(idx, vals, 0.7, bottom=bottom, color=cmap(j), label=label)
        pos += np.maximum(vals, 0.0)
        neg += np.minimum(vals, 0.0)
    ax.plot(idx, [r["diff_mean_f"] for r in sel], "k_", ms=14, mew=2, label="T_mean - T_GSRS")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(idx, [f"{100 * r['grade']:g}%\n{r['speed_kmh']:g}" for r in sel], fontsize=7)
    ax.set_xlabel("grade and speed [km/h]")
    ax.set_ylabel("contribution to T_mean - T_GSRS [F]")
    ax.set_title(f"Why our mean drum differs from GSRS, L = {long:g} km", fontsize=9)
    ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    ax.grid(axis="y", alpha=0.3)
    paths.append(rp.save(fig, out_path / "gsrs_compare_mechanisms.png"))
    return paths


def write_outputs(
    sims,
    lengths_m,
    info: dict,
    out_path: Path,
    img: Path | None = None,
    constants: GsrsConstants | None = None,
) -> dict:
    """The rows, traces, CSVs, ``report.md`` and figures from :func:`simulate` results;
    ``info``: ``vehicle``, ``weight_lb``, ``gross_mass_kg``, ``payload``, ``t0_f``,
    ``ambient_f``. Returns the rows, traces and paths."""
    c = default_constants() if constants is None else constants
    w, t0, amb = info["weight_lb"], info["t0_f"], info["ambient_f"]
    ls = tuple(x / 1e3 for x in lengths_m)
    rows, traces = [], []
    for sim in sims:
        if sim["outcome"] != "end":
            log.warning(
                "gsrs-compare: %g %% at %g km/h ended with %s",
                100 * sim["grade"],
                sim["speed_kmh"],
                sim["outcome"],
            )
        rows.extend(cell_rows(sim, lengths_m, w, t0, amb, c))
        traces.extend(trace_rows(sim, w, t0, amb, c))
    csv_path = rp.write_csv(out_path / "gsrs_compare.csv", rows, COLUMNS)
    trace_path = rp.write_csv(out_path / "gsrs_compare_trace.csv", traces, TRACE_COLUMNS)
    text = markdown(rows, ls, info)
    md_path = out_path / "report.md"
    md_path.write_text(text)
    figs = figures(rows, traces, out_path, ls)
    if img is not None:
        import shutil

        for p in figs:
            shutil.copyfile(p, img / f"eval_{p.name}")
    print(text, end="")
    return {
        "rows": rows,
        "traces": traces,
        "csv": csv_path,
        "trace_csv": trace_path,
        "report": md_path,
        "figures": figs,
    }


__all__ = [
    "COLUMNS",
    "TRACE_COLUMNS",
    "figures",
    "markdown",
    "mechanism_table",
    "side_by_side",
    "thermal_table",
    "write_outputs",
]
