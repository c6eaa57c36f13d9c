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
``max_slope.png`` and ``brake_temperature_heatmap.png`` (the rule, the report and the figures:
:mod:`truckgym.eval.slope_report`).
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle.config import PAPER_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.backend import BACKENDS, run_tasks
from truckgym.eval.criteria import COMPLETED, CRITERIA, binding, default_limits, judge
from truckgym.eval.criteria_report import criteria_map, criteria_max_slopes
from truckgym.eval.slope_report import (  # the rule is the slope table's: re-exported
    COMFORTABLE,
    derive_max_slopes,
    heatmap,
    paper_max_slopes,
    plot_max_slope,
    write_report,
)
from truckgym.eval.sweep import SweepConfig

log = logging.getLogger(__name__)

DEFAULT_SLOPES = tuple(float(s) for s in range(2, 11))  # [%]
DEFAULT_SPEEDS = tuple(float(v) for v in range(20, 101, 10))  # [km/h]
QUICK_SLOPES = (2.0, 4.0, 6.0, 8.0, 10.0)  # [%]
QUICK_SPEEDS = (40.0, 60.0, 80.0, 100.0)  # [km/h]
#: the quick run's companion table: a long downgrade at a fixed drop (slopes at equal energy)
QUICK_HEIGHT_DIFFERENCE = 300.0  # [m]
QUICK_LONG_SLOPES = (4.0, 6.0, 8.0, 10.0)  # [%] (2 % at 300 m would be a 15 km descent)
QUICK_LONG_SPEEDS = (40.0, 60.0, 80.0)  # [km/h] JTG's design speeds of mountain highways
DEFAULT_COMFORT_LIMIT = "extremely uncomfortable"

#: the emergency stop's columns (the stop criterion; NaN without a stop)
STOP_COLUMNS = (
    "stop_outcome",
    "stop_initial_speed_kmh",
    "stop_total_distance_m",
    "sight_distance_m",
    "stop_overrun_m",
    "stop_mfdd",
    "stop_drum_start_c",
    "stop_fade_start",
)
#: per criterion: passed (every seed) and the margin (the worst seed's), limit - value
CRITERIA_COLUMNS = tuple(f"{c}_{k}" for c in CRITERIA for k in ("ok", "margin"))
#: columns of slope_table.csv (one row per cell)
CELL_COLUMNS = (
    "slope_pct",
    "speed_kmh",
    "outcome",
    "reason",
    "n_seeds",
    "n_failed",
    "failed_criteria",
    *CRITERIA_COLUMNS,
    "descent_length_m",
    "a_w_x",
    "a_w_y",
    "a_w_z",
    "a_v",
    "l_aw_db",
    "comfort_label",
    "max_ltr",
    "max_sideslip_deg",
    "max_brake_temperature_c",
    "brake_limit_distance_m",
    "descent_driven_m",
    "reduced_model_temperature_c",
    *STOP_COLUMNS[1:],
    "mean_downhill_speed_kmh",
    "mean_speed_kmh",
    "max_speed_kmh",
    "sim_time_s",
    "wall_time_s",
    "cpu_time_s",
    "roughness_class",
    "adhesion",
    "tire_model",
    "vehicle",
    "payload",
)
#: columns of slope_table_runs.csv (one row per run)
RUN_COLUMNS = (
    "slope_pct",
    "speed_kmh",
    "seed",
    "outcome",
    "reason",
    "failed_criteria",
    *CRITERIA_COLUMNS,
    "end_station_m",
    "descent_length_m",
    "a_w_x",
    "a_w_y",
    "a_w_z",
    "a_v",
    "l_aw_db",
    "comfort_label",
    "max_ltr",
    "max_sideslip_deg",
    "max_brake_temperature_c",
    "brake_limit_distance_m",
    "descent_driven_m",
    "reduced_model_temperature_c",
    *STOP_COLUMNS,
    "mean_downhill_speed_kmh",
    "mean_speed_kmh",
    "max_speed_kmh",
    "sim_time_s",
    "wall_time_s",
    "cpu_time_s",
)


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
    vehicle: str = PAPER_VEHICLE  # preset name or vehicle TOML path
    payload: float = 1.0  # [-]
    descent_length: float | None = None  # [m] None: the paper road's own
    criteria: tuple[str, ...] = CRITERIA
    anti_lock: bool = True
    comfort_limit: float = 2.0  # [m/s^2] the rule's


