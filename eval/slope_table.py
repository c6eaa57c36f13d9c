"""Slope x speed table of the seed paper (Tables 2 and 4) against JTG D20 (Table 3).

Every cell is one run (per seed) of ``LongDownhillEnv`` - the seed paper's road: 160 m lead-in,
1100 m S-curve (R 500 / 528 m), 160 m exit, 2000 m descent of the cell's slope, 300 m run-out -
at the cell's constant speed: the env's ``target_speed`` action mode with the constant action
for that speed, tracked by the env's built-in cruise controller (``SpeedController``: a PI loop
on the speed error with gravity feed-forward, the hydraulic retarder first and the service
brake only once the retarder is saturated), the truck starting at the cell speed; with
``--gear low`` the ``descent`` mode's same target with the gear request "down" held instead
(the lowest gear at or below the 2500 rpm overspeed limit: the most engine braking). A run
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
import time

from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle.config import PAPER_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.arguments import (
    add_paper_vehicle_arguments,
    add_slopes_argument,
    add_speeds_argument,
)
from truckgym.eval.backend import BACKENDS, run_tasks
from truckgym.eval.criteria import CRITERIA, binding
from truckgym.eval.criteria_report import criteria_map, criteria_max_slopes
from truckgym.eval.slope_cells import (  # the cells of the table: re-exported
    CELL_COLUMNS,
    CRITERIA_COLUMNS,
    RUN_COLUMNS,
    STOP_COLUMNS,
    SWEEP_FIELDS,
    CellRun,
    aggregate,
    run_cell,
)
from truckgym.eval.slope_report import (  # the rule is the slope table's: re-exported
    COMFORTABLE,
    derive_max_slopes,
    heatmap,
    paper_max_slopes,
    plot_max_slope,
    write_report,
)
from truckgym.eval.sweep import DEFAULT_SLOPES, DEFAULT_SPEEDS, GEARS, SweepConfig

log = logging.getLogger(__name__)

QUICK_SLOPES = (2.0, 4.0, 6.0, 8.0, 10.0)  # [%]
QUICK_SPEEDS = (40.0, 60.0, 80.0, 100.0)  # [km/h]
#: the quick run's companion table: a long downgrade at a fixed drop (slopes at equal energy)
QUICK_HEIGHT_DIFFERENCE = 300.0  # [m]
QUICK_LONG_SLOPES = (4.0, 6.0, 8.0, 10.0)  # [%] (2 % at 300 m would be a 15 km descent)
QUICK_LONG_SPEEDS = (40.0, 60.0, 80.0)  # [km/h] JTG's design speeds of mountain highways
DEFAULT_COMFORT_LIMIT = "extremely uncomfortable"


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
    add_slopes_argument(parser)
    add_speeds_argument(parser)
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
    add_paper_vehicle_arguments(parser)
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
        "--gear",
        default="auto",
        choices=GEARS,
        help="the cruise's gear: auto (the shift schedule; default) or low (the lowest gear the "
        "2500 rpm overspeed limit admits, the descent action's 'down' request held: the most "
        "engine braking)",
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
    gear: str = "auto",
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
        "gear": gear,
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
    common = {name: getattr(cfg, name) for name in SWEEP_FIELDS}
    tasks = [
        CellRun(
            slope_pct=s,
            speed_kmh=v,
            seed=k,
            descent_length=cfg.descent_length_for(s),
            comfort_limit=rule.comfort_limit,
            **common,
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
    "CRITERIA_COLUMNS",
    "DEFAULT_SLOPES",
    "DEFAULT_SPEEDS",
    "RUN_COLUMNS",
    "STOP_COLUMNS",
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
