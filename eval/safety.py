"""Safety indexes vs speed and vs slope (seed paper section 6, Figs. 25-36).

Two sweeps of constant-speed runs of the env on the paper road (:mod:`truckgym.eval.runs`),
class B, dry asphalt, with a record of every physics step:

* vs speed (section 6.1): level profile, S-curve window (front axle 160-1260 m);
* vs slope (section 6.2): 40 km/h, the descent of each slope (the window where the slope acts;
  our S-curve is level, the paper's road puts the descent after it too), and the S-curve.

Per wheel (L1, R1 front; L2, R2 middle; L3, R3 rear, the paper's names) the r.m.s. over the
window of the longitudinal force F_x, lateral force F_y, vertical force F_z, aligning torque
M_z, slip ("sideslip") angle and roll angle (the inclination of the wheel's spin axis to the
horizontal: its axle's roll; the four tandem wheels share one bogie), with the body's roll and
sideslip. The paper prints no numbers for these figures, so the report compares trends with
its statements. The truck is ``--vehicle`` (default the seed paper's kind,
``rigid_6x4_exhaust``) at ``--payload``.

Writes ``safety.csv``, ``report.md``, ``safety_vs_speed.png`` and ``safety_vs_slope.png``.
"""

from __future__ import annotations

import argparse
import logging
import math
import time

import numpy as np

from truckgym.envs.vehicle.config import PAPER_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval import sweep as sw
from truckgym.eval.backend import check_backend, run_tasks
from truckgym.eval.runs import (
    PAPER_WHEELS,
    DriveCase,
    RoadCase,
    add_run_arguments,
    paper_sections,
    record_run,
    vehicle_config,
    vehicle_text,
)

log = logging.getLogger(__name__)

DEFAULT_SPEEDS = sw.DEFAULT_SPEEDS  # [km/h]
DEFAULT_SLOPES = sw.DEFAULT_SLOPES  # [%]
SLOPE_SPEED = 40.0  # [km/h] section 6.2's speed
#: (key, label, unit, scale from SI to the unit)
INDEXES = (
    ("fx", "longitudinal force F_x", "kN", 1e-3),
    ("fy", "lateral force F_y", "kN", 1e-3),
    ("fz", "vertical force F_z", "kN", 1e-3),
    ("mz", "aligning torque M_z", "N m", 1.0),
    ("slip_angle", "sideslip (slip) angle", "deg", math.degrees(1.0)),
    ("wheel_roll", "roll angle", "deg", math.degrees(1.0)),
)
COLUMNS = (
    "sweep",
    "speed_kmh",
    "slope_pct",
    "section",
    "wheel",
    "seed",
    "outcome",
    "reason",
    *(f"{k}_rms" for k, *_ in INDEXES),
    "body_roll_rms_deg",
    "body_sideslip_rms_deg",
    "vehicle",
    "payload",
)
#: what the paper says about each sweep (section 6)
PAPER_STATEMENTS = {
    "speed": "seed paper section 6.1: speed influences the lateral force of each tire most; "
    "with speed the sudden changes of tire force, aligning torque, sideslip angle and "
    "roll angle in the S-curve grow",
    "slope": "seed paper section 6.2: the slope influences the horizontal (longitudinal) force "
    "and the roll angle most; lateral force, aligning torque and sideslip angle still "
    "change suddenly in the S-curve",
}