def run_cell(task: CellRun) -> dict:
    """Drive one cell at constant speed; the run's row (``RUN_COLUMNS``)."""
    from truckgym.agents.controllers import Cruise
    from truckgym.envs.downhill import LongDownhillEnv
    from truckgym.envs.roads import paper_road
    from truckgym.envs.rollout import rollout

    t0, c0 = time.perf_counter(), time.process_time()
    v = task.speed_kmh
    stop = "stop" in task.criteria
    env = LongDownhillEnv(
        slope=task.slope_pct / 100.0,
        roughness_class=task.roughness_class,
        adhesion=task.adhesion,
        initial_speed_range=(v, v),
        tire_model=task.tire_model,
        control_hz=task.control_hz,
        physics_hz=task.physics_hz,
        action_mode="target_speed",
        vehicle=task.vehicle,
        payload=task.payload,
        descent_length=task.descent_length,
        anti_lock=task.anti_lock,
        emergency_stop_at="bottom" if stop else None,
        # the cell's speed plays the design speed (JTG's tables are per design speed)
        emergency_stop_design_speed=min(max(v, 20.0), 120.0) if stop else None,
    )
    # [m] the env's road (LongDownhill builds this spec): twice its time at v plus 60 s
    length = paper_road(
        slope=task.slope_pct / 100.0,
        road_class=task.roughness_class,
        adhesion=task.adhesion,
        downhill_length=task.descent_length,
    ).length
    max_time = 2.0 * length / (v / 3.6) + 60.0  # [s]
    limit = default_limits().brake_temperature  # [C]
    seen: dict = {"hot_station": math.nan}

    def on_step(obs, reward, terminated, truncated, info):
        # the values of the drive down, before the emergency stop's own step: the stop is
        # judged by its own criterion (its braking is not ride comfort)
        if info["termination"] == "emergency_stop":
            return False
        seen["info"] = info
        d = info.get("descent")
        hottest = float(info["metrics"]["max_brake_temperature"])  # [C] so far
        if "top_temperature" not in seen and d and info["station"] >= d["start"]:
            seen["top_temperature"] = hottest
        if math.isnan(seen["hot_station"]) and hottest >= limit:
            seen["hot_station"] = float(info["station"])
        return False

    try:
        rec = rollout(
            env,
            Cruise(v),
            on_step=on_step,
            seed=task.seed,
            max_steps=math.ceil(max_time * task.control_hz),
        )
    finally:
        env.close()
    reason = rec.reason
    info = seen.get("info", rec.info)
    m = info["metrics"]
    a_v = float(m["a_v"])
    down = m["mean_downhill_speed"]
    descent = rec.info.get("descent") or {}
    d0, d1 = descent.get("start", math.nan), descent.get("end", math.nan)
    row = {
        "slope_pct": task.slope_pct,
        "speed_kmh": v,
        "seed": task.seed,
        "outcome": "completed" if reason in COMPLETED else "failed",
        "reason": reason,
        "end_station_m": float(rec.info["station"]),
        "descent_length_m": d1 - d0,
        "a_w_x": float(m["a_w"][0]),
        "a_w_y": float(m["a_w"][1]),
        "a_w_z": float(m["a_w"][2]),
        "a_v": a_v,
        "l_aw_db": _l_aw(a_v),
        "comfort_label": m["comfort_label"],
        "max_ltr": float(m["max_ltr"]),
        "max_sideslip_deg": math.degrees(float(m["max_sideslip"])),
        "max_brake_temperature_c": float(m["max_brake_temperature"]),
        # [m] how far down the descent the hottest drum reached the brake limit (nan: never)
        "brake_limit_distance_m": seen["hot_station"] - d0,
        "mean_downhill_speed_kmh": math.nan if down is None else 3.6 * float(down),
        "mean_speed_kmh": 3.6 * float(m["mean_speed"]),
        "max_speed_kmh": 3.6 * float(m["max_speed"]),
        "sim_time_s": float(rec.info["metrics"]["time"]),
        **_stop_columns(rec.info.get("emergency_stop")),
    }
    # the reduced model (vehicle_descent_temperatures) over the same descent at the same speed,
    # from the drums' temperature at its top: the heat balance the full run should agree with
    driven = min(float(info["station"]), d1) - d0  # [m] down the descent before the stop
    row["descent_driven_m"] = driven
    row["reduced_model_temperature_c"] = math.nan
    if driven > 0.0 and "top_temperature" in seen:
        from truckgym.envs.vehicle.config import VehicleConfig
        from truckgym.envs.vehicle.descent import vehicle_descent_temperatures

        cfg = VehicleConfig.coerce(task.vehicle, task.payload)
        t_red = vehicle_descent_temperatures(
            cfg,
            task.slope_pct / 100.0,
            driven,
            v / 3.6,
            initial_temperature=seen["top_temperature"],
        )
        row["reduced_model_temperature_c"] = float(np.max(t_red))
    verdicts = judge(row, task.criteria, task.comfort_limit)
    for c in CRITERIA:
        vd = verdicts.get(c)
        row[f"{c}_ok"] = None if vd is None else vd.ok
        row[f"{c}_margin"] = math.nan if vd is None else vd.margin
    row["failed_criteria"] = ";".join(c for c, vd in verdicts.items() if not vd.ok)
    row["wall_time_s"] = time.perf_counter() - t0
    row["cpu_time_s"] = time.process_time() - c0  # this process's CPU time: load-independent
    return row


