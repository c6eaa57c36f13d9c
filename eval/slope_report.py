"""The slope x speed table's derivation rule, report and figures (``truckgym slope-table``,
:mod:`truckgym.eval.slope_table` runs the cells): the maximum slope per speed under a comfort
limit, our Table 2 beside the paper's Tables 2-4 and JTG D20's limits, the heat maps and the
maximum-slope figure."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np

from truckgym.eval import criteria_report, tables
from truckgym.eval import report as rp
from truckgym.eval.sweep import SweepConfig

#: the second, comfort-only limit shown beside the rule: ISO 2631-1 "not uncomfortable"
COMFORTABLE = "a little uncomfortable"


def derive_max_slopes(rows: list[dict], rule: tables.SlopeRule) -> dict[float, tables.MaxSlope]:
    """The rule applied per speed of a table of cells (dicts with ``slope_pct``, ``speed_kmh``,
    ``outcome``, ``a_v``; values may be strings, as read back from the CSV)."""
    speeds = sorted({float(r["speed_kmh"]) for r in rows})
    out = {}
    for v in speeds:
        col = sorted(
            (r for r in rows if float(r["speed_kmh"]) == v), key=lambda r: float(r["slope_pct"])
        )
        out[v] = tables.max_slope(
            [float(r["slope_pct"]) for r in col],
            [rule.allowed(r["outcome"] == "completed", float(r["a_v"])) for r in col],
        )
    return out


def paper_max_slopes(rule: tables.SlopeRule) -> dict[float, tables.MaxSlope]:
    """The same rule applied to the paper's own Table 2."""
    t2 = tables.paper_tables()["table2"]
    slopes = [float(s) for s in t2["slope_pct"]]
    return {
        float(v): tables.max_slope(slopes, [rule.allowed_paper(row[j]) for row in t2["cells"]])
        for j, v in enumerate(t2["speed_kmh"])
    }


# ----------------------------------------------------------------------------- report
def _our_cell(r: dict) -> str:
    if r["outcome"] != "completed":
        return f"✗ {r['reason']}" + (
            f" ({r['n_failed']}/{r['n_seeds']})" if r["n_seeds"] > 1 else ""
        )
    ok = " ✓" if r["a_v"] < tables.comfort_threshold(COMFORTABLE)[0] else ""
    return f"{r['a_v']:.2f}{ok}"


def _paper_cell(c) -> str:
    return "✓" if c == "ok" else "✗" if c == "fail" else f"{float(c):.2f}"


def _grid_table(rows, cfg, key, digits) -> str:
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    body = [
        [f"{s:g}", *(rp.fmt(cell[(s, v)][key], digits) for v in cfg.speeds)] for s in cfg.slopes
    ]
    return rp.md_table(["slope [%]", *(f"{v:g} km/h" for v in cfg.speeds)], body)


def comparison(rows: list[dict]) -> dict:
    """Agreement with the paper's Table 2 on the cells both tables have."""
    t2 = tables.paper_tables()["table2"]
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    comfortable = tables.comfort_threshold(COMFORTABLE)[0]
    n = same_outcome = same_comfort = n_comfort = 0
    diffs, ratios = [], []
    for i, s in enumerate(t2["slope_pct"]):
        for j, v in enumerate(t2["speed_kmh"]):
            r = cell.get((float(s), float(v)))
            if r is None:
                continue
            p = t2["cells"][i][j]
            n += 1
            ours_ok = r["outcome"] == "completed"
            same_outcome += (p != "fail") == ours_ok
            if p != "fail" and ours_ok:
                n_comfort += 1
                paper_comfy = p == "ok" or float(p) < comfortable
                same_comfort += paper_comfy == (r["a_v"] < comfortable)
                if p != "ok":
                    diffs.append(r["a_v"] - float(p))
                    ratios.append(r["a_v"] / float(p))
    return {
        "cells": n,
        "same_outcome": same_outcome,
        "both_completed": n_comfort,
        "same_comfort_class": same_comfort,
        "numeric_cells": len(diffs),
        "mean_difference": float(np.mean(diffs)) if diffs else math.nan,
        "mean_abs_difference": float(np.mean(np.abs(diffs))) if diffs else math.nan,
        "mean_ratio": float(np.mean(ratios)) if ratios else math.nan,
    }


