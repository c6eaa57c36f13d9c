"""Our brake thermal model against GSRS, side by side (``truckgym gsrs-compare``).

The full simulation (LuGre tires, drum brakes with heating, cooling and fade, driveline with
engine drag and exhaust brake, aerodynamic drag) drives a GSRS-like vehicle at constant speed
down constant-grade planes, and the drum temperatures at the bottom are set beside the GSRS
peer model's T_f (:mod:`truckgym.eval.gsrs`) for the same grade, length, speed and weight.

**The vehicle.** GSRS's design vehicle is an 80,000 lb five-axle tractor-semitrailer with
engine brake only, no retarder (``assets/eval/gsrs.toml`` ``max_weight``). Ours: the preset
``tractor_semitrailer_6axle`` (6 axles, 12 drums, 250 kW engine, motoring drag + on/off
exhaust brake, no retarder) at the payload fraction that makes its gross mass 80,000 lb
(36.287 t: :func:`payload_for_weight`). The drums start at GSRS's T_0 (150 F = 65.6 C) in
GSRS's ambient (90 F = 32.2 C), both from ``assets/eval/gsrs.toml``: the initial drum
temperature is :meth:`Vehicle.reset`'s ``brake_temperature``, the ambient is the brakes'
``BrakeParams.ambient_temperature`` replaced in the vehicle config (:func:`vehicle_config`);
every other parameter is the preset's own, from its sourced assets. Nothing is fitted to GSRS.

**The runs.** One run per (grade, speed): the truck starts at the top of a
:class:`~truckgym.envs.vehicle.ground.PlaneGround` of that grade at the target speed, the gear
held (``hold_gear``), straight ahead (no steering, as ``truckgym r13``'s plane runs), the
vehicle's cruise controller
(:class:`~truckgym.envs.vehicle.driver.SpeedController`) setting throttle, endurance lever and
service brake as the envs do (exhaust brake first, the drums for the rest). On a constant grade
from the top, the drums after a distance L are the bottom-of-grade drums of a descent of length
L with the same start, so one run to the longest length gives every length; the drums, the
energy books (:class:`~truckgym.eval.energy_books.EnergyBooks`) and the drums' convected and
radiated heat are read at each length (and every ``trace_m`` for the figure).

**The mechanisms.** Both models are, for the mean over drums, one lumped heat capacity C with a
cooling conductance G fed the brake power P: T(t) = T_0 + (T_inf - T_0 + P / G)(1 - exp(-G t /
C)). GSRS: P = HP_b = (W theta - F_drag) V / 375 - 63.3 hp, G = 1 / K2, C = 1 / (K1 K2) (so
G / C = K1). Ours, measured in the run over the same distance: P the drums' heat input, split
by the energy books into the grade's power (potential and kinetic energy released per second)
less aerodynamic drag, rolling resistance, tire slip, engine drag (motoring torque, gear losses,
clutch), exhaust brake and what the books do not hold (suspension dampers, integration); C =
the drums' sum of m c; G = (convected + radiated heat) / integral of sum(T_i - T_amb) dt, the
conductance the run actually had (convection h(v) A exactly, radiation as its secant). The
difference T_mean - T_GSRS is then taken apart (:func:`mechanisms`), in this order:

1. **power**, at GSRS's G and C: T is linear in P, so the power difference splits exactly into
   the grade term (our m g sin(atan theta) v and kinetic energy against W theta V), **drag**
   (our aero + rolling against F_drag V), **engine brake** (our engine drag + exhaust brake
   against 63.3 hp) and **other** (our tire slip and unbooked losses, which GSRS has not);
2. **heat capacity**: GSRS's C replaced by ours, at our P and GSRS's G;
3. **cooling law**: GSRS's G replaced by ours (our P and C);
4. **residual**: the simulated mean less that lumped model with all of our terms (radiation's
   non-linearity inside the secant, the on/off exhaust brake's and the controller's variation
   over the run).

The hottest drum adds the **spread** (hottest - mean): the drums take the brake power in
proportion to their torque (drive axles more), which a lumped brake has not. Each step's order
matters little (the table gives the steps); the chain closes exactly: T_GSRS + the terms =
T_mean.

Writes ``gsrs_compare.csv`` (a row per grade, speed and length: the temperatures, the terms of
both sides, the decomposition), ``gsrs_compare_trace.csv`` (every ``trace_m`` of every run),
``report.md`` and the figures ``gsrs_compare.png`` (temperatures against distance) and
``gsrs_compare_mechanisms.png`` (the decomposition at the longest length); ``--docs-img DIR``
also writes them there as ``eval_gsrs_compare*.png``.

The parts: the runs are :mod:`truckgym.eval.gsrs_compare_sim`, the decomposition
:mod:`truckgym.eval.gsrs_compare_mechanisms`, the CSVs, report and figures
:mod:`truckgym.eval.gsrs_compare_report`; this module holds the grid and the command and
re-exports the parts' names.
"""

