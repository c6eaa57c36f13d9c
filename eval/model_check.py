"""Model check in the manner of the seed paper's Table 1 (section 2.2).

The paper checked its ADAMS truck against road measurements: full load, class-B road, 40 km/h,
velocity sensors (TSC-D3, 1-500 Hz) on the left axle heads of the front, middle and rear axle;
it compares the maximum lateral and vertical velocity and the dominant frequency. We drive our
truck the same way on a straight level class-B road (:mod:`truckgym.eval.runs`), record the
velocity of the left wheel hubs (the axle heads) at every physics step - lateral: horizontal,
perpendicular to the heading; vertical: world z - and process each signal alike:

* a zero-phase 2nd-order Butterworth high-pass at 0.5 Hz (half the sensor's 1 Hz lower limit:
  the steady drift of the lateral velocity goes, the paper's 0.98 Hz lateral peak would stay),
  applied to the whole record, then the window from 5 s after the start (60 s; the run goes
  on 2 s past it, so the filter's end transient is not in the window);
* maximum velocity: max |v| over the window [mm/s];
* dominant frequency: the peak of the Welch power spectral density (10 s Hann segments, 50 %
  overlap, 0.1 Hz resolution) between 0.5 and 50 Hz.

Our truck (``--vehicle``, default the seed paper's kind ``rigid_6x4_exhaust``, at ``--payload``,
default 1: the paper's full load) is not the paper's (a Kraz-based 6x4 with leaf-spring tandem
against the paper's unnamed heavy truck): the differences are reported, nothing is tuned to them.

Writes ``model_check.csv``, ``report.md`` and ``model_check_psd.png`` to ``--out``.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np

from truckgym.envs.episode import episode_params
from truckgym.envs.vehicle.config import PAPER_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval import sweep as sw
from truckgym.eval import tables
from truckgym.eval.backend import check_backend, run_tasks
from truckgym.eval.runs import (
    DriveCase,
    RoadCase,
    add_run_arguments,
    record_run,
    vehicle_config,
    vehicle_text,
)

log = logging.getLogger(__name__)

SPEED = 40.0  # [km/h] Table 1's test speed
SETTLE = 5.0  # [s] skipped at the start
TAIL = 2.0  # [s] driven past the window and skipped: the zero-phase filter's end transient
DURATION = 60.0  # [s] analysed
HIGH_PASS = 0.5  # [Hz]
BAND = (0.5, 50.0)  # [Hz] where the dominant frequency is searched
SEGMENT = 10.0  # [s] Welch segment
#: Table 1 rows: (position as in paper_tables.toml, wheel index in urdf.WHEELS, direction)
POSITIONS = (
    ("front lateral", 0, "lateral"),
    ("front vertical", 0, "vertical"),
    ("middle lateral", 2, "lateral"),
    ("middle vertical", 2, "vertical"),
    ("rear lateral", 4, "lateral"),
    ("rear vertical", 4, "vertical"),
)
COLUMNS = (
    "position",
    "seed",
    "max_velocity_mm_s",
    "frequency_hz",
    "outcome",
    "reason",
    "vehicle",
    "payload",
)


def signals(rec) -> dict[str, np.ndarray]:
    """The six axle-head velocity signals [m/s] of a record with hubs (before filtering)."""
    out = {}
    for name, k, direction in POSITIONS:
        v = rec.hub_velocity[:, k, :]
        if direction == "lateral":
            out[name] = v[:, 0] * rec.lateral_axis[:, 0] + v[:, 1] * rec.lateral_axis[:, 1]
        else:
            out[name] = v[:, 2].copy()
    return out


def analyse(
    x: np.ndarray, fs: float, start: int, tail: int = 0
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """(max |v| [m/s], dominant frequency [Hz], f, PSD) of signal ``x``, filtered whole, over
    the samples from ``start`` to ``tail`` before the end."""
    from scipy import signal

    sos = signal.butter(2, HIGH_PASS, btype="highpass", fs=fs, output="sos")
    y = signal.sosfiltfilt(sos, x)[start : len(x) - tail]
    f, p = signal.welch(y, fs=fs, nperseg=min(len(y), round(SEGMENT * fs)))
    band = (f >= BAND[0]) & (f <= BAND[1])
    return float(np.max(np.abs(y))), float(f[band][np.argmax(p[band])]), f, p


def run_case(case: DriveCase) -> dict:
    rec = record_run(case)
    start, tail = round(SETTLE * rec.fs), round(TAIL * rec.fs)
    out = {
        "seed": case.road_seed,
        "outcome": "completed" if rec.completed else "failed",
        "reason": rec.reason,
        "values": {},
        "psd": {},
        "vehicle": rec.vehicle["name"],
        "payload": rec.vehicle["payload"],
    }
    for name, x in signals(rec).items():
        vmax, freq, f, p = analyse(x, rec.fs, start, tail)
        out["values"][name] = (vmax, freq)
        keep = f <= BAND[1]
        out["psd"][name] = (f[keep], p[keep])
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/paper/model-check", help="output directory")
    parser.add_argument("--seeds", type=int, default=3, help="road seeds (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="first road seed")
    parser.add_argument(
        "--duration", type=float, default=DURATION, help="analysed time [s] (default 60)"
    )
    add_run_arguments(parser)


def run(
    out: str = "out/paper/model-check",
    seeds: int = 3,
    seed: int = 0,
    duration: float = DURATION,
    tire_model: str = "lugre",
    vehicle: str = PAPER_VEHICLE,
    payload: float = 1.0,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    seeds = sw.positive_int("seeds", seeds)
    seed = sw.positive_int("seed", seed, 0)
    duration = sw.values("duration", [duration], 2.0 * SEGMENT, 3600.0, unit="s")[0]
    tm = sw.tire_model("tire_model", tire_model)
    veh = vehicle_config(vehicle, payload)
    backend, jobs = check_backend(backend, jobs, address)
    out_path = rp.out_dir(out)
    v = SPEED / 3.6
    start = episode_params().start_station  # [m] where the env starts the truck
    stop = start + v * (SETTLE + duration + TAIL)  # [m] front axle
    road = RoadCase("straight", 0.0, "B", length=stop + 50.0)
    cases = [
        DriveCase(
            road,
            SPEED,
            road_seed=k,
            stop_station=stop,
            tire_model=tm,
            hubs=True,
            vehicle=vehicle,
            payload=veh.payload,
        )
        for k in range(seed, seed + seeds)
    ]
    t0 = time.perf_counter()
    res = run_tasks(
        run_case,
        cases,
        backend=backend,
        jobs=jobs,
        address=address,
        desc="model-check runs",
        fresh_process=tm == "bullet",
    )
    wall = time.perf_counter() - t0
    rows = [
        {
            "position": name,
            "seed": r["seed"],
            "max_velocity_mm_s": 1e3 * r["values"][name][0],
            "frequency_hz": r["values"][name][1],
            "outcome": r["outcome"],
            "reason": r["reason"],
            "vehicle": r["vehicle"],
            "payload": r["payload"],
        }
        for r in res
        for name, *_ in POSITIONS
    ]
    csv_path = rp.write_csv(out_path / "model_check.csv", rows, COLUMNS)
    summary = _summary(rows)
    fig = _figure(out_path / "model_check_psd.png", res, veh)
    report = _report(out_path / "report.md", summary, seeds, duration, tm, veh, wall, fig)
    log.info("model check (Table 1): %d runs in %.0f s wall; report %s", len(res), wall, report)
    return {
        "rows": rows,
        "summary": summary,
        "csv": csv_path,
        "report": report,
        "figures": {"psd": fig},
        "wall_time_s": wall,
    }


def _summary(rows) -> list[dict]:
    t1 = tables.paper_tables()["table1"]
    out = []
    for i, name in enumerate(t1["position"]):
        rs = [r for r in rows if r["position"] == name]
        vm = np.array([r["max_velocity_mm_s"] for r in rs])
        fq = np.array([r["frequency_hz"] for r in rs])
        out.append(
            {
                "position": name,
                "max_velocity_mm_s": float(vm.mean()),
                "v_min": float(vm.min()),
                "v_max": float(vm.max()),
                "frequency_hz": float(np.median(fq)),
                "f_all": sorted(fq.tolist()),
                "paper_sim_mm_s": float(t1["max_velocity_sim_mm_s"][i]),
                "paper_exp_mm_s": float(t1["max_velocity_exp_mm_s"][i]),
                "paper_sim_hz": float(t1["frequency_sim_hz"][i]),
                "paper_exp_hz": float(t1["frequency_exp_hz"][i]),
            }
        )
    return out


def _pct(a: float, b: float) -> str:
    return f"{100.0 * (a - b) / b:+.0f} %"


def _figure(path, res, veh):
    plt = rp.pyplot()
    t1 = tables.paper_tables()["table1"]
    fig, axes = plt.subplots(3, 2, figsize=(10.0, 8.0), sharex=True)
    for ax, (i, name) in zip(axes.flat, enumerate(t1["position"]), strict=True):
        for r in res:
            f, p = r["psd"][name]
            ax.semilogy(f[1:], p[1:], lw=0.8, label=f"ours, seed {r['seed']}")
        ax.axvline(t1["frequency_sim_hz"][i], color="k", ls="--", lw=1, label="paper sim")
        ax.axvline(t1["frequency_exp_hz"][i], color="tab:red", ls=":", lw=1.2, label="paper exp")
        ax.set_title(f"left {name} velocity PSD", fontsize=9)
        ax.set_xscale("log")
        ax.grid(alpha=0.3, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz]")
    for ax in axes[:, 0]:
        ax.set_ylabel("PSD [(m/s)^2/Hz]")
    axes.flat[0].legend(fontsize=6)
    fig.suptitle(
        f"Axle-head velocity spectra, {veh.name} at payload {veh.payload:g}, class B, 40 km/h",
        fontsize=10,
    )
    fig.tight_layout()
    return rp.save(fig, path)


def _report(path, summary, seeds, duration, tm, veh, wall, fig):
    L = ["# Model check (seed paper Table 1)", ""]
    L += [
        f"Straight level class-B road, 40 km/h, truck {vehicle_text(veh)} (the paper: full "
        f"load), `{tm}` tires, {seeds} road "
        f"seed(s), {duration:g} s analysed after {SETTLE:g} s; wall time {wall:.0f} s. "
        f"Signals: left axle-head (hub) velocity, lateral (horizontal, across the heading) and "
        f"vertical; high-pass {HIGH_PASS:g} Hz (2nd-order Butterworth, zero phase); dominant "
        f"frequency: Welch PSD peak in {BAND[0]:g}-{BAND[1]:g} Hz ({SEGMENT:g} s segments).",
        "",
        f"Paper values: {tables.source_note('table1')}.",
        "",
    ]
    body = []
    for s in summary:
        body.append(
            [
                s["position"],
                f"{s['paper_sim_mm_s']:g}",
                f"{s['paper_exp_mm_s']:g}",
                f"{s['max_velocity_mm_s']:.1f} ({s['v_min']:.1f}-{s['v_max']:.1f})",
                _pct(s["max_velocity_mm_s"], s["paper_sim_mm_s"]),
                _pct(s["max_velocity_mm_s"], s["paper_exp_mm_s"]),
                f"{s['paper_sim_hz']:g}",
                f"{s['paper_exp_hz']:g}",
                f"{s['frequency_hz']:.2f} ({', '.join(f'{x:.2f}' for x in s['f_all'])})",
            ]
        )
    L += [
        rp.md_table(
            [
                "left axle head",
                "paper sim [mm/s]",
                "paper exp [mm/s]",
                "ours [mm/s] mean (range)",
                "ours vs sim",
                "ours vs exp",
                "paper sim [Hz]",
                "paper exp [Hz]",
                "ours [Hz] median (per seed)",
            ],
            body,
        ),
        "",
    ]
    L += [
        "Differences are measured, not fitted: the truck's parameters come from their "
        "sources (`assets/vehicle/`), not from this table.",
        "",
    ]
    return rp.write_markdown(path, L, {"psd": fig})


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