def write_report(
    path: Path,
    rows: list[dict],
    cfg: SweepConfig,
    rule: tables.SlopeRule,
    wall_time: float,
    jobs_text: str,
    figures: dict[str, Path],
) -> Path:
    t2 = tables.paper_tables()["table2"]
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    comfy = tables.SlopeRule.named(COMFORTABLE)
    ours = derive_max_slopes(rows, rule)
    ours_comfy = derive_max_slopes(rows, comfy)
    paper_rule = paper_max_slopes(rule)
    jtg_rows, _ = tables.jtg_limits()
    t3, t4 = tables.paper_tables()["table3"], tables.paper_tables()["table4"]
    t3d = {
        float(v): float(g) for v, g in zip(t3["design_speed_kmh"], t3["max_slope_pct"], strict=True)
    }
    t4d = {
        float(v): float(g) for v, g in zip(t4["design_speed_kmh"], t4["max_slope_pct"], strict=True)
    }
    jtgd = {r.design_speed: r.max_grade_pct for r in jtg_rows}
    failures = [r for r in rows if r["outcome"] != "completed"]
    cmp = comparison(rows)

    L = ["# Slope x speed table (seed paper Tables 2-4, JTG D20)", ""]
    L += [
        f"Road: `LongDownhillEnv`, the seed paper's road (160 m lead-in, 1100 m S-curve of "
        f"R 500 / 528 m, 160 m exit, {cfg.descent_text} of the cell's slope, 300 m run-out), "
        f"{cfg.road_text}; truck: {cfg.vehicle_text}, `{cfg.tire_model}` tires; "
        f"{len(cfg.slopes)} slopes x {len(cfg.speeds)} speeds x {cfg.seeds} seed(s) "
        f"(env seeds {', '.join(map(str, cfg.seed_list))}); control {cfg.control_hz:g} Hz, "
        f"physics {cfg.physics_hz:g} Hz; wall time {wall_time:.0f} s ({jobs_text}; the runs' "
        f"CPU time: {sum(r.get('cpu_time_s', 0.0) for r in rows):.0f} s in all).",
        "",
        "Each cell is driven at constant speed: the env's `target_speed` action mode with the "
        "constant action for the cell's speed, tracked by the env's built-in cruise controller "
        "(`SpeedController`: PI on the speed error with gravity feed-forward; the retarder "
        "takes the braking demand first, the service brake only the rest), starting at that "
        "speed. The path follower steers. The action is constant, so the control rate only "
        "sets how often the env checks the episode end: physics (and the driver, at 30 Hz) "
        "run at their own rates.",
        "",
        (
            "Gear: **low** (`--gear low`). The cells drive the `descent` action mode instead: "
            "the same target speed and cruise controller, the endurance-brake lever's floor "
            "off, and the gear request 'down' held, so the driveline walks down a gear per "
            "shift interval to the lowest gear that keeps the engine at or below its 2500 rpm "
            "overspeed limit: the most engine braking at that speed (a driver who downshifts "
            "before the grade). `descent_gear` is the median gear down the descent."
            if cfg.gear == "low"
            else "Gear: **auto** (the shift schedule, whose engine-brake mode settles at or "
            "below 2100 rpm once braking; `--gear low` drives the lowest gear the 2500 rpm "
            "overspeed limit admits). `descent_gear` is the median gear down the descent."
        ),
        "",
        "Seat values are ISO 2631-1 (Wd x, y; Wk z) over the whole run; a_v is the total value "
        "(k = 1, 1, 1), L_aw = 20 log10(a_v / 1e-6 m/s^2). The paper's 'a_w of the driver's "
        "cab' (a single number, compared with the 0.315 m/s^2 comfort scale) is compared with "
        "our a_v.",
        "",
        "## Table 2: seat a_v [m/s^2] by slope and speed",
        "",
        "Ours (✓: a_v < 0.315 m/s^2, ISO 2631-1 'not uncomfortable'; ✗: failed run, reason):",
        "",
        rp.md_table(
            ["slope [%]", *(f"{v:g} km/h" for v in cfg.speeds)],
            [[f"{s:g}", *(_our_cell(cell[(s, v)]) for v in cfg.speeds)] for s in cfg.slopes],
        ),
        "",
        f"The paper's, as printed (✓ 'no discomfort', ✗ 'failed simulation'); source: "
        f"{tables.source_note('table2')}:",
        "",
        rp.md_table(
            ["slope [%]", *(f"{v:g} km/h" for v in t2["speed_kmh"])],
            [
                [f"{s:g}", *(_paper_cell(c) for c in row)]
                for s, row in zip(t2["slope_pct"], t2["cells"], strict=True)
            ],
        ),
        "",
    ]
    common = [
        (i, j)
        for i, s in enumerate(t2["slope_pct"])
        for j, v in enumerate(t2["speed_kmh"])
        if (float(s), float(v)) in cell
    ]
    if common:
        L += ["Side by side on the common cells (paper / ours):", ""]
        speeds = [v for j, v in enumerate(t2["speed_kmh"]) if any(jj == j for _, jj in common)]
        body = []
        for i, s in enumerate(t2["slope_pct"]):
            if not any(ii == i for ii, _ in common):
                continue
            line = [f"{s:g}"]
            for v in speeds:
                j = list(t2["speed_kmh"]).index(v)
                r = cell.get((float(s), float(v)))
                line.append(
                    "-" if r is None else f"{_paper_cell(t2['cells'][i][j])} / {_our_cell(r)}"
                )
            body.append(line)
        L += [rp.md_table(["slope [%]", *(f"{v:g} km/h" for v in speeds)], body), ""]
        L += [
            f"Agreement: the outcome (failed or completed) agrees in {cmp['same_outcome']} of "
            f"{cmp['cells']} common cells; where both completed, the comfort class (below "
            f"0.315 m/s^2 or not) agrees in {cmp['same_comfort_class']} of "
            f"{cmp['both_completed']}; on the {cmp['numeric_cells']} cells where the paper "
            f"prints a number, ours minus the paper's is {rp.fmt(cmp['mean_difference'])} "
            f"m/s^2 on average (mean |difference| {rp.fmt(cmp['mean_abs_difference'])}, mean "
            f"ratio {rp.fmt(cmp['mean_ratio'], 2)}).",
            "",
        ]
    text = tables.paper_tables()["table2_text"]
    quoted = [
        (s, v, a)
        for s, v, a in zip(text["slope_pct"], text["speed_kmh"], text["a_w"], strict=True)
        if (float(s), float(v)) in cell
    ]
    if quoted:
        L += [
            f"Values quoted in the paper's text (source: {tables.source_note('table2_text')}):",
            "",
            rp.md_table(
                ["slope [%]", "speed [km/h]", "paper a_w", "ours a_v", "ours - paper"],
                [
                    [
                        f"{s:g}",
                        f"{v:g}",
                        f"{a:g}",
                        _our_cell(cell[(float(s), float(v))]),
                        rp.fmt(cell[(float(s), float(v))]["a_v"] - a),
                    ]
                    for s, v, a in quoted
                ],
            ),
            "",
        ]
    L += [
        "## Maximum slope per speed (paper Table 4, JTG Table 3)",
        "",
        f"**Rule.** {rule.text()[0].upper() + rule.text()[1:]}. '≥ x': the steepest slope of the "
        f"grid was allowed (the limit may be higher); '< x': not even the gentlest. The same "
        "rule is applied to the paper's Table 2 (a ✓ counts as a_v < 0.315 m/s^2, a ✗ as a "
        f"failed run). 'Comfortable' is the same rule with {comfy.comfort_text}.",
        "",
    ]
    speeds_all = sorted(set(jtgd) | set(t4d) | set(cfg.speeds), reverse=True)
    body = []
    for v in speeds_all:
        o, oc, pr = ours.get(v), ours_comfy.get(v), paper_rule.get(v)
        j = jtgd.get(v)
        body.append(
            [
                f"{v:g}",
                rp.fmt(j, 0) if j is not None else "-",
                f"{t3d[v]:g}" if v in t3d else "-",
                f"{t4d[v]:g}" if v in t4d else "-",
                pr.text() if pr else "-",
                o.text() if o else "-",
                oc.text() if oc else "-",
                o.minus(j) if o and j is not None else "-",
                o.minus(t4d[v]) if o and v in t4d else "-",
            ]
        )
    L += [
        rp.md_table(
            [
                "speed [km/h]",
                "JTG D20 max grade [%]",
                "paper Table 3 [%]",
                "paper Table 4 [%]",
                "rule on paper Table 2 [%]",
                "ours [%]",
                "ours, comfortable [%]",
                "ours - JTG [pp]",
                "ours - paper Table 4 [pp]",
            ],
            body,
        ),
        "",
        f"Sources: JTG D20: {tables.jtg_source_note()}; paper Table 3: "
        f"{tables.source_note('table3')}; paper Table 4: {tables.source_note('table4')}.",
        "",
    ]
    L += ["## Other columns (cell values; `slope_table.csv` has them all)", ""]
    for key, title, d in (
        ("mean_downhill_speed_kmh", "mean speed on the descent [km/h]", 1),
        ("max_ltr", "max axle |LTR| [-]", 2),
        ("max_sideslip_deg", "max body sideslip [deg]", 2),
        ("max_brake_temperature_c", "max brake drum temperature [C] (failure at 455 C)", 0),
    ):
        L += [f"{title}:", "", _grid_table(rows, cfg, key, d), ""]
    L += ["## Figures", ""]
    for name, p in figures.items():
        L += [f"![{name}]({p.name})", ""]
    L += ["## Notes (measured, not fitted)", ""]
    if not failures:
        L.append(
            f"- No run failed: the truck completed every cell. The hottest drum reached "
            f"{max(r['max_brake_temperature_c'] for r in rows):.0f} C (brake failure at "
            f"455 C): the cruise controller brakes with the retarder first, and the service "
            f"brake only takes what the retarder and the engine cannot."
        )
    else:
        reasons = Counter(r["reason"] for r in failures)
        L.append(
            f"- {len(failures)} of {len(rows)} cells failed: "
            + ", ".join(f"{k} {n}" for k, n in reasons.most_common())
            + "."
        )
    spread = max(
        max(cell[(s, v)]["a_v"] for s in cfg.slopes) - min(cell[(s, v)]["a_v"] for s in cfg.slopes)
        for v in cfg.speeds
    )
    L.append(
        f"- The slope barely changes the ride: at any one speed a_v varies by at most "
        f"{spread:.3f} m/s^2 over the slopes of the grid (the S-curve and the road "
        f"roughness, not the grade, set the seat vibration)."
    )
    limit = _gsrs_limit()
    hot = [r for r in rows if r["max_brake_temperature_c"] > limit]
    L.append(
        f"- {len(hot)} of {len(rows)} cells took a drum above the GSRS {limit:g} C limit "
        "(`assets/metrics/safety.toml`)."
    )
    slow = [r for r in rows if r["mean_downhill_speed_kmh"] < r["speed_kmh"] - 3.0]
    if slow:
        L.append(
            "- Cells whose mean speed on the descent is more than 3 km/h below the target "
            "(the truck could not hold the speed): "
            + ", ".join(
                f"{r['slope_pct']:g} % / {r['speed_kmh']:g} km/h "
                f"({r['mean_downhill_speed_kmh']:.1f})"
                for r in slow
            )
            + "."
        )
    L.append(
        "- Parameters come from their sources (`assets/`); nothing was tuned to the "
        "paper's numbers."
    )
    L += ["", *criteria_report.section(rows, cfg)]
    path.write_text("\n".join(L) + "\n")
    return path


