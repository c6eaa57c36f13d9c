"""Slope x speed table of the seed paper (Tables 2 and 4) against JTG D20 (Table 3).

Every cell is one run (per seed) of ``LongDownhillEnv`` - the seed paper's road: 160 m lead-in,
1100 m S-curve (R 500 / 528 m), 160 m exit, 2000 m descent of the cell's slope, 300 m run-out -
at the cell's constant speed: the env's ``target_speed`` action mode with the constant action
for that speed, tracked by the env's built-in cruise controller (``SpeedController``: a PI loop
on the speed error with gravity feed-forward, the hydraulic retarder first and the service
brake only once the retarder is saturated), the truck starting at the cell speed. A run
completes at the road's end or fails with the env's reason (brake failure, rollover, lane
departure, runaway, numerical; ``timeout`` if it has not arrived after twice the time the road
takes at the cell speed plus 60 s).

Writes to ``--out``: ``slope_table.csv`` (one row per cell), ``slope_table_runs.csv`` (one row
per run), ``report.md`` (our Table 2 and maximum-slope table beside the paper's Tables 2-4
and JTG's limits, with the derivation rule) and the figures ``a_v_heatmap.png``,
``max_slope.png`` and ``brake_temperature_heatmap.png``.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from truckgym.envs.vehicle.config import PAPER_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.backend import BACKENDS, run_tasks
from truckgym.eval.sweep import SweepConfig

log = logging.getLogger(__name__)

DEFAULT_SLOPES = tuple(float(s) for s in range(2, 11))  # [%]
DEFAULT_SPEEDS = tuple(float(v) for v in range(20, 101, 10))  # [km/h]
QUICK_SLOPES = (2.0, 4.0, 6.0, 8.0, 10.0)  # [%]
QUICK_SPEEDS = (40.0, 60.0, 80.0, 100.0)  # [km/h]
DEFAULT_COMFORT_LIMIT = "extremely uncomfortable"
#: the second, comfort-only limit shown beside the rule: ISO 2631-1 "not uncomfortable"
COMFORTABLE = "a little uncomfortable"

#: columns of slope_table.csv (one row per cell)
CELL_COLUMNS = (
    "slope_pct", "speed_kmh", "outcome", "reason", "n_seeds", "n_failed",
    "a_w_x", "a_w_y", "a_w_z", "a_v", "l_aw_db", "comfort_label",
    "max_ltr", "max_sideslip_deg", "max_brake_temperature_c",
    "mean_downhill_speed_kmh", "mean_speed_kmh", "sim_time_s", "wall_time_s", "cpu_time_s",
    "roughness_class", "adhesion", "tire_model", "vehicle", "payload",
)  # fmt: skip
#: columns of slope_table_runs.csv (one row per run)
RUN_COLUMNS = (
    "slope_pct", "speed_kmh", "seed", "outcome", "reason", "end_station_m",
    "a_w_x", "a_w_y", "a_w_z", "a_v", "l_aw_db", "comfort_label",
    "max_ltr", "max_sideslip_deg", "max_brake_temperature_c",
    "mean_downhill_speed_kmh", "mean_speed_kmh", "max_speed_kmh", "sim_time_s", "wall_time_s",
    "cpu_time_s",
)  # fmt: skip


# ----------------------------------------------------------------------------- one run
@dataclass(frozen=True)
class CellRun:
    """One run of a cell (picklable task for the backends)."""

    slope_pct: float  # [%]
    speed_kmh: float  # [km/h]
    seed: int
    roughness_class: str | None
    adhesion: str | float
    tire_model: str
    control_hz: float  # [Hz]
    physics_hz: float  # [Hz]
    vehicle: str = "rigid_6x4_exhaust"  # preset name or vehicle TOML path
    payload: float = 1.0  # [-]


def speed_action(speed_kmh: float) -> float:
    """The ``target_speed`` action in [-1, 1] that asks for ``speed_kmh``."""
    from truckgym.envs.truck_env import TARGET_SPEED_RANGE

    lo, hi = TARGET_SPEED_RANGE
    return 2.0 * (speed_kmh - lo) / (hi - lo) - 1.0


def run_cell(task: CellRun) -> dict:
    """Drive one cell at constant speed; the run's row (``RUN_COLUMNS``)."""
    from truckgym.envs.downhill import LongDownhillEnv

    t0, c0 = time.perf_counter(), time.process_time()
    v = task.speed_kmh
    env = LongDownhillEnv(
        slope=task.slope_pct / 100.0, roughness_class=task.roughness_class,
        adhesion=task.adhesion, initial_speed_range=(v, v), tire_model=task.tire_model,
        control_hz=task.control_hz, physics_hz=task.physics_hz, action_mode="target_speed",
        vehicle=task.vehicle, payload=task.payload,
    )  # fmt: skip
    try:
        _, info = env.reset(seed=task.seed)
        action = np.array([speed_action(v)], dtype=np.float32)
        length = env.unwrapped.road.length  # [m]
        max_time = 2.0 * length / (v / 3.6) + 60.0  # [s]
        reason = "timeout"
        for _ in range(math.ceil(max_time * task.control_hz)):
            _, _, terminated, _, info = env.step(action)
            if terminated:
                reason = info["termination"]
                break
    finally:
        env.close()
    m = info["metrics"]
    a_v = float(m["a_v"])
    down = m["mean_downhill_speed"]
    return {
        "slope_pct": task.slope_pct,
        "speed_kmh": v,
        "seed": task.seed,
        "outcome": "completed" if reason == "end" else "failed",
        "reason": reason,
        "end_station_m": float(info["station"]),
        "a_w_x": float(m["a_w"][0]),
        "a_w_y": float(m["a_w"][1]),
        "a_w_z": float(m["a_w"][2]),
        "a_v": a_v,
        "l_aw_db": _l_aw(a_v),
        "comfort_label": m["comfort_label"],
        "max_ltr": float(m["max_ltr"]),
        "max_sideslip_deg": math.degrees(float(m["max_sideslip"])),
        "max_brake_temperature_c": float(m["max_brake_temperature"]),
        "mean_downhill_speed_kmh": math.nan if down is None else 3.6 * float(down),
        "mean_speed_kmh": 3.6 * float(m["mean_speed"]),
        "max_speed_kmh": 3.6 * float(m["max_speed"]),
        "sim_time_s": float(m["time"]),
        "wall_time_s": time.perf_counter() - t0,
        "cpu_time_s": time.process_time() - c0,  # this process's CPU time: load-independent
    }


