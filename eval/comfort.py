"""Ride comfort vs speed without slope (seed paper section 5.1, Figs. 20-23).

The truck drives the paper road with a level profile (``paper_road(slope=0)``) at constant
speed (:mod:`truckgym.eval.runs`: the env with its path follower and cruise controller), from the
lead-in through the S-curve; the ISO 2631-1 seat values (a_w per axis, total value a_v, L_aw)
are taken over the S-curve (front axle from 160 m to 1260 m), for each speed and road class,
beside the values the paper quotes (``assets/eval/paper_tables.toml`` [section5_1]). The truck
is ``--vehicle`` (default the seed paper's kind, ``rigid_6x4_exhaust``) at ``--payload``.

Writes ``comfort.csv``, ``report.md``, ``comfort_a_v.png``, ``comfort_l_aw.png`` and
``comfort_axes.png`` to ``--out``.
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
from truckgym.eval import tables
from truckgym.eval.arguments import add_speeds_argument
from truckgym.eval.backend import check_backend, run_tasks
from truckgym.eval.runs import (
    SEAT_COLUMNS,
    DriveCase,
    RoadCase,
    add_run_arguments,
    paper_sections,
    record_run,
    seat_values,
    vehicle_config,
    vehicle_text,
)

log = logging.getLogger(__name__)

DEFAULT_SPEEDS = sw.DEFAULT_SPEEDS  # [km/h]
DEFAULT_CLASSES = ("B", "C")
COLUMNS = (
    "road_class",
    "speed_kmh",
    "seed",
    "outcome",
    "reason",
    *SEAT_COLUMNS,
    "mean_speed_kmh",
    "paper_a_w",
    "paper_l_aw_db",
    "vehicle",
    "payload",
)


def run_case(case: DriveCase) -> dict:
    """One run: seat values over the S-curve."""
    rec = record_run(case)
    s0, s1 = paper_sections()["s_curve"]
    m = rec.window(s0, s1)
    out = {
        **case.tag,
        "seed": case.road_seed,
        "speed_kmh": case.speed_kmh,
        "outcome": "completed" if rec.completed else "failed",
        "reason": rec.reason,
        "mean_speed_kmh": 3.6 * float(rec.speed[m].mean()) if m.any() else math.nan,
        "vehicle": rec.vehicle["name"],
        "payload": rec.vehicle["payload"],
    }
    out.update(seat_values(rec, m))
    return out


def paper_value(road_class: str, speed: float) -> tuple[object, object]:
    """The paper's (a_w, L_aw) for a class and speed: numbers, 'below x' strings, or None."""
    t = tables.paper_tables()["section5_1"]
    for c, v, a, level in zip(t["road_class"], t["speed_kmh"], t["a_w"], t["l_aw_db"], strict=True):
        if c == road_class and float(v) == float(speed):
            return a, level
    return None, None


def _bound(x) -> float | None:
    """A paper value as a number (the bound of 'below x')."""
    if x is None:
        return None
    if isinstance(x, str):
        return float(x.split()[-1])
    return float(x)


def _agrees(ours: float, paper) -> str:
    if paper is None:
        return "-"
    if isinstance(paper, str):
        return "yes" if ours < _bound(paper) else "no"
    return f"{100.0 * (ours - float(paper)) / float(paper):+.0f} %"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/paper/comfort", help="output directory")
    add_speeds_argument(parser)
    parser.add_argument(
        "--classes",
        nargs="+",
        default=list(DEFAULT_CLASSES),
        help="ISO 8608 road classes (default B C)",
    )
    parser.add_argument("--seeds", type=int, default=1, help="road seeds per case")
    parser.add_argument("--seed", type=int, default=0, help="first road seed")
    add_run_arguments(parser)


def run(
    out: str = "out/paper/comfort",
    speeds=None,
    classes=DEFAULT_CLASSES,
    seeds: int = 1,
    seed: int = 0,
    tire_model: str = "lugre",
    vehicle: str = PAPER_VEHICLE,
    payload: float = 1.0,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    """Run the speed sweep per class; write the CSV, report and figures. Returns the rows,
    the per-(class, speed) means and the paths."""
    speeds = sw.values(
        "speeds", DEFAULT_SPEEDS if speeds is None else speeds, *sw.SPEED_RANGE, unit="km/h"
    )
    if isinstance(classes, str) or not classes:
        raise ValueError(f"classes must be a non-empty list of ISO 8608 classes, got {classes!r}")
    classes = tuple(sw.roughness("classes", c) or "smooth" for c in classes)
    seeds = sw.positive_int("seeds", seeds)
    seed = sw.positive_int("seed", seed, 0)
    tm = sw.tire_model("tire_model", tire_model)
    veh = vehicle_config(vehicle, payload)
    backend, jobs = check_backend(backend, jobs, address)
    out_path = rp.out_dir(out)
    s1 = paper_sections()["s_curve"][1]
    cases = [
        DriveCase(
            RoadCase("paper", 0.0, None if c == "smooth" else c, downhill_length=100.0),
            v,
            road_seed=k,
            stop_station=s1,
            tire_model=tm,
            tag={"road_class": c},
            vehicle=vehicle,
            payload=veh.payload,
        )
        for v in speeds
        for c in classes
        for k in range(seed, seed + seeds)
    ]
    t0 = time.perf_counter()
    rows = run_tasks(
        run_case,
        cases,
        backend=backend,
        jobs=jobs,
        address=address,
        desc="comfort runs",
        fresh_process=tm == "bullet",
    )
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: (r["road_class"], r["speed_kmh"], r["seed"]))
    for r in rows:
        a, level = paper_value(r["road_class"], r["speed_kmh"])
        r["paper_a_w"], r["paper_l_aw_db"] = a, level
    mean = {}
    for c in classes:
        for v in speeds:
            rs = [r for r in rows if r["road_class"] == c and r["speed_kmh"] == v]
            keys = ("a_w_x", "a_w_y", "a_w_z", "a_v", "mean_speed_kmh")
            mean[(c, v)] = {k: float(np.mean([r[k] for r in rs])) for k in keys}
            mean[(c, v)]["l_aw_db"] = 20.0 * math.log10(mean[(c, v)]["a_v"] / 1e-6)
            mean[(c, v)]["failed"] = sum(r["outcome"] != "completed" for r in rs)
    csv_path = rp.write_csv(out_path / "comfort.csv", rows, COLUMNS)
    figs = _figures(out_path, mean, classes, speeds)
    report = _report(out_path / "report.md", mean, classes, speeds, seeds, tm, veh, wall, figs)
    log.info("comfort vs speed: %d runs in %.0f s wall; report %s", len(rows), wall, report)
    return {
        "rows": rows,
        "mean": mean,
        "csv": csv_path,
        "report": report,
        "figures": figs,
        "wall_time_s": wall,
    }