def _gsrs_limit() -> float:
    from truckgym.envs.metrics.safety import safety_params

    return float(safety_params().brake_temperature_limit)  # [C]


# ----------------------------------------------------------------------------- figures
def _comfort_norm(vmax: float):
    import matplotlib.colors as mcolors

    plt = rp.pyplot()
    bounds = [x for _, x in tables.comfort_scale()] + [max(2.5, vmax * 1.05)]
    cmap = plt.get_cmap("YlOrRd", len(bounds) - 1)
    return mcolors.BoundaryNorm(bounds, cmap.N), cmap, bounds


def heatmap(
    path: Path,
    rows,
    cfg,
    key: str,
    title: str,
    label: str,
    *,
    comfort: bool = False,
    paper_fail: bool = True,
    digits: int = 2,
) -> Path:
    """Slope (rows) x speed (columns) map of ``key`` with failed cells marked (and, optionally,
    the cells the paper's Table 2 reports as failed outlined)."""
    plt = rp.pyplot()
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    z = np.array([[cell[(s, v)][key] for v in cfg.speeds] for s in cfg.slopes], dtype=float)
    fig, ax = plt.subplots(figsize=(1.0 + 0.95 * len(cfg.speeds), 1.2 + 0.55 * len(cfg.slopes)))
    if comfort:
        norm, cmap, bounds = _comfort_norm(float(np.nanmax(z)))
        im = ax.imshow(z, origin="lower", aspect="auto", cmap=cmap, norm=norm)
        cb = fig.colorbar(im, ax=ax, ticks=bounds)
    else:
        im = ax.imshow(z, origin="lower", aspect="auto", cmap="YlOrRd")
        cb = fig.colorbar(im, ax=ax)
    cb.set_label(label)
    for i, s in enumerate(cfg.slopes):
        for j, v in enumerate(cfg.speeds):
            r = cell[(s, v)]
            if r["outcome"] != "completed":
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, color="0.3", zorder=2))
                ax.text(
                    j,
                    i,
                    f"✗\n{r['reason']}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white",
                    zorder=3,
                )
            else:
                ax.text(
                    j, i, f"{r[key]:.{digits}f}", ha="center", va="center", fontsize=8, zorder=3
                )
            if paper_fail and tables.paper_table2_cell(s, v) == "fail":
                ax.add_patch(
                    plt.Rectangle(
                        (j - 0.45, i - 0.45),
                        0.9,
                        0.9,
                        fill=False,
                        ls="--",
                        lw=1.2,
                        ec="tab:blue",
                        zorder=4,
                    )
                )
    ax.set_xticks(range(len(cfg.speeds)), [f"{v:g}" for v in cfg.speeds])
    ax.set_yticks(range(len(cfg.slopes)), [f"{s:g}" for s in cfg.slopes])
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("slope [%]")
    note = "grey ✗: failed run" + (
        "; blue dashes: the paper's Table 2 reports a failure" if paper_fail else ""
    )
    ax.set_title(f"{title}\n{note}", fontsize=9)
    return rp.save(fig, path)


