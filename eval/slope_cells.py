"""The cells of the slope x speed table (``truckgym slope-table``): one constant-speed run of
``LongDownhillEnv`` per cell and seed (:func:`run_cell`, a row of ``slope_table_runs.csv``) and
the seeds of a cell aggregated into its row of ``slope_table.csv`` (:func:`aggregate`).

The run drives the env's ``target_speed`` action mode with the constant action for the cell's
speed (:class:`~truckgym.agents.controllers.Cruise`, the automatic gear choice: the sweep's
``gear="auto"``), or with ``gear="low"`` the ``descent`` mode's same target with the gear
request "down" held (:class:`~truckgym.agents.controllers.CruiseLow`: the lowest gear the
overspeed limit admits), the truck starting at that speed; it
records the seat values, the safety values, the emergency stop at the bottom (the stop
criterion) and the reduced heat-balance model's drum temperature over the same descent, and
judges the row by the criteria (:mod:`truckgym.eval.criteria`).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from truckgym.envs.observation import feature_index
from truckgym.envs.vehicle.config import PAPER_VEHICLE
from truckgym.eval.criteria import COMPLETED, CRITERIA, default_limits, judge
from truckgym.eval.runs import SEAT_COLUMNS
from truckgym.eval.sweep import GEARS, SweepConfig

OBS_GEAR = feature_index("gear")  # [-] the observation's gear (every observation set has it)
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
#: the seat and safety values of a run and of a cell (before the emergency stop's columns)
_RIDE_COLUMNS = (
    "descent_length_m",
    *SEAT_COLUMNS,
    "max_ltr",
    "max_sideslip_deg",
    "max_brake_temperature_c",
    "brake_limit_distance_m",
    "descent_driven_m",
    "reduced_model_temperature_c",
    "descent_gear",
)
#: the speeds and times of a run and of a cell (after the emergency stop's columns)
_TIME_COLUMNS = (
    "mean_downhill_speed_kmh",
    "mean_speed_kmh",
    "max_speed_kmh",
    "sim_time_s",
    "wall_time_s",
    "cpu_time_s",
)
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
    *_RIDE_COLUMNS,
    *STOP_COLUMNS[1:],
    *_TIME_COLUMNS,
    "roughness_class",
    "adhesion",
    "tire_model",
    "vehicle",
    "payload",
    "gear",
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
    *_RIDE_COLUMNS,
    *STOP_COLUMNS,
    *_TIME_COLUMNS,
)


# ----------------------------------------------------------------------------- one run
@dataclass(frozen=True, kw_only=True)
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
    gear: str = "auto"  # one of sweep.GEARS

    def __post_init__(self) -> None:
        if self.gear not in GEARS:
            raise ValueError(f"gear must be one of {GEARS}, got {self.gear!r}")


#: the fields of a :class:`CellRun` that are the sweep's (:class:`SweepConfig`'s) as they are
SWEEP_FIELDS = (
    "roughness_class",
    "adhesion",
    "tire_model",
    "control_hz",
    "physics_hz",
    "vehicle",
    "payload",
    "criteria",
    "anti_lock",
    "gear",
)


def run_cell(task: CellRun) -> dict:
    """Drive one cell at constant speed; the run's row (``RUN_COLUMNS``)."""
    from truckgym.agents.controllers import Cruise, CruiseLow
    from truckgym.envs.downhill import LongDownhillEnv
    from truckgym.envs.roads import paper_road
    from truckgym.envs.rollout import rollout

    t0, c0 = time.perf_counter(), time.process_time()
    v = task.speed_kmh
    stop = "stop" in task.criteria
    low = task.gear == "low"
    env = LongDownhillEnv(
        slope=task.slope_pct / 100.0,
        roughness_class=task.roughness_class,
        adhesion=task.adhesion,
        initial_speed_range=(v, v),
        tire_model=task.tire_model,
        control_hz=task.control_hz,
        physics_hz=task.physics_hz,
        action_mode="descent" if low else "target_speed",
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
    seen: dict = {"hot_station": math.nan, "gears": []}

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
        if d and d["start"] <= info["station"] <= d["end"]:
            seen["gears"].append(float(obs[OBS_GEAR]))
        if math.isnan(seen["hot_station"]) and hottest >= limit:
            seen["hot_station"] = float(info["station"])
        return False

    try:
        rec = rollout(
            env,
            CruiseLow(v) if low else Cruise(v),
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
        # the gear held down the descent: the median over its control steps (NaN: not reached)
        "descent_gear": float(np.median(seen["gears"])) if seen["gears"] else math.nan,
        **stop_columns(rec.info.get("emergency_stop")),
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
            low_gear=low,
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


def stop_columns(stop: dict | None) -> dict:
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
                            "descent_gear",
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
                    "gear": cfg.gear,
                }
            )
    return rows


__all__ = [
    "CELL_COLUMNS",
    "CRITERIA_COLUMNS",
    "RUN_COLUMNS",
    "STOP_COLUMNS",
    "SWEEP_FIELDS",
    "CellRun",
    "aggregate",
    "run_cell",
    "stop_columns",
]
