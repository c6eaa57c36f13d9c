"""Learnt limits on the long-downgrade world: per vehicle, payload and grade at a fixed height
difference, the speed and gear a ``descent`` policy holds, beside the evaluator's
constant-speed limit, GSRS and JTG D20, with the policy's own margins and the criterion its
choice tracks (``truckgym learnt-limits`` with a ``-v1`` policy; the references:
:mod:`~truckgym.eval.learnt_references`, the margins and the rule "tracks":
:mod:`~truckgym.eval.learnt_margins`, the report: :mod:`~truckgym.eval.learnt_descent_report`).

One run: ``LongDownhillEnv`` with the ``truckgym/LongDownhill-v1`` defaults
(:data:`~truckgym.envs.registration.V1_DEFAULTS`: the ``descent`` action and observation), the
vehicle and payload of the task, the paper road with a descent of ``height_difference /
slope`` (in [500, 40000] m), and by default the emergency stop one JTG truck stopping sight
distance before the bottom. Over the control steps with the front axle in the second half of
the descent (the emergency stop's own step excluded) it records the **settled speed** (median
[km/h]), the **held gear** (median of the observation's ``gear``), and the endurance-brake use
(mean applied level, the observation's ``retarder``, and mean power [kW],
``retarder_power``). The time limit is the registered one's mean speed over the whole road:
600 s per 3720 m (about 22 km/h), unless ``max_time`` is given.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from truckgym.envs.observation import feature_index
from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.backend import run_tasks
from truckgym.eval.criteria import COMPLETED, CRITERIA
from truckgym.eval.learnt_margins import MARGIN_COLUMNS, TRACK_TOLERANCE, grade_row, tracks
from truckgym.eval.learnt_margins import margin_columns as _margin_columns
from truckgym.eval.learnt_margins import verdicts as _verdicts
from truckgym.eval.learnt_policy import Policy, with_vehicle
from truckgym.eval.learnt_references import read_sweeps, references
from truckgym.eval.slope_cells import STOP_COLUMNS

#: [%] the grades of the long-downgrade world's training distribution
DESCENT_SLOPES = (3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0)
DEFAULT_HEIGHT_DIFFERENCE = 300.0  # [m]
#: [s/m] the registered time limit per metre of road: 600 s for the paper road's 3720 m
TIME_PER_METRE = 600.0 / 3720.0
#: columns of learnt_descent_runs.csv (one row per run)
DESCENT_RUN_COLUMNS = (
    "vehicle",
    "payload",
    "gross_mass_t",
    "slope_pct",
    "seed",
    "descent_length_m",
    "outcome",
    "reason",
    "settled_speed_kmh",
    "settled_gear",
    "endurance_level",
    "endurance_power_kw",
    "endurance_capacity_kw",
    "a_v",
    "max_brake_temperature_c",
    "max_ltr",
    "mean_downhill_speed_kmh",
    *MARGIN_COLUMNS,
    *STOP_COLUMNS,
    "sim_time_s",
    "wall_time_s",
)
#: columns of learnt_descent.csv (one row per vehicle, payload and grade)
DESCENT_COLUMNS = (
    "vehicle",
    "payload",
    "gross_mass_t",
    "slope_pct",
    "descent_length_m",
    "n_seeds",
    "failure_rate",
    "settled_median_kmh",
    "settled_p25_kmh",
    "settled_p75_kmh",
    "gear_median",
    "endurance_level",
    "endurance_power_kw",
    "endurance_capacity_kw",
    "limit_kmh",
    "limit_bound",
    "limit_binding",
    "limit_gear",
    "limit_auto_kmh",
    "limit_auto_bound",
    "limit_low_kmh",
    "limit_low_bound",
    "policy_minus_limit_kmh",
    "gsrs_kmh",
    "jtg_kmh",
    "max_brake_temperature_c",
    "a_v",
    *MARGIN_COLUMNS,
    "tracks",
    "tracks_rel_margin",
    "exceeded",
    *(f"limit_{c}_margin" for c in CRITERIA),
)
_GEAR, _LEVEL, _POWER = (feature_index(n) for n in ("gear", "retarder", "retarder_power"))
_COMFORT = "extremely uncomfortable"  # the slope table's default comfort limit
log = logging.getLogger(__name__)


# ----------------------------------------------------------------------------- arguments
def add_descent_arguments(parser: argparse.ArgumentParser) -> None:
    """The long-downgrade world's arguments of ``truckgym learnt-limits`` (a ``-v1`` policy)."""
    parser.add_argument(
        "--vehicles",
        nargs="+",
        default=None,
        help="-v1 policy: vehicle presets or TOMLs (default --vehicle, else all three presets)",
    )
    parser.add_argument(
        "--payloads",
        type=float,
        nargs="+",
        default=None,
        help="-v1 policy: fractions of the rated payload (default --payload, else 1)",
    )
    parser.add_argument(
        "--height-difference",
        type=float,
        default=None,
        help=f"-v1 policy: the descent's drop [m] (default {DEFAULT_HEIGHT_DIFFERENCE:g}); "
        "length = H / slope, in [500, 40000] m",
    )
    parser.add_argument(
        "--no-emergency-stop",
        dest="emergency_stop",
        action="store_false",
        help="-v1 policy: no emergency stop at the bottom (default: with it)",
    )
    parser.add_argument(
        "--abs",
        dest="anti_lock",
        action="store_const",
        const=True,
        default=None,
        help="-v1 policy: ABS on the service brakes (default: the policy's config, else off)",
    )
    parser.add_argument(
        "--tracks-tolerance",
        type=float,
        default=TRACK_TOLERANCE,
        help="relative margins within this of the smallest are tracked too (default 0.05)",
    )