def _stop_columns(stop: dict | None) -> dict:
    """The emergency stop's columns (NaN when no stop ran)."""
    if not stop:
        return {"stop_outcome": "", **dict.fromkeys(STOP_COLUMNS[1:], math.nan)}
    return {
        "stop_outcome": stop["outcome"],
        "stop_initial_speed_kmh": 3.6 * stop["initial_speed"],
        "stop_total_distance_m": stop["total_distance"],
        "sight_distance_m": stop["sight_distance"],
        "stop_overrun_m": -stop["margin"],
        "stop_mfdd": stop["mfdd"],
        "stop_drum_start_c": stop["drum_temperature_start"],
        "stop_fade_start": stop["fade_start"],
    }


def _mean(rs: list[dict], key: str) -> float:
    vals = [float(r[key]) for r in rs if not math.isnan(float(r[key]))]
    return float(np.mean(vals)) if vals else math.nan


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
            down = [
                r["mean_downhill_speed_kmh"]
                for r in rs
                if not math.isnan(r["mean_downhill_speed_kmh"])
            ]
            crit = {}
            for c in CRITERIA:
                oks = [r[f"{c}_ok"] for r in rs]
                margins = [r[f"{c}_margin"] for r in rs if not math.isnan(r[f"{c}_margin"])]
                crit[f"{c}_ok"] = None if oks[0] is None else all(oks)
                crit[f"{c}_margin"] = min(margins) if margins else math.nan
            failed = [c for c in CRITERIA if crit[f"{c}_ok"] is False]
            hot = [
                r["brake_limit_distance_m"]
                for r in rs
                if not math.isnan(r["brake_limit_distance_m"])
            ]
            rows.append(
                {
                    "slope_pct": s,
                    "speed_kmh": v,
                    "outcome": "failed" if fails else "completed",
                    "reason": Counter(fails).most_common(1)[0][0] if fails else rs[0]["reason"],
                    "n_seeds": len(rs),
                    "n_failed": len(fails),
                    "failed_criteria": ";".join(failed),
                    **crit,
                    "descent_length_m": float(np.mean([r["descent_length_m"] for r in rs])),
                    "brake_limit_distance_m": min(hot) if hot else math.nan,
                    **{
                        k: _mean(rs, k)
                        for k in (
                            "descent_driven_m",
                            "reduced_model_temperature_c",
                            *STOP_COLUMNS[1:],
                        )
                    },
                    "max_speed_kmh": max(r["max_speed_kmh"] for r in rs),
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
                }
            )
    return rows