def _l_aw(a_v: float) -> float:
    from truckgym.envs.metrics.iso2631 import level_db

    return float(level_db(a_v)) if a_v > 0.0 else -math.inf


# ----------------------------------------------------------------------------- cells
def aggregate(runs: list[dict], cfg: SweepConfig) -> list[dict]:
    """One row per cell (``CELL_COLUMNS``): the mean of the seeds' seat values, the maxima of
    the safety values, ``outcome`` completed only if every seed completed (``reason``: the most
    common failure reason otherwise)."""
    from truckgym.envs.metrics.iso2631 import comfort_label

    by_cell: dict[tuple[float, float], list[dict]] = {}
    for r in runs:
        by_cell.setdefault((r["slope_pct"], r["speed_kmh"]), []).append(r)
    rows = []
    for s in cfg.slopes:
        for v in cfg.speeds:
            rs = by_cell[(s, v)]
            fails = [r["reason"] for r in rs if r["outcome"] != "completed"]
            a_v = float(np.mean([r["a_v"] for r in rs]))
            down = [r["mean_downhill_speed_kmh"] for r in rs
                    if not math.isnan(r["mean_downhill_speed_kmh"])]  # fmt: skip
            rows.append({
                "slope_pct": s,
                "speed_kmh": v,
                "outcome": "failed" if fails else "completed",
                "reason": Counter(fails).most_common(1)[0][0] if fails else "end",
                "n_seeds": len(rs),
                "n_failed": len(fails),
                "a_w_x": float(np.mean([r["a_w_x"] for r in rs])),
                "a_w_y": float(np.mean([r["a_w_y"] for r in rs])),
                "a_w_z": float(np.mean([r["a_w_z"] for r in rs])),
                "a_v": a_v,
                "l_aw_db": _l_aw(a_v),
                "comfort_label": comfort_label(a_v),
                "max_ltr": max(r["max_ltr"] for r in rs),
                "max_sideslip_deg": max(r["max_sideslip_deg"] for r in rs),
                "max_brake_temperature_c": max(r["max_brake_temperature_c"] for r in rs),
                "mean_downhill_speed_kmh": float(np.mean(down)) if down else math.nan,
                "mean_speed_kmh": float(np.mean([r["mean_speed_kmh"] for r in rs])),
                "sim_time_s": float(sum(r["sim_time_s"] for r in rs)),
                "wall_time_s": float(sum(r["wall_time_s"] for r in rs)),
                "cpu_time_s": float(sum(r["cpu_time_s"] for r in rs)),
                "roughness_class": cfg.roughness_class or "smooth",
                "adhesion": cfg.adhesion,
                "tire_model": cfg.tire_model,
                "vehicle": cfg.vehicle_config.name,
                "payload": cfg.payload,
            })  # fmt: skip
    return rows