from __future__ import annotations

import argparse
import logging
import math
import time

from truckgym.envs.validation import scalar_in_range
from truckgym.eval import report as rp
from truckgym.eval.arguments import add_backend_arguments
from truckgym.eval.backend import run_tasks
from truckgym.eval.gsrs_compare_mechanisms import (
    TERM_LABELS,
    TERMS,
    OurBalance,
    balance,
    cell_rows,
    gsrs_terms,
    lumped_temperature,
    mechanisms,
    trace_rows,
)
from truckgym.eval.gsrs_compare_report import (
    COLUMNS,
    TRACE_COLUMNS,
    figures,
    markdown,
    mechanism_table,
    side_by_side,
    thermal_table,
    write_outputs,
)
from truckgym.eval.gsrs_compare_sim import (
    HOLD_START_M,
    SPEED_BAND_KMH,
    VEHICLE,
    CompareCase,
    held,
    payload_for_weight,
    simulate,
    vehicle_config,
)
from truckgym.eval.gsrs_model import (
    F_PER_K,
    HOUR,
    HP,
    LB,
    MILE,
    MPH,
    c_to_f,
    checked_or_default,
    default_constants,
    f_to_c,
)

log = logging.getLogger(__name__)


GRADES = (0.04, 0.06, 0.08)  # [-] 4-8 % (--grades 0.04 0.05 ... for every 1 %)
SPEEDS_KMH = (30.0, 50.0, 70.0, 90.0)  # [km/h] 30-90 km/h
LENGTHS_KM = (2.0, 4.0, 6.0, 8.0, 10.0)  # [km] 2-10 km
TRACE_M = 100.0  # [m] the figure's sampling along the descent

GRADE_RANGE = (0.0, 0.15)  # [-] downgrades accepted (open at 0)
SPEED_RANGE_KMH = (10.0, 120.0)  # [km/h]
LENGTH_RANGE_KM = (0.05, 40.0)  # [km]
TRACE_RANGE_M = (10.0, 5000.0)  # [m]
T0_RANGE_F = (c_to_f(-50.0), c_to_f(1000.0))  # [F] drums at the top accepted (-50 to 1000 C)
AMBIENT_RANGE_F = (c_to_f(-50.0), c_to_f(60.0))  # [F] ambient air accepted (-50 to 60 C)


# ----------------------------------------------------------------------------- inputs
def _values(name: str, values, lo: float, hi: float, lo_open: bool = False) -> tuple[float, ...]:
    """``values`` (a sequence, or one number) as distinct numbers in the interval, sorted; the
    error names the item."""
    if isinstance(values, (int, float)) and not isinstance(values, bool):
        values = [values]
    try:
        items = list(values)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from None
    out = [scalar_in_range(f"{name}[{i}]", x, lo, hi, lo_open=lo_open) for i, x in enumerate(items)]
    if not out:
        raise ValueError(f"{name} must hold at least one value, got none")
    if len(set(out)) != len(out):
        raise ValueError(f"{name} must not repeat a value, got {items!r}")
    return tuple(sorted(out))


# ----------------------------------------------------------------------------- command
def add_arguments(parser: argparse.ArgumentParser) -> None:
    for flag, what in (
        ("--grades", "downgrades as fractions (default 0.04 0.06 0.08)"),
        ("--speeds", "speeds [km/h] (default 30 50 70 90)"),
        ("--lengths-km", "descent lengths [km], read off one run each (default 2 4 6 8 10)"),
    ):
        parser.add_argument(flag, type=float, nargs="+", default=None, help=what)
    parser.add_argument(
        "--vehicle", default=VEHICLE, help=f"preset name or vehicle TOML (default {VEHICLE})"
    )
    for flag, what in (
        ("--weight-lb", "gross weight [lb] (default GSRS's design vehicle, 80000)"),
        ("--t0-f", "drum temperature at the top [F] (default GSRS's 150)"),
        ("--ambient-f", "ambient air [F] (default GSRS's 90)"),
    ):
        parser.add_argument(flag, type=float, default=None, help=what)
    parser.add_argument(
        "--trace-m",
        type=float,
        default=TRACE_M,
        help=f"figure sampling along the descent [m] (default {TRACE_M:g})",
    )
    parser.add_argument("--out", default="out/gsrs-compare", help="output directory")
    parser.add_argument(
        "--docs-img",
        default=None,
        help="also write the figures to this directory (e.g. docs/img) as eval_gsrs_compare*.png",
    )
    add_backend_arguments(parser)