# ----------------------------------------------------------------------------- command
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/slope-table", help="output directory")
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"coarse grid: slopes {QUICK_SLOPES} %%, speeds {QUICK_SPEEDS} km/h "
        "and a 300 m long-downgrade table (about 4 min on 2 idle "
        "cores)",
    )
    parser.add_argument(
        "--slopes",
        type=float,
        nargs="+",
        default=None,
        help="descent slopes [%%] (default 2 3 ... 10)",
    )
    parser.add_argument(
        "--speeds",
        type=float,
        nargs="+",
        default=None,
        help="constant speeds [km/h] (default 20 30 ... 100)",
    )
    parser.add_argument(
        "--roughness-class", default="B", help="ISO 8608 class A-H or 'smooth' (default B)"
    )
    parser.add_argument(
        "--adhesion",
        default="dry_asphalt",
        help="surface condition name (dry_asphalt, wet_asphalt, snow, ice, "
        "gravel, grass) or theta in (0, 1.2]",
    )
    parser.add_argument(
        "--tire-model",
        default="lugre",
        help="lugre, lugre_lumped, magic_formula or bullet (the last three are 10-20x slower)",
    )
    parser.add_argument(
        "--vehicle",
        default=PAPER_VEHICLE,
        help="vehicle preset or TOML (default %(default)s, the paper's kind)",
    )
    parser.add_argument(
        "--payload",
        type=float,
        default=1.0,
        help="fraction of the rated payload, 0-1.5 (default 1)",
    )
    parser.add_argument("--seeds", type=int, default=1, help="runs per cell (road seeds)")
    parser.add_argument("--seed", type=int, default=0, help="first env seed")
    parser.add_argument(
        "--control-hz",
        type=float,
        default=5.0,
        help="env control rate [Hz], the action is constant (default 5)",
    )
    parser.add_argument(
        "--comfort-limit",
        default=DEFAULT_COMFORT_LIMIT,
        help="a_v limit of the maximum-slope rule: an ISO 2631-1 reaction "
        "(its onset) or m/s^2 (default 'extremely uncomfortable', "
        "2 m/s^2)",
    )
    parser.add_argument(
        "--descent-length",
        type=float,
        default=None,
        help="descent length [m] (default the paper road's 2000 m)",
    )
    parser.add_argument(
        "--height-difference",
        type=float,
        default=None,
        help="descent drop [m] instead: length = H / slope, so slopes compare at equal energy",
    )
    parser.add_argument(
        "--long-downgrade",
        type=float,
        default=None,
        help="with --quick: the height difference [m] of the companion "
        f"long-downgrade table (default {QUICK_HEIGHT_DIFFERENCE:g}; 0 "
        "for none)",
    )
    parser.add_argument(
        "--criteria",
        default=",".join(CRITERIA),
        help="criteria the cells are judged by, comma-separated (default all: %(default)s)",
    )
    parser.add_argument(
        "--no-abs",
        dest="anti_lock",
        action="store_false",
        help="service brakes without ABS (default with: N3 trucks have it)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="local worker processes (default: the CPUs available)",
    )
    parser.add_argument(
        "--backend", default="local", choices=BACKENDS, help="local processes or a Ray cluster"
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray cluster address ('auto', 'host:port'; default: a new local instance)",
    )


def make_config(quick: bool, slopes, speeds, **kw) -> SweepConfig:
    if quick not in (True, False):
        raise ValueError(f"quick must be True or False, got {quick!r}")
    return SweepConfig(
        slopes=tuple(slopes) if slopes is not None else QUICK_SLOPES if quick else DEFAULT_SLOPES,
        speeds=tuple(speeds) if speeds is not None else QUICK_SPEEDS if quick else DEFAULT_SPEEDS,
        **kw,
    )