def derive_max_slopes(rows: list[dict], rule: tables.SlopeRule) -> dict[float, tables.MaxSlope]:
    """The rule applied per speed of a table of cells (dicts with ``slope_pct``, ``speed_kmh``,
    ``outcome``, ``a_v``; values may be strings, as read back from the CSV)."""
    speeds = sorted({float(r["speed_kmh"]) for r in rows})
    out = {}
    for v in speeds:
        col = sorted((r for r in rows if float(r["speed_kmh"]) == v),
                     key=lambda r: float(r["slope_pct"]))  # fmt: skip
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
        return f"✗ {r['reason']}" + (f" ({r['n_failed']}/{r['n_seeds']})" if r["n_seeds"] > 1
                                      else "")  # fmt: skip
    ok = " ✓" if r["a_v"] < tables.comfort_threshold(COMFORTABLE)[0] else ""
    return f"{r['a_v']:.2f}{ok}"


def _paper_cell(c) -> str:
    return "✓" if c == "ok" else "✗" if c == "fail" else f"{float(c):.2f}"


def _grid_table(rows, cfg, key, digits) -> str:
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    body = [[f"{s:g}", *(rp.fmt(cell[(s, v)][key], digits) for v in cfg.speeds)]
            for s in cfg.slopes]  # fmt: skip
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