def run_case(case: DriveCase) -> list[dict]:
    """One run: a row per window and wheel, the r.m.s. values of the metrics library's
    :class:`~truckgym.envs.metrics.safety.SafetySummary` over the window."""
    rec = record_run(case)
    sections = paper_sections()
    names = ("s_curve",) if case.tag["sweep"] == "speed" else ("s_curve", "descent")
    rows = []
    for name in names:
        m = rec.window(*sections[name])
        if not m.any():
            continue
        s = rec.safety(m)
        rms = {
            "fx": s.tires.rms_fx,
            "fy": s.tires.rms_fy,
            "fz": s.tires.rms_fz,
            "mz": s.tires.rms_mz,
            "slip_angle": s.rms_slip_angle,
            "wheel_roll": s.rms_wheel_roll,
        }
        for w, wheel in enumerate(PAPER_WHEELS):
            row = {
                **case.tag,
                "speed_kmh": case.speed_kmh,
                "slope_pct": case.road.slope_pct,
                "section": name,
                "wheel": wheel,
                "seed": case.road_seed,
                "outcome": "completed" if rec.completed else "failed",
                "reason": rec.reason,
                "body_roll_rms_deg": math.degrees(s.rms_roll),
                "body_sideslip_rms_deg": math.degrees(s.rms_sideslip),
                "vehicle": rec.vehicle["name"],
                "payload": rec.vehicle["payload"],
            }
            for k, _, _, scale in INDEXES:
                row[f"{k}_rms"] = float(rms[k][w]) * scale
            rows.append(row)
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/paper/safety", help="output directory")
    parser.add_argument(
        "--speeds",
        type=float,
        nargs="+",
        default=None,
        help="speeds of the speed sweep [km/h] (default 20 ... 100)",
    )
    parser.add_argument(
        "--slopes",
        type=float,
        nargs="+",
        default=None,
        help="slopes of the slope sweep [%%] (default 2 3 ... 10)",
    )
    parser.add_argument(
        "--slope-speed",
        type=float,
        default=SLOPE_SPEED,
        help="speed of the slope sweep [km/h] (default 40)",
    )
    parser.add_argument("--roughness-class", default="B", help="ISO 8608 class (default B)")
    parser.add_argument("--seed", type=int, default=0, help="road seed")
    add_run_arguments(parser)


def run(
    out: str = "out/paper/safety",
    speeds=None,
    slopes=None,
    slope_speed: float = SLOPE_SPEED,
    roughness_class: str | None = "B",
    seed: int = 0,
    tire_model: str = "lugre",
    vehicle: str = PAPER_VEHICLE,
    payload: float = 1.0,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    speeds = sw.values(
        "speeds", DEFAULT_SPEEDS if speeds is None else speeds, *sw.SPEED_RANGE, unit="km/h"
    )
    slopes = sw.slope_values("slopes", DEFAULT_SLOPES if slopes is None else slopes)
    slope_speed = sw.values("slope_speed", [slope_speed], *sw.SPEED_RANGE, unit="km/h")[0]
    rc = sw.roughness("roughness_class", roughness_class)
    seed = sw.positive_int("seed", seed, 0)
    tm = sw.tire_model("tire_model", tire_model)
    veh = vehicle_config(vehicle, payload)
    backend, jobs = check_backend(backend, jobs, address)
    out_path = rp.out_dir(out)
    s_end = paper_sections()["s_curve"][1]
    truck = {"vehicle": vehicle, "payload": veh.payload}
    cases = [
        DriveCase(
            RoadCase("paper", 0.0, rc, downhill_length=100.0),
            v,
            road_seed=seed,
            stop_station=s_end,
            tire_model=tm,
            hubs=True,
            tag={"sweep": "speed"},
            **truck,
        )
        for v in speeds
    ]
    cases += [
        DriveCase(
            RoadCase("paper", s, rc),
            slope_speed,
            road_seed=seed,
            tire_model=tm,
            hubs=True,
            tag={"sweep": "slope"},
            **truck,
        )
        for s in slopes
    ]
    t0 = time.perf_counter()
    nested = run_tasks(
        run_case,
        cases,
        backend=backend,
        jobs=jobs,
        address=address,
        desc="safety runs",
        fresh_process=tm == "bullet",
    )
    wall = time.perf_counter() - t0
    rows = [r for rs in nested for r in rs]
    csv_path = rp.write_csv(out_path / "safety.csv", rows, COLUMNS)
    figs = {
        "speed": _figure(
            out_path / "safety_vs_speed.png",
            rows,
            "speed",
            "s_curve",
            speeds,
            "speed [km/h]",
            f"vs speed: S-curve, level, class {rc}",
        ),
        "slope": _figure(
            out_path / "safety_vs_slope.png",
            rows,
            "slope",
            "descent",
            slopes,
            "slope [%]",
            f"vs slope: descent at {slope_speed:g} km/h, class {rc}",
        ),
    }
    report = _report(
        out_path / "report.md", rows, speeds, slopes, slope_speed, rc, tm, veh, wall, figs
    )
    log.info("safety indexes: %d runs in %.0f s wall; report %s", len(cases), wall, report)
    return {"rows": rows, "csv": csv_path, "report": report, "figures": figs, "wall_time_s": wall}


def _select(rows, sweep, section, x):
    key = "speed_kmh" if sweep == "speed" else "slope_pct"
    return {
        r["wheel"]: r
        for r in rows
        if r["sweep"] == sweep and r["section"] == section and r[key] == x
    }


def _figure(path, rows, sweep, section, xs, xlabel, title):
    plt = rp.pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(12.0, 6.4))
    styles = {"L": "-", "R": "--"}
    colors = {"1": "tab:blue", "2": "tab:orange", "3": "tab:green"}
    for ax, (k, label, unit, _) in zip(axes.flat, INDEXES, strict=True):
        for wheel in PAPER_WHEELS:
            ys = [
                _select(rows, sweep, section, x).get(wheel, {}).get(f"{k}_rms", math.nan)
                for x in xs
            ]
            ax.plot(xs, ys, styles[wheel[0]], marker="o", ms=3, color=colors[wheel[1]], label=wheel)
        ax.set_title(f"r.m.s. {label} [{unit}]", fontsize=9)
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"Safety indexes per wheel {title}", fontsize=10)
    fig.tight_layout()
    return rp.save(fig, path)