def check_height_difference(value, slopes) -> float:
    """The height difference [m], checked by the env's own rule for every slope [%] (the
    descent, value / slope, in [500, 40000] m); ``ValueError`` naming ``height_difference``."""
    from truckgym.envs.scenario import LongDownhill, ScenarioParams

    for s in slopes:
        source = LongDownhill(ScenarioParams(slope=s / 100.0, roughness_class=None), None, value)
    return source.height_difference


# ----------------------------------------------------------------------------- one run
@dataclass(frozen=True, kw_only=True)
class DescentRun:
    """One run of the policy (picklable task for the backends)."""

    policy: Policy  # its env_kwargs hold the run's vehicle and payload
    slope_pct: float  # [%]
    seed: int
    height_difference: float  # [m]
    roughness_class: str | None
    adhesion: str | float
    initial_speed_range: tuple[float, float] | None  # [km/h] None: the env's default
    max_time: float | None  # [s] None: TIME_PER_METRE of the road
    emergency_stop: bool
    anti_lock: bool | None  # None: the policy's config, else the env's default
    comfort_limit: float  # [m/s^2] the rule's

    @property
    def descent_length(self) -> float:
        return 100.0 * self.height_difference / self.slope_pct  # [m]


def run_descent(task: DescentRun) -> dict:
    """One episode of the policy on the long downgrade; the run's row (``DESCENT_RUN_COLUMNS``)."""
    from truckgym.envs.downhill import LongDownhillEnv
    from truckgym.envs.registration import V1_DEFAULTS
    from truckgym.envs.roads import paper_road
    from truckgym.envs.rollout import rollout
    from truckgym.eval.learnt_limits import load
    from truckgym.eval.slope_cells import stop_columns

    t0 = time.perf_counter()
    ctrl = load(task.policy)
    kw = {**V1_DEFAULTS, **dict(task.policy.env_kwargs)}
    for key, value in (
        ("initial_speed_range", task.initial_speed_range),
        ("emergency_stop_at", "bottom" if task.emergency_stop else None),
        ("anti_lock", task.anti_lock),
    ):
        if value is not None:
            kw[key] = value
    slope = task.slope_pct / 100.0
    env = LongDownhillEnv(
        slope=slope,
        height_difference=task.height_difference,
        roughness_class=task.roughness_class,
        adhesion=task.adhesion,
        **kw,
    )
    max_time = task.max_time
    if max_time is None:
        road = paper_road(slope=slope, road_class=None, downhill_length=task.descent_length)
        max_time = TIME_PER_METRE * road.length  # [s]
    window: list[tuple] = []  # (speed [km/h], gear, level [-], power [kW]) on the second half
    seen: dict = {}

    def settle(obs, reward, terminated, truncated, info) -> None:
        if info["termination"] == "emergency_stop":
            return  # the stop is judged by its own criterion, not as part of the drive
        seen["info"] = info
        d = info["descent"]
        if 0.5 * (d["start"] + d["end"]) <= info["station"] <= d["end"]:
            o = np.asarray(obs, dtype=float)
            window.append((3.6 * info["speed"], o[_GEAR], o[_LEVEL], o[_POWER]))

    try:
        if env.action_space.shape != ctrl.model.action_space.shape:
            raise ValueError(
                f"model's action space {ctrl.model.action_space.shape} does not match the env's "
                f"{env.action_space.shape} (action_mode {env.action_mode!r})"
            )
        steps = math.ceil(max_time * env.control_hz)
        rec = rollout(env, ctrl, on_step=settle, seed=task.seed, max_steps=steps)
    finally:
        env.close()
    info = seen.get("info", rec.info)
    m, veh = info["metrics"], rec.info["vehicle"]
    d = rec.info["descent"]
    w = np.array(window, dtype=float).reshape(-1, 4)
    down = m["mean_downhill_speed"]
    row = {
        "vehicle": veh["name"],
        "payload": veh["payload"],
        "gross_mass_t": veh["gross_mass"] / 1000.0,
        "slope_pct": task.slope_pct,
        "seed": task.seed,
        "descent_length_m": d["end"] - d["start"],
        "outcome": "completed" if rec.reason in COMPLETED else "failed",
        "reason": rec.reason,
        "settled_speed_kmh": float(np.median(w[:, 0])) if len(w) else math.nan,
        "settled_gear": float(np.median(w[:, 1])) if len(w) else math.nan,
        "endurance_level": float(np.mean(w[:, 2])) if len(w) else math.nan,
        "endurance_power_kw": float(np.mean(w[:, 3])) if len(w) else math.nan,
        "endurance_capacity_kw": veh["endurance_brake_max_power"] / 1000.0,
        "a_v": float(m["a_v"]),
        # [C] the drive down's, before the stop's own step (the slope table's brake criterion)
        "max_brake_temperature_c": float(m["max_brake_temperature_drive"]),
        "max_ltr": float(m["max_ltr"]),
        "mean_downhill_speed_kmh": math.nan if down is None else 3.6 * float(down),
        "sim_time_s": float(rec.info["metrics"]["time"]),
        **stop_columns(rec.info.get("emergency_stop")),
    }
    row |= _margin_columns(_verdicts(row, task.comfort_limit, task.emergency_stop))
    row["wall_time_s"] = time.perf_counter() - t0
    return row