def write_report(path: Path, rows: list[dict], cfg: SweepConfig, rule: tables.SlopeRule,
                 wall_time: float, jobs_text: str, figures: dict[str, Path]) -> Path:  # fmt: skip
    t2 = tables.paper_tables()["table2"]
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    comfy = tables.SlopeRule.named(COMFORTABLE)
    ours = derive_max_slopes(rows, rule)
    ours_comfy = derive_max_slopes(rows, comfy)
    paper_rule = paper_max_slopes(rule)
    jtg_rows, _ = tables.jtg_limits()
    t3, t4 = tables.paper_tables()["table3"], tables.paper_tables()["table4"]
    t3d = {float(v): float(g) for v, g in zip(t3["design_speed_kmh"], t3["max_slope_pct"],
                                              strict=True)}  # fmt: skip
    t4d = {float(v): float(g) for v, g in zip(t4["design_speed_kmh"], t4["max_slope_pct"],
                                              strict=True)}  # fmt: skip
    jtgd = {r.design_speed: r.max_grade_pct for r in jtg_rows}
    failures = [r for r in rows if r["outcome"] != "completed"]
    cmp = comparison(rows)

    L = ["# Slope x speed table (seed paper Tables 2-4, JTG D20)", ""]
    L += [
        f"Road: `LongDownhillEnv`, the seed paper's road (160 m lead-in, 1100 m S-curve of "
        f"R 500 / 528 m, 160 m exit, 2000 m descent of the cell's slope, 300 m run-out), "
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
        "Seat values are ISO 2631-1 (Wd x, y; Wk z) over the whole run; a_v is the total value "
        "(k = 1, 1, 1), L_aw = 20 log10(a_v / 1e-6 m/s^2). The paper's 'a_w of the driver's "
        "cab' (a single number, compared with the 0.315 m/s^2 comfort scale) is compared with "
        "our a_v.",
        "",
        "## Table 2: seat a_v [m/s^2] by slope and speed",
        "",
        "Ours (✓: a_v < 0.315 m/s^2, ISO 2631-1 'not uncomfortable'; ✗: failed run, reason):",
        "",
        rp.md_table(["slope [%]", *(f"{v:g} km/h" for v in cfg.speeds)],
                    [[f"{s:g}", *(_our_cell(cell[(s, v)]) for v in cfg.speeds)]
                     for s in cfg.slopes]),
        "",
        f"The paper's, as printed (✓ 'no discomfort', ✗ 'failed simulation'); source: "
        f"{tables.source_note('table2')}:",
        "",
        rp.md_table(["slope [%]", *(f"{v:g} km/h" for v in t2["speed_kmh"])],
                    [[f"{s:g}", *(_paper_cell(c) for c in row)]
                     for s, row in zip(t2["slope_pct"], t2["cells"], strict=True)]),
        "",
    ]
    common = [(i, j) for i, s in enumerate(t2["slope_pct"]) for j, v in enumerate(t2["speed_kmh"])
              if (float(s), float(v)) in cell]  # fmt: skip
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
                line.append("-" if r is None else f"{_paper_cell(t2['cells'][i][j])} / "
                                                  f"{_our_cell(r)}")  # fmt: skip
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
    quoted = [(s, v, a)
              for s, v, a in zip(text["slope_pct"], text["speed_kmh"], text["a_w"], strict=True)
              if (float(s), float(v)) in cell]  # fmt: skip
    if quoted:
        L += [f"Values quoted in the paper's text (source: {tables.source_note('table2_text')}):",
              "",
              rp.md_table(["slope [%]", "speed [km/h]", "paper a_w", "ours a_v", "ours - paper"],
                          [[f"{s:g}", f"{v:g}", f"{a:g}", _our_cell(cell[(float(s), float(v))]),
                            rp.fmt(cell[(float(s), float(v))]["a_v"] - a)]
                           for s, v, a in quoted]),
              ""]  # fmt: skip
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
        body.append([
            f"{v:g}", rp.fmt(j, 0) if j is not None else "-",
            f"{t3d[v]:g}" if v in t3d else "-", f"{t4d[v]:g}" if v in t4d else "-",
            pr.text() if pr else "-", o.text() if o else "-", oc.text() if oc else "-",
            o.minus(j) if o and j is not None else "-",
            o.minus(t4d[v]) if o and v in t4d else "-",
        ])  # fmt: skip
    L += [
        rp.md_table(["speed [km/h]", "JTG D20 max grade [%]", "paper Table 3 [%]",
                     "paper Table 4 [%]", "rule on paper Table 2 [%]", "ours [%]",
                     "ours, comfortable [%]", "ours - JTG [pp]", "ours - paper Table 4 [pp]"],
                    body),
        "",
        f"Sources: JTG D20: {tables.jtg_source_note()}; paper Table 3: "
        f"{tables.source_note('table3')}; paper Table 4: {tables.source_note('table4')}.",
        "",
    ]  # fmt: skip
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
        L.append(f"- No run failed: the truck completed every cell. The hottest drum reached "
                 f"{max(r['max_brake_temperature_c'] for r in rows):.0f} C (brake failure at "
                 f"455 C): the cruise controller brakes with the retarder first, and the service "
                 f"brake only takes what the retarder and the engine cannot.")  # fmt: skip
    else:
        reasons = Counter(r["reason"] for r in failures)
        L.append(f"- {len(failures)} of {len(rows)} cells failed: "
                 + ", ".join(f"{k} {n}" for k, n in reasons.most_common()) + ".")
    spread = max(max(cell[(s, v)]["a_v"] for s in cfg.slopes)
                 - min(cell[(s, v)]["a_v"] for s in cfg.slopes) for v in cfg.speeds)
    L.append(f"- The slope barely changes the ride: at any one speed a_v varies by at most "
             f"{spread:.3f} m/s^2 over the slopes of the grid (the S-curve and the road "
             f"roughness, not the grade, set the seat vibration).")  # fmt: skip
    limit = _gsrs_limit()
    hot = [r for r in rows if r["max_brake_temperature_c"] > limit]
    L.append(f"- {len(hot)} of {len(rows)} cells took a drum above the GSRS {limit:g} C limit "
             "(`assets/metrics/safety.toml`).")
    slow = [r for r in rows if r["mean_downhill_speed_kmh"] < r["speed_kmh"] - 3.0]
    if slow:
        L.append("- Cells whose mean speed on the descent is more than 3 km/h below the target "
                 "(the truck could not hold the speed): " + ", ".join(
                     f"{r['slope_pct']:g} % / {r['speed_kmh']:g} km/h "
                     f"({r['mean_downhill_speed_kmh']:.1f})" for r in slow) + ".")  # fmt: skip
    L.append("- Parameters come from their sources (`assets/`); nothing was tuned to the "
             "paper's numbers.")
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