def run(
    *,
    grades=None,
    speeds=None,
    lengths_km=None,
    vehicle: str = VEHICLE,
    weight_lb: float | None = None,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    trace_m: float = TRACE_M,
    out: str = "out/gsrs-compare",
    docs_img: str | None = None,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    """Run the grid, write the CSVs, ``report.md`` and the figures to ``out``. Returns the
    rows, the traces, the simulations and the paths."""
    c = default_constants()
    gs = _values("grades", GRADES if grades is None else grades, *GRADE_RANGE, lo_open=True)
    vs = _values("speeds", SPEEDS_KMH if speeds is None else speeds, *SPEED_RANGE_KMH)
    ls = _values("lengths_km", LENGTHS_KM if lengths_km is None else lengths_km, *LENGTH_RANGE_KM)
    trace = scalar_in_range("trace_m", trace_m, *TRACE_RANGE_M)
    w = c.max_weight if weight_lb is None else weight_lb
    payload = payload_for_weight(vehicle, w)
    t0 = checked_or_default("t0_f", t0_f, c.initial_temperature, *T0_RANGE_F)
    amb = checked_or_default("ambient_f", ambient_f, c.ambient_temperature, *AMBIENT_RANGE_F)
    cfg = vehicle_config(vehicle, payload, f_to_c(amb))  # a bad vehicle fails before any run
    out_path = rp.out_dir(out)
    img = None if docs_img is None else rp.out_dir(docs_img)
    lengths_m = tuple(1e3 * x for x in ls)
    n_trace = math.floor(lengths_m[-1] / trace + 1e-9)
    marks = tuple(sorted(set(lengths_m) | {trace * (j + 1) for j in range(n_trace)}))
    cases = [
        CompareCase(vehicle, payload, g, v, marks, f_to_c(t0), f_to_c(amb)) for g in gs for v in vs
    ]
    log.info(
        "gsrs-compare: %s at %g lb (%.0f kg, payload %.4f); %d runs of %g km",
        cfg.name,
        w,
        cfg.gross_mass,
        payload,
        len(cases),
        ls[-1],
    )
    t_start = time.perf_counter()
    sims = run_tasks(
        simulate, cases, backend=backend, jobs=jobs, address=address, desc="GSRS comparison runs"
    )
    info = {
        "vehicle": cfg.name,
        "weight_lb": w,
        "gross_mass_kg": cfg.gross_mass,
        "payload": payload,
        "t0_f": t0,
        "ambient_f": amb,
    }
    res = write_outputs(sims, lengths_m, info, out_path, img, c)
    wall = time.perf_counter() - t_start
    log.info(
        "gsrs-compare: %d cells in %.0f s wall; wrote %s, %s, %s and %d figures",
        len(res["rows"]),
        wall,
        res["csv"],
        res["trace_csv"],
        res["report"],
        len(res["figures"]),
    )
    return {**res, "simulations": sims, "wall_time_s": wall}


__all__ = [
    "AMBIENT_RANGE_F",
    "COLUMNS",
    "F_PER_K",
    "GRADES",
    "GRADE_RANGE",
    "HOLD_START_M",
    "HOUR",
    "HP",
    "LB",
    "LENGTHS_KM",
    "LENGTH_RANGE_KM",
    "MILE",
    "MPH",
    "SPEEDS_KMH",
    "SPEED_BAND_KMH",
    "SPEED_RANGE_KMH",
    "T0_RANGE_F",
    "TERMS",
    "TERM_LABELS",
    "TRACE_COLUMNS",
    "TRACE_M",
    "TRACE_RANGE_M",
    "VEHICLE",
    "CompareCase",
    "OurBalance",
    "add_arguments",
    "balance",
    "c_to_f",
    "cell_rows",
    "f_to_c",
    "figures",
    "gsrs_terms",
    "held",
    "lumped_temperature",
    "markdown",
    "mechanism_table",
    "mechanisms",
    "payload_for_weight",
    "run",
    "side_by_side",
    "simulate",
    "thermal_table",
    "trace_rows",
    "vehicle_config",
    "write_outputs",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