# ----------------------------------------------------------------------------- the table
@dataclass(frozen=True, kw_only=True)
class DescentTable:
    """The settings of a long-downgrade table (:func:`descent_table` checks the world's; the
    road's and the runs' are ``learnt_limits.run``'s, checked there)."""

    vehicles: tuple[str, ...]
    payloads: tuple[float, ...]  # [-]
    slopes: tuple[float, ...]  # [%]
    height_difference: float  # [m]
    emergency_stop: bool = True
    anti_lock: bool | None = None
    tolerance: float = TRACK_TOLERANCE  # [-] of the rule "tracks"
    sweep: tuple[str, ...] = ()  # slope_table.csv paths
    seeds: int = 5
    seed: int = 0
    roughness_class: str | None = "B"
    adhesion: str | float = "dry_asphalt"
    initial_speed_range: tuple[float, float] | None = None  # [km/h]
    max_time: float | None = None  # [s]
    rule: tables.SlopeRule = field(default_factory=lambda: tables.SlopeRule.named(_COMFORT))


def check_vehicles(vehicles, vehicle) -> tuple[str, ...]:
    """The vehicles of a table: ``vehicles``, else ``[vehicle]``, else the three presets;
    each checked (``ValueError`` naming ``vehicles``)."""
    from truckgym.envs.vehicle.config import VehicleConfig
    from truckgym.eval.runs import vehicle_config

    if vehicles is None:
        return VehicleConfig.presets() if vehicle is None else (vehicle,)
    if isinstance(vehicles, str) or not vehicles:
        raise ValueError(f"vehicles must be a non-empty list of presets or TOMLs, got {vehicles!r}")
    for v in vehicles:
        try:
            vehicle_config(v, 1.0)
        except ValueError as exc:
            raise ValueError(f"vehicles: {exc}") from exc
    return tuple(dict.fromkeys(vehicles))


def descent_table(
    *,
    vehicles=None,
    payloads=None,
    vehicle=None,
    payload=None,
    slopes=None,
    height_difference=None,
    emergency_stop=True,
    anti_lock=None,
    tracks_tolerance=TRACK_TOLERANCE,
    sweep=(),
) -> DescentTable:
    """The world's settings of a table, checked (errors name the argument): the vehicles
    (:func:`check_vehicles`), the payloads (``payloads``, else ``[payload]``, else 1), the
    grades (default :data:`DESCENT_SLOPES`), the height difference (default
    :data:`DEFAULT_HEIGHT_DIFFERENCE`, every descent in [500, 40000] m), the rule's tolerance
    and the sweep files (read once here)."""
    from truckgym.eval import sweep as sw

    slopes = sw.slope_values("slopes", DESCENT_SLOPES if slopes is None else slopes)
    h = DEFAULT_HEIGHT_DIFFERENCE if height_difference is None else height_difference
    if payloads is None:
        payloads = [1.0 if payload is None else payload]
    if isinstance(anti_lock, str) or anti_lock not in (None, True, False):
        raise ValueError(f"anti_lock must be None, True or False, got {anti_lock!r}")
    tracks({}, tracks_tolerance)  # checks the tolerance
    if sweep:
        read_sweeps(sweep)
    return DescentTable(
        vehicles=check_vehicles(vehicles, vehicle),
        payloads=sw.values("payloads", payloads, 0.0, 1.5),
        slopes=slopes,
        height_difference=check_height_difference(h, slopes),
        emergency_stop=bool(emergency_stop),
        anti_lock=anti_lock,
        tolerance=float(tracks_tolerance),
        sweep=tuple(str(p) for p in sweep),
    )