def _figures(out, mean, classes, speeds) -> dict:
    plt = rp.pyplot()
    figs = {}
    colors = {"A": "tab:green", "B": "tab:blue", "C": "tab:orange", "D": "tab:red"}
    for key, name, ylabel in (
        ("a_v", "comfort_a_v.png", "seat a_v [m/s^2]"),
        ("l_aw_db", "comfort_l_aw.png", "L_aw [dB re 1e-6 m/s^2]"),
    ):
        fig, ax = plt.subplots(figsize=(6.0, 4.0))
        for c in classes:
            col = colors.get(c, "k")
            ax.plot(
                speeds,
                [mean[(c, v)][key] for v in speeds],
                "o-",
                color=col,
                label=f"ours, class {c}",
            )
            pk = "a_w" if key == "a_v" else "l_aw_db"
            t = tables.paper_tables()["section5_1"]
            for cc, v, x in zip(t["road_class"], t["speed_kmh"], t[pk], strict=True):
                if cc != c:
                    continue
                if isinstance(x, str):
                    ax.plot(v, _bound(x), "v", color=col, mfc="none", ms=9)
                else:
                    ax.plot(v, x, "s", color=col, mfc="none", ms=9)
        if key == "a_v":
            for label, x in tables.comfort_scale()[1:]:
                ax.axhline(x, color="0.7", lw=0.8, ls=":")
                ax.text(speeds[0], x, f" {label}", fontsize=6, va="bottom", color="0.4")
        ax.plot([], [], "s", color="k", mfc="none", label="paper (section 5.1)")
        ax.plot([], [], "v", color="k", mfc="none", label="paper: 'below' bound")
        ax.set_xlabel("speed [km/h]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_title("Seat comfort through the S-curve, no slope", fontsize=9)
        figs[key] = rp.save(fig, out / name)
    fig, axes = plt.subplots(1, len(classes), figsize=(4.2 * len(classes), 3.6), squeeze=False)
    for ax, c in zip(axes[0], classes, strict=True):
        for k, lab in (("a_w_x", "x (Wd)"), ("a_w_y", "y (Wd)"), ("a_w_z", "z (Wk)")):
            ax.plot(speeds, [mean[(c, v)][k] for v in speeds], "o-", label=lab)
        ax.set_title(f"class {c}: weighted seat a_w per axis", fontsize=9)
        ax.set_xlabel("speed [km/h]")
        ax.set_ylabel("a_w [m/s^2]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    figs["axes"] = rp.save(fig, out / "comfort_axes.png")
    return figs


def _report(path, mean, classes, speeds, seeds, tm, veh, wall, figs):
    L = ["# Ride comfort vs speed, no slope (seed paper section 5.1)", ""]
    L += [
        f"Paper road with a level profile, S-curve window (front axle 160-1260 m), constant "
        f"speed (envs' path follower and cruise controller), truck {vehicle_text(veh)}, "
        f"`{tm}` tires, {seeds} road "
        f"seed(s) per case, wall time {wall:.0f} s. Seat ISO 2631-1 values over the window "
        "(the whole record is weighted so the filters have settled); a_v = total value "
        "(k = 1, 1, 1), compared with the paper's 'a_w'; L_aw = 20 log10(a_v / 1e-6).",
        "",
        f"Paper values: {tables.source_note('section5_1')}.",
        "",
    ]
    for c in classes:
        body = []
        for v in speeds:
            m = mean[(c, v)]
            pa, pl = paper_value(c, v)
            body.append(
                [
                    f"{v:g}",
                    rp.fmt(m["mean_speed_kmh"], 1),
                    rp.fmt(m["a_w_x"]),
                    rp.fmt(m["a_w_y"]),
                    rp.fmt(m["a_w_z"]),
                    rp.fmt(m["a_v"]),
                    rp.fmt(m["l_aw_db"], 1),
                    rp.fmt(pa) if pa is not None else "-",
                    rp.fmt(pl, 1) if pl is not None else "-",
                    _agrees(m["a_v"], pa),
                    str(m["failed"]) if m["failed"] else "",
                ]
            )
        L += [
            f"## Class {c}",
            "",
            rp.md_table(
                [
                    "speed [km/h]",
                    "achieved [km/h]",
                    "a_w x",
                    "a_w y",
                    "a_w z",
                    "a_v [m/s^2]",
                    "L_aw [dB]",
                    "paper a_w",
                    "paper L_aw",
                    "ours vs paper",
                    "failed runs",
                ],
                body,
            ),
            "",
        ]
    L += [
        "'ours vs paper': relative difference of a_v, or whether ours meets the paper's "
        "'below' bound.",
        "",
    ]
    return rp.write_markdown(path, L, figs)


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