def heatmap(path: Path, rows, cfg, key: str, title: str, label: str, *, comfort: bool = False,
            paper_fail: bool = True, digits: int = 2) -> Path:  # fmt: skip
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
                ax.text(j, i, f"✗\n{r['reason']}", ha="center", va="center", fontsize=7,
                        color="white", zorder=3)  # fmt: skip
            else:
                ax.text(j, i, f"{r[key]:.{digits}f}", ha="center", va="center", fontsize=8,
                        zorder=3)  # fmt: skip
            if paper_fail and tables.paper_table2_cell(s, v) == "fail":
                ax.add_patch(plt.Rectangle((j - 0.45, i - 0.45), 0.9, 0.9, fill=False, ls="--",
                                           lw=1.2, ec="tab:blue", zorder=4))  # fmt: skip
    ax.set_xticks(range(len(cfg.speeds)), [f"{v:g}" for v in cfg.speeds])
    ax.set_yticks(range(len(cfg.slopes)), [f"{s:g}" for s in cfg.slopes])
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("slope [%]")
    note = "grey ✗: failed run" + ("; blue dashes: the paper's Table 2 reports a failure"
                                   if paper_fail else "")  # fmt: skip
    ax.set_title(f"{title}\n{note}", fontsize=9)
    return rp.save(fig, path)