def tasks_of(policy: Policy, t: DescentTable) -> list[DescentRun]:
    """The runs of the table, longest descent (gentlest grade) first."""
    out = [
        DescentRun(
            policy=with_vehicle(policy, v, p),
            slope_pct=s,
            seed=k,
            height_difference=t.height_difference,
            roughness_class=t.roughness_class,
            adhesion=t.adhesion,
            initial_speed_range=t.initial_speed_range,
            max_time=t.max_time,
            emergency_stop=t.emergency_stop,
            anti_lock=t.anti_lock,
            comfort_limit=t.rule.comfort_limit,
        )
        for v in t.vehicles
        for p in t.payloads
        for s in t.slopes
        for k in range(t.seed, t.seed + t.seeds)
    ]
    return sorted(out, key=lambda r: -r.descent_length)


def per_grade(runs: list[dict], t: DescentTable, sweep_rows: list[dict] | None) -> list[dict]:
    """One row per vehicle, payload and grade (``DESCENT_COLUMNS``), in the runs' order."""
    groups: dict[tuple, list[dict]] = {}
    for r in runs:
        groups.setdefault((r["vehicle"], r["payload"], r["slope_pct"]), []).append(r)
    out = []
    for (vehicle, payload, slope), rs in groups.items():
        row = grade_row(
            rs, comfort_limit=t.rule.comfort_limit, stop=t.emergency_stop, tolerance=t.tolerance
        )
        ref = references(
            sweep_rows,
            vehicle,
            payload,
            slope,
            length_m=row["descent_length_m"],
            mass_kg=1000.0 * row["gross_mass_t"],
        )
        row |= ref
        row["policy_minus_limit_kmh"] = row["settled_median_kmh"] - ref["limit_kmh"]
        out.append(row)
    return out


def run_table(policy: Policy, t: DescentTable, out_path, *, backend, jobs, address) -> dict:
    """Run the table's tasks and write ``learnt_descent.csv``, ``learnt_descent_runs.csv``,
    ``report.md`` and ``learnt_descent.png`` to ``out_path``."""
    from truckgym.eval.learnt_descent_report import plot_descent, write_descent_report

    sweep_rows = read_sweeps(t.sweep) if t.sweep else None
    tasks = tasks_of(policy, t)
    t0 = time.perf_counter()
    results = run_tasks(
        run_descent, tasks, backend=backend, jobs=jobs, address=address, desc="policy runs"
    )
    wall = time.perf_counter() - t0
    from truckgym.eval.runs import vehicle_config

    rank = {vehicle_config(v, 1.0).name: i for i, v in enumerate(t.vehicles)}
    runs = sorted(
        results,
        key=lambda r: (rank.get(r["vehicle"], 0), r["payload"], r["slope_pct"], r["seed"]),
    )
    rows = per_grade(runs, t, sweep_rows)
    runs_csv = rp.write_csv(out_path / "learnt_descent_runs.csv", runs, DESCENT_RUN_COLUMNS)
    csv_path = rp.write_csv(out_path / "learnt_descent.csv", rows, DESCENT_COLUMNS)
    fig = plot_descent(out_path / "learnt_descent.png", rows, t)
    rep = write_descent_report(out_path / "report.md", policy, rows, t, wall=wall, fig=fig)
    log.info("learnt limits (descent): %d runs in %.0f s wall; report %s", len(runs), wall, rep)
    return {
        "runs": runs,
        "grades": rows,
        "csv": csv_path,
        "runs_csv": runs_csv,
        "report": rep,
        "figures": {"descent": fig},
        "wall_time_s": wall,
    }


__all__ = [
    "DEFAULT_HEIGHT_DIFFERENCE",
    "DESCENT_COLUMNS",
    "DESCENT_RUN_COLUMNS",
    "DESCENT_SLOPES",
    "TIME_PER_METRE",
    "DescentRun",
    "DescentTable",
    "add_descent_arguments",
    "check_height_difference",
    "check_vehicles",
    "descent_table",
    "per_grade",
    "run_descent",
    "run_table",
    "tasks_of",
]