def run(
    out: str = "out/slope-table",
    *,
    quick: bool = False,
    slopes=None,
    speeds=None,
    roughness_class: str | None = "B",
    adhesion: str | float = "dry_asphalt",
    tire_model: str = "lugre",
    vehicle: str = PAPER_VEHICLE,
    payload: float = 1.0,
    seeds: int = 1,
    seed: int = 0,
    control_hz: float = 5.0,
    descent_length: float | None = None,
    height_difference: float | None = None,
    long_downgrade: float | None = None,
    criteria=CRITERIA,
    anti_lock: bool = True,
    comfort_limit=DEFAULT_COMFORT_LIMIT,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    """Run the sweep and write the CSVs, the report and the figures to ``out``. Returns the
    cell rows, the run rows, the maximum slopes (the comfort rule's, and per criterion), the
    paths written and the wall time [s].

    With ``quick`` and neither ``descent_length`` nor ``height_difference``, a second table
    follows in ``out/long-downgrade``: a descent of ``long_downgrade`` [m] height difference
    (default :data:`QUICK_HEIGHT_DIFFERENCE`; 0 for none) on :data:`QUICK_LONG_SLOPES` x
    :data:`QUICK_LONG_SPEEDS`, returned under ``"long_downgrade"``."""
    from truckgym.eval.backend import check_backend

    common = {
        "roughness_class": roughness_class,
        "adhesion": adhesion,
        "tire_model": tire_model,
        "vehicle": vehicle,
        "payload": payload,
        "seeds": seeds,
        "seed": seed,
        "control_hz": control_hz,
        "criteria": criteria,
        "anti_lock": anti_lock,
    }
    cfg = make_config(
        quick,
        slopes,
        speeds,
        descent_length=descent_length,
        height_difference=height_difference,
        **common,
    )
    companion = None
    if quick and descent_length is None and height_difference is None:
        h = (
            QUICK_HEIGHT_DIFFERENCE
            if long_downgrade is None
            else scalar_in_range("long_downgrade", long_downgrade, 0.0, 4800.0)
        )
        if h > 0.0:
            companion = make_config(
                False, QUICK_LONG_SLOPES, QUICK_LONG_SPEEDS, height_difference=h, **common
            )
    elif long_downgrade is not None:
        raise ValueError(
            "long_downgrade only goes with quick and no descent_length or "
            f"height_difference, got long_downgrade={long_downgrade!r}"
        )
    rule = tables.SlopeRule.named(comfort_limit)
    backend, jobs = check_backend(backend, jobs, address)
    out_path = rp.out_dir(out)
    result = _sweep(cfg, rule, out_path, backend, jobs, address, "paper road")
    if companion is not None:
        result["long_downgrade"] = _sweep(
            companion,
            rule,
            rp.out_dir(out_path / "long-downgrade"),
            backend,
            jobs,
            address,
            "long downgrade",
        )
    return result


def _sweep(cfg: SweepConfig, rule, out_path, backend, jobs, address, label: str) -> dict:
    tasks = [
        CellRun(
            s,
            v,
            k,
            cfg.roughness_class,
            cfg.adhesion,
            cfg.tire_model,
            cfg.control_hz,
            cfg.physics_hz,
            cfg.vehicle,
            cfg.payload,
            cfg.descent_length_for(s),
            cfg.criteria,
            cfg.anti_lock,
            rule.comfort_limit,
        )
        for v in cfg.speeds
        for s in cfg.slopes
        for k in cfg.seed_list
    ]
    # longest first (the time of a run goes with length / speed), so the pool's tail is short
    order = sorted(range(len(tasks)), key=lambda i: -cfg.length_weight(tasks[i]))
    t0 = time.perf_counter()
    results = run_tasks(
        run_cell,
        [tasks[i] for i in order],
        backend=backend,
        jobs=jobs,
        address=address,
        desc=f"slope x speed runs ({label})",
        fresh_process=cfg.tire_model == "bullet",
    )
    wall = time.perf_counter() - t0
    runs = sorted(results, key=lambda r: (r["slope_pct"], r["speed_kmh"], r["seed"]))
    rows = aggregate(runs, cfg)
    jobs_text = (
        f"Ray at {address or 'a new local instance'}"
        if backend == "ray"
        else (f"{jobs} local process(es)")
    )
    csv_path = rp.write_csv(out_path / "slope_table.csv", rows, CELL_COLUMNS)
    runs_path = rp.write_csv(out_path / "slope_table_runs.csv", runs, RUN_COLUMNS)
    road = f"{label}, {cfg.descent_text}"
    figures = {
        "a_v heat map": heatmap(
            out_path / "a_v_heatmap.png",
            rows,
            cfg,
            "a_v",
            f"Seat a_v [m/s^2], {road}, {cfg.road_text}",
            "a_v [m/s^2] (ISO 2631-1 comfort bands)",
            comfort=True,
            paper_fail=cfg.is_paper_road,
        ),
        "maximum slope": plot_max_slope(out_path / "max_slope.png", rows, cfg, rule),
        "brake temperature": heatmap(
            out_path / "brake_temperature_heatmap.png",
            rows,
            cfg,
            "max_brake_temperature_c",
            "Hottest brake drum [C] (limit 260 C, failure at 455 C)",
            "T [C]",
            digits=0,
            paper_fail=cfg.is_paper_road,
        ),
        "criteria map": criteria_map(
            out_path / "criteria_map.png", rows, cfg, f"Criteria, {road}, {cfg.vehicle_config.name}"
        ),
    }
    report_path = write_report(out_path / "report.md", rows, cfg, rule, wall, jobs_text, figures)
    max_slopes = derive_max_slopes(rows, rule)
    per_criterion = criteria_max_slopes(rows, cfg.slopes, cfg.speeds)
    log.info(
        "slope table (%s): %d cells (%d runs) in %.0f s wall (%s); %d failed; report %s",
        label,
        len(rows),
        len(runs),
        wall,
        jobs_text,
        sum(r["outcome"] != "completed" or bool(r["failed_criteria"]) for r in rows),
        report_path,
    )
    for v, per in per_criterion.items():
        b = binding({c: m for c, m in per.items() if c != "combined"})
        log.info(
            "  %5.0f km/h: max slope %s %% (binding: %s)",
            v,
            per["combined"].text(),
            ", ".join(b) or "none on the grid",
        )
    return {
        "config": cfg,
        "rows": rows,
        "runs": runs,
        "max_slope": max_slopes,
        "max_slope_by_criterion": per_criterion,
        "csv": csv_path,
        "runs_csv": runs_path,
        "report": report_path,
        "figures": figures,
        "wall_time_s": wall,
    }


__all__ = [
    "CELL_COLUMNS",
    "COMFORTABLE",
    "RUN_COLUMNS",
    "CellRun",
    "aggregate",
    "derive_max_slopes",
    "heatmap",
    "make_config",
    "paper_max_slopes",
    "plot_max_slope",
    "run",
    "run_cell",
    "write_report",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