def plot_max_slope(path: Path, rows, cfg, rule: tables.SlopeRule) -> Path:
    plt = rp.pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    jtg_rows, _ = tables.jtg_limits()
    ax.step([r.design_speed for r in jtg_rows], [r.max_grade_pct for r in jtg_rows], where="mid",
            color="k", lw=1.5, label="JTG D20 max grade (Table 3)")  # fmt: skip
    t4 = tables.paper_tables()["table4"]
    ax.plot(t4["design_speed_kmh"], t4["max_slope_pct"], "s--", color="tab:blue",
            label="paper Table 4 (dynamic tire)")  # fmt: skip
    marks = {"=": "o", ">=": "^", "<": "v"}
    for r, color, name in ((rule, "tab:red", "ours"),
                           (tables.SlopeRule.named(COMFORTABLE), "tab:green",
                            "ours, comfortable (a_v < 0.315)")):  # fmt: skip
        ms = derive_max_slopes(rows, r)
        v = list(ms)
        ax.plot(v, [ms[x].value for x in v], "-", color=color, alpha=0.6)
        for b, m in marks.items():
            xs = [x for x in v if ms[x].bound == b]
            if xs:
                ax.plot(xs, [ms[x].value for x in xs], m, color=color, ms=8, ls="none",
                        label=f"{name}" + {"=": "", ">=": " (≥: grid top allowed)",
                                           "<": " (<: grid bottom refused)"}[b])  # fmt: skip
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("maximum slope [%]")
    ax.set_ylim(0, max(12.0, max(cfg.slopes) + 1))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    ax.set_title(f"Maximum slope per speed ({cfg.road_text}, {cfg.tire_model})", fontsize=9)
    return rp.save(fig, path)


# ----------------------------------------------------------------------------- command
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/slope-table", help="output directory")
    parser.add_argument("--quick", action="store_true",
                        help=f"coarse grid: slopes {QUICK_SLOPES} %%, speeds {QUICK_SPEEDS} km/h "
                             "(about a minute on 2 cores)")  # fmt: skip
    parser.add_argument("--slopes", type=float, nargs="+", default=None,
                        help="descent slopes [%%] (default 2 3 ... 10)")  # fmt: skip
    parser.add_argument("--speeds", type=float, nargs="+", default=None,
                        help="constant speeds [km/h] (default 20 30 ... 100)")  # fmt: skip
    parser.add_argument("--roughness-class", default="B",
                        help="ISO 8608 class A-H or 'smooth' (default B)")  # fmt: skip
    parser.add_argument("--adhesion", default="dry_asphalt",
                        help="surface condition name (dry_asphalt, wet_asphalt, snow, ice, "
                             "gravel, grass) or theta in (0, 1.2]")  # fmt: skip
    parser.add_argument("--tire-model", default="lugre",
                        help="lugre, lugre_lumped, magic_formula or bullet (the last three are "
                             "10-20x slower)")  # fmt: skip
    parser.add_argument("--vehicle", default=PAPER_VEHICLE,
                        help="vehicle preset or TOML (default %(default)s, the paper's kind)")
    parser.add_argument("--payload", type=float, default=1.0,
                        help="fraction of the rated payload, 0-1.5 (default 1)")
    parser.add_argument("--seeds", type=int, default=1, help="runs per cell (road seeds)")
    parser.add_argument("--seed", type=int, default=0, help="first env seed")
    parser.add_argument("--control-hz", type=float, default=5.0,
                        help="env control rate [Hz], the action is constant (default 5)")
    parser.add_argument("--comfort-limit", default=DEFAULT_COMFORT_LIMIT,
                        help="a_v limit of the maximum-slope rule: an ISO 2631-1 reaction "
                             "(its onset) or m/s^2 (default 'extremely uncomfortable', "
                             "2 m/s^2)")  # fmt: skip
    parser.add_argument("--jobs", type=int, default=None,
                        help="local worker processes (default: the CPUs available)")  # fmt: skip
    parser.add_argument("--backend", default="local", choices=BACKENDS,
                        help="local processes or a Ray cluster")  # fmt: skip
    parser.add_argument("--address", default=None,
                        help="Ray cluster address ('auto', 'host:port'; default: a new local "
                             "instance)")  # fmt: skip


def make_config(quick: bool, slopes, speeds, **kw) -> SweepConfig:
    if quick not in (True, False):
        raise ValueError(f"quick must be True or False, got {quick!r}")
    return SweepConfig(
        slopes=tuple(slopes) if slopes is not None else QUICK_SLOPES if quick else DEFAULT_SLOPES,
        speeds=tuple(speeds) if speeds is not None else QUICK_SPEEDS if quick else DEFAULT_SPEEDS,
        **kw,
    )