def _trend(rows, sweep, section, xs, k) -> float:
    """Relative change [%] of the wheel-mean r.m.s. from the first to the last sweep value."""

    def mean(x):
        sel = _select(rows, sweep, section, x)
        return float(np.mean([r[f"{k}_rms"] for r in sel.values()])) if sel else math.nan

    a, b = mean(xs[0]), mean(xs[-1])
    return 100.0 * (b - a) / a if a else math.nan


def _report(path, rows, speeds, slopes, slope_speed, rc, tm, veh, wall, figs):
    L = ["# Safety indexes vs speed and slope (seed paper section 6)", ""]
    L += [
        f"Paper road, class {rc}, dry asphalt, truck {vehicle_text(veh)}, `{tm}` tires, "
        f"constant speed (envs' path "
        f"follower and cruise controller); r.m.s. over the window of every physics step; "
        f"wall time {wall:.0f} s. Wheels: L/R = left/right, 1 front, 2 middle, 3 rear. Roll "
        "angle per wheel: inclination of its spin axis to the horizontal (its axle's roll; "
        "the tandem's four wheels share the bogie).",
        "",
    ]
    for sweep, section, xs, xname, title in (
        ("speed", "s_curve", speeds, "speed [km/h]", "vs speed (S-curve, level road)"),
        ("slope", "descent", slopes, "slope [%]", f"vs slope (descent, {slope_speed:g} km/h)"),
    ):
        L += [f"## {title}", "", f"The paper: {PAPER_STATEMENTS[sweep]}.", ""]
        L += [
            rp.md_table(
                ["index", f"change of the wheel mean, {xs[0]:g} → {xs[-1]:g}"],
                [
                    [f"{label} [{unit}]", f"{_trend(rows, sweep, section, xs, k):+.1f} %"]
                    for k, label, unit, _ in INDEXES
                ],
            ),
            "",
        ]
        fails = sorted(
            {
                (r["speed_kmh"] if sweep == "speed" else r["slope_pct"], r["reason"])
                for r in rows
                if r["sweep"] == sweep and r["outcome"] != "completed"
            }
        )
        if fails:
            L += [
                "Failed runs (values up to the failure): "
                + ", ".join(f"{x:g} ({why})" for x, why in fails)
                + ".",
                "",
            ]
        for k, label, unit, _ in INDEXES:
            body = []
            for x in xs:
                sel = _select(rows, sweep, section, x)
                body.append(
                    [
                        f"{x:g}",
                        *(rp.fmt(sel[w][f"{k}_rms"], 2) if w in sel else "-" for w in PAPER_WHEELS),
                    ]
                )
            L += [f"r.m.s. {label} [{unit}]:", "", rp.md_table([xname, *PAPER_WHEELS], body), ""]
        body = []
        for x in xs:
            sel = _select(rows, sweep, section, x)
            r = next(iter(sel.values()), None)
            body.append(
                [
                    f"{x:g}",
                    rp.fmt(r and r["body_roll_rms_deg"], 3),
                    rp.fmt(r and r["body_sideslip_rms_deg"], 3),
                ]
            )
        L += [
            "Body (chassis) values:",
            "",
            rp.md_table([xname, "r.m.s. roll [deg]", "r.m.s. sideslip [deg]"], body),
            "",
        ]
    return rp.write_markdown(path, L, figs)


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