def plot_max_slope(path: Path, rows, cfg, rule: tables.SlopeRule) -> Path:
    plt = rp.pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    jtg_rows, _ = tables.jtg_limits()
    ax.step(
        [r.design_speed for r in jtg_rows],
        [r.max_grade_pct for r in jtg_rows],
        where="mid",
        color="k",
        lw=1.5,
        label="JTG D20 max grade (Table 3)",
    )
    t4 = tables.paper_tables()["table4"]
    ax.plot(
        t4["design_speed_kmh"],
        t4["max_slope_pct"],
        "s--",
        color="tab:blue",
        label="paper Table 4 (dynamic tire)",
    )
    marks = {"=": "o", ">=": "^", "<": "v"}
    for r, color, name in (
        (rule, "tab:red", "ours"),
        (tables.SlopeRule.named(COMFORTABLE), "tab:green", "ours, comfortable (a_v < 0.315)"),
    ):
        ms = derive_max_slopes(rows, r)
        v = list(ms)
        ax.plot(v, [ms[x].value for x in v], "-", color=color, alpha=0.6)
        for b, m in marks.items():
            xs = [x for x in v if ms[x].bound == b]
            if xs:
                ax.plot(
                    xs,
                    [ms[x].value for x in xs],
                    m,
                    color=color,
                    ms=8,
                    ls="none",
                    label=f"{name}"
                    + {"=": "", ">=": " (≥: grid top allowed)", "<": " (<: grid bottom refused)"}[
                        b
                    ],
                )
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("maximum slope [%]")
    ax.set_ylim(0, max(12.0, max(cfg.slopes) + 1))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.set_title(f"Maximum slope per speed ({cfg.road_text}, {cfg.tire_model})", fontsize=9)
    return rp.save(fig, path)


__all__ = [
    "COMFORTABLE",
    "comparison",
    "derive_max_slopes",
    "heatmap",
    "paper_max_slopes",
    "plot_max_slope",
    "write_report",
]
