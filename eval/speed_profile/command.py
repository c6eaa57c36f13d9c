"""The ``truckgym speed-profile`` command: its options and :func:`run`, which reads the road,
drives it, derives the limits and signs, verifies them and writes the outputs."""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval.speed_profile.drives import (
    DriveTask,
    choose_drive,
    drive,
    make_drive_controller,
    on_grid,
)
from truckgym.eval.speed_profile.geo import write_geojson
from truckgym.eval.speed_profile.limits import settle_signs, station_limits
from truckgym.eval.speed_profile.model import Model, ltr_gain
from truckgym.eval.speed_profile.params import SEGMENT_COLUMNS, STATION_COLUMNS, SignParams
from truckgym.eval.speed_profile.report import plot, segment_rows, station_table, write_report
from truckgym.eval.speed_profile.road import load_road, road_profile
from truckgym.eval.speed_profile.signs import advise, sign_floor
from truckgym.eval.speed_profile.verify import verify_signs

log = logging.getLogger(__package__)  # the package's logger: truckgym.eval.speed_profile

#: the command's options, in ``--help`` order: (flag, ``add_argument`` keywords)
OPTIONS = (
    ("--road", {"required": True, "help": "the road: an OpenDRIVE .xodr or a design-profile .csv"}),
    ("--route", {"default": None, "help": "OpenDRIVE road ids driven in order, comma-separated"}),
    ("--road-id", {"default": None, "help": "OpenDRIVE road id (default: the only)"}),
    (
        "--lane",
        {
            "type": int,
            "default": None,
            "help": "OpenDRIVE lane id (default: the outermost driving lane)",
        },
    ),
    (
        "--vehicle",
        {"default": DEFAULT_VEHICLE, "help": "vehicle preset or TOML (default %(default)s)"},
    ),
    (
        "--payload",
        {"type": float, "default": 1.0, "help": "fraction of the rated payload, 0-1.5 (default 1)"},
    ),
    (
        "--controller",
        {
            "default": "ppo",
            "help": "the drive: ppo (reference policy, default), model (the planner), "
            "gsrs (GSRS's weight-specific speed), cruise:<km/h>, jtg, module:Class",
        },
    ),
    (
        "--cross-check",
        {
            "default": "model",
            "help": "a second drive for comparison (default model, the model-based "
            "planner; 'none' for none)",
        },
    ),
    ("--roughness-class", {"default": "B", "help": "ISO 8608 class A-H or 'smooth' (default B)"}),
    (
        "--adhesion",
        {"default": "dry_asphalt", "help": "surface condition name or theta in (0, 1.2]"},
    ),
    (
        "--design-speed",
        {
            "type": float,
            "default": None,
            "help": "road design speed [km/h] (default: the road file's or derived)",
        },
    ),
    ("--tire-model", {"default": "lugre", "help": "lugre (default) or another"}),
    ("--seed", {"type": int, "default": 0, "help": "env seed (roughness, start)"}),
    (
        "--no-abs",
        {
            "dest": "anti_lock",
            "action": "store_false",
            "help": "service brakes without ABS (default with)",
        },
    ),
    (
        "--max-iterations",
        {
            "type": int,
            "default": None,
            "help": "verification drives at most (default the asset's)",
        },
    ),
    (
        "--stop-checks",
        {
            "type": int,
            "default": None,
            "help": "simulated emergency stops per verification (default the asset's)",
        },
    ),
    (
        "--no-verify",
        {"dest": "verify", "action": "store_false", "help": "skip the drive at the signed limits"},
    ),
    (
        "--jobs",
        {
            "type": int,
            "default": None,
            "help": "local worker processes (default: the CPUs available)",
        },
    ),
    ("--out", {"default": "out/speed-profile", "help": "output directory"}),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    for flag, kwargs in OPTIONS:
        parser.add_argument(flag, **kwargs)


def _check_args(vehicle, payload, controller, cross_check, seed, jobs):
    from truckgym.envs.vehicle.config import VehicleConfig

    scalar_in_range("payload", payload, 0.0, 1.5)
    try:
        cfg = VehicleConfig.coerce(vehicle, payload)
    except (TypeError, ValueError, FileNotFoundError) as exc:
        raise ValueError(f"vehicle {vehicle!r}: {exc}") from exc
    for name, spec in (("controller", controller), ("cross_check", cross_check)):
        if spec in (None, "none") and name == "cross_check":
            continue
        if not isinstance(spec, str) or not spec.strip() or spec == "signs":
            raise ValueError(
                f"{name} must be a controller spec (ppo, gsrs, model, "
                f"cruise:<km/h>, module:Class), got {spec!r}"
            )
        try:
            make_drive_controller(spec)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from exc
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    return cfg


def _sign_params(params, *, max_iterations, stop_checks) -> SignParams:
    """``params`` (default the asset's) with the command's ``max_iterations`` and
    ``stop_checks`` where given."""
    p = params or SignParams.from_asset()
    overrides = {}
    if max_iterations is not None:
        overrides["max_iterations"] = max_iterations
    if stop_checks is not None:
        overrides["stop_checks"] = stop_checks
    if overrides:
        for k, v in overrides.items():
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{k} must be an integer >= 0, got {v!r}")
        p = replace(p, **overrides)
    return p


def run(
    road,
    *,
    route=None,
    road_id=None,
    lane=None,
    vehicle: str = DEFAULT_VEHICLE,
    payload: float = 1.0,
    controller: str = "ppo",
    cross_check: str | None = "model",
    roughness_class: str | None = "B",
    adhesion="dry_asphalt",
    design_speed: float | None = None,
    tire_model: str = "lugre",
    seed: int = 0,
    anti_lock: bool = True,
    max_iterations: int | None = None,
    stop_checks: int | None = None,
    verify: bool = True,
    jobs: int | None = None,
    out: str = "out/speed-profile",
    params: SignParams | None = None,
) -> dict:
    """The speed-limit profile of ``road`` (the package notes); writes the CSVs, the figure, the
    GeoJSON (or says why not) and ``report.md`` to ``out``. Returns the segments, the station
    columns, the verification outcome, the paths and the wall and CPU times [s]."""
    from truckgym.envs.roads.surface import theta_of
    from truckgym.eval.backend import run_tasks
    from truckgym.eval.tables import SlopeRule

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    if roughness_class == "smooth":
        roughness_class = None
    cross_check = None if cross_check in (None, "none", "") else cross_check
    cfg = _check_args(vehicle, payload, controller, cross_check, seed, jobs)
    p = _sign_params(params, max_iterations=max_iterations, stop_checks=stop_checks)
    spec = load_road(
        road,
        route=route,
        road_id=road_id,
        lane=lane,
        roughness_class=roughness_class,
        adhesion=adhesion,
        design_speed=design_speed,
    )
    cap = p.max_sign_speed
    if p.cap_at_design_speed:
        cap = min(cap, float(spec.design_speed))
    cap = float(sign_floor(cap, p.sign_step, p.min_sign_speed, p.max_sign_speed))
    model = Model(
        cfg,
        p,
        cap,
        SlopeRule.named("extremely uncomfortable").comfort_limit,
        float(theta_of(spec.surface)),
    )
    prof = road_profile(spec, p.station_step)
    out_path = rp.out_dir(out)
    s = prof["station"]
    log.info(
        "road %s: %.0f m, drop %.0f m, design speed %g km/h; vehicle %s at payload %g",
        Path(road).name,
        spec.length,
        float(prof["z"][0] - prof["z"].min()),
        spec.design_speed,
        cfg.name,
        payload,
    )

    # --- the drives: the controller and the cross-check, in parallel
    max_time = 2.0 * spec.length / (p.min_sign_speed / 3.6) + 60.0  # [s]
    base = DriveTask(
        spec=spec,
        controller=controller,
        vehicle=vehicle,
        payload=float(payload),
        seed=seed,
        anti_lock=anti_lock,
        initial_speed=min(p.initial_speed, cap),
        tire_model=tire_model,
        max_time=max_time,
    )
    tasks = [replace(base, label="controller")]
    if cross_check is not None:
        tasks.append(replace(base, controller=cross_check, label="cross-check"))
    results = run_tasks(drive, tasks, jobs=jobs, desc="drives (controller, cross-check)")
    cpu_tasks = sum(r["cpu_time"] for r in results)
    primary, check = results[0], (results[1] if len(results) > 1 else None)
    primary, check, choice = choose_drive(model, primary, check, controller, cross_check)
    log.info("drive: %s", choice)

    # --- limits from the drive; then the drum state at the signs, until the signs settle
    gain, gain_text = ltr_gain(model, [r for r in results if r["station"].size])
    settled = settle_signs(model, prof, primary, gain)
    adv = settled.advice
    check_segs = None
    if check is not None:
        t_check = np.maximum(on_grid(check, "brake_temperature", s), settled.sign_temperature)
        check_segs = advise(model, prof, station_limits(model, prof, check, t_check, gain))[
            "segments"
        ]

    # --- verification: the signs obeyed, emergency stops where most critical; lower, repeat
    ver = verify_signs(
        model,
        prof,
        settled.segments,
        settled.temperature,
        base,
        iterations=p.max_iterations if verify else 0,
        jobs=jobs,
    )
    cpu_tasks += ver.cpu_time
    segments, vres, stops, history = ver.segments, ver.drive, ver.stops, ver.history
    verified = ver.verified

    # --- outputs
    cols, rows = station_table(
        prof, settled, segments, drive=primary, cross_check=check, verification=vres, cap=cap
    )
    csv_path = rp.write_csv(out_path / "speed_profile.csv", rows, STATION_COLUMNS)
    seg_rows = segment_rows(
        model, prof, segments, adv, check_segs, vres, stops, ver.lowered, history
    )
    seg_path = rp.write_csv(out_path / "speed_signs.csv", seg_rows, SEGMENT_COLUMNS)
    title = (
        f"{Path(road).name}: {cfg.name}, payload {payload:g}; drive {primary['controller']}"
        f"; signs every >= {p.min_segment_length:g} m in {p.sign_step:g} km/h steps"
    )
    fig_cols = {
        **cols,
        "drive_name": primary["controller"],
        "brake_limit": model.brake_limit,
        "verify_speed_kmh": cols["verify_speed_kmh"] if vres else None,
        "verify_brake_temperature_c": (cols["verify_brake_temperature_c"] if vres else None),
    }
    fig_path = plot(out_path / "speed_profile.png", prof, segments, fig_cols, title)
    geo_path, geo_why = write_geojson(
        out_path / "speed_profile.geojson", prof, segments, spec.placement
    )
    if geo_path is None:
        log.warning("no GeoJSON: %s", geo_why)
    wall = time.perf_counter() - t_wall
    cpu = time.process_time() - t_cpu + cpu_tasks
    result = {
        "spec": spec,
        "segments": segments,
        "rows": rows,
        "segment_rows": seg_rows,
        "choice": choice,
        "ltr_gain": gain,
        "ltr_gain_text": gain_text,
        "drives": results,
        "verification": vres,
        "stops": stops,
        "history": history,
        "verified": verified,
        "csv": csv_path,
        "signs_csv": seg_path,
        "figure": fig_path,
        "geojson": geo_path,
        "geojson_reason": geo_why,
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "cross_check_segments": check_segs,
        "params": p,
        "cap": cap,
    }
    result["report"] = write_report(out_path / "report.md", road, cfg, payload, result)
    log.info(
        "speed profile: %d signed segments, verification %s; %.0f s wall, %.0f s CPU; %s",
        len(segments),
        {True: "passed", False: "FAILED", None: "not run"}[verified],
        wall,
        cpu,
        out_path,
    )
    return result