def run(out: str = "out/slope-table", quick: bool = False, slopes=None, speeds=None,
        roughness_class: str | None = "B", adhesion: str | float = "dry_asphalt",
        tire_model: str = "lugre", vehicle: str = PAPER_VEHICLE, payload: float = 1.0,
        seeds: int = 1, seed: int = 0,
        control_hz: float = 5.0, comfort_limit=DEFAULT_COMFORT_LIMIT, jobs: int | None = None,
        backend: str = "local", address: str | None = None) -> dict:  # fmt: skip
    """Run the sweep and write the CSVs, the report and the figures to ``out``. Returns the
    cell rows, the run rows, the maximum slopes, the paths written and the wall time [s]."""
    from truckgym.eval.backend import check_backend

    cfg = make_config(quick, slopes, speeds, roughness_class=roughness_class, adhesion=adhesion,
                      tire_model=tire_model, vehicle=vehicle, payload=payload, seeds=seeds,
                      seed=seed,
                      control_hz=control_hz)  # fmt: skip
    rule = tables.SlopeRule.named(comfort_limit)
    backend, jobs = check_backend(backend, jobs, address)
    out_path = rp.out_dir(out)
    tasks = [CellRun(s, v, k, cfg.roughness_class, cfg.adhesion, cfg.tire_model, cfg.control_hz,
                     cfg.physics_hz, cfg.vehicle, cfg.payload)
             for v in cfg.speeds for s in cfg.slopes for k in cfg.seed_list]  # fmt: skip
    # slowest first (the time of a run goes with 1 / speed), so the pool's tail is short
    order = sorted(range(len(tasks)), key=lambda i: tasks[i].speed_kmh)
    t0 = time.perf_counter()
    results = run_tasks(run_cell, [tasks[i] for i in order], backend=backend, jobs=jobs,
                        address=address, desc="slope x speed runs",
                        fresh_process=cfg.tire_model == "bullet")  # fmt: skip
    wall = time.perf_counter() - t0
    runs = sorted(results, key=lambda r: (r["slope_pct"], r["speed_kmh"], r["seed"]))
    rows = aggregate(runs, cfg)
    jobs_text = f"Ray at {address or 'a new local instance'}" if backend == "ray" else (
        f"{jobs} local process(es)")  # fmt: skip
    csv_path = rp.write_csv(out_path / "slope_table.csv", rows, CELL_COLUMNS)
    runs_path = rp.write_csv(out_path / "slope_table_runs.csv", runs, RUN_COLUMNS)
    figures = {
        "a_v heat map": heatmap(out_path / "a_v_heatmap.png", rows, cfg, "a_v",
                                f"Seat a_v [m/s^2], paper road, {cfg.road_text}",
                                "a_v [m/s^2] (ISO 2631-1 comfort bands)", comfort=True),
        "maximum slope": plot_max_slope(out_path / "max_slope.png", rows, cfg, rule),
        "brake temperature": heatmap(out_path / "brake_temperature_heatmap.png", rows, cfg,
                                     "max_brake_temperature_c",
                                     "Hottest brake drum [C] (failure at 455 C)", "T [C]",
                                     digits=0),
    }  # fmt: skip
    report_path = write_report(out_path / "report.md", rows, cfg, rule, wall, jobs_text, figures)
    max_slopes = derive_max_slopes(rows, rule)
    log.info("slope table: %d cells (%d runs) in %.0f s wall (%s); %d failed; report %s",
             len(rows), len(runs), wall, jobs_text,
             sum(r["outcome"] != "completed" for r in rows), report_path)  # fmt: skip
    for v, m in max_slopes.items():
        log.info("  %5.0f km/h: max slope %s %%", v, m.text())
    return {
        "config": cfg,
        "rows": rows,
        "runs": runs,
        "max_slope": max_slopes,
        "csv": csv_path,
        "runs_csv": runs_path,
        "report": report_path,
        "figures": figures,
        "wall_time_s": wall,
    }


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
