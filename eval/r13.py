"""UN ECE R13 Type II and Type II-A downhill tests of every vehicle preset (``truckgym r13``).

UN ECE Regulation No. 13, Annex 4:

* **Type II-A** (vehicles of categories N3 and others that need an endurance braking system):
  the endurance brake alone must hold the laden vehicle at 30 km/h on a 7 % descent for 6 km.
* **Type II** (the hot-brake test of N3 and others): the energy input of the laden vehicle at
  an average 30 km/h down 6 % over 6 km, "with the appropriate gear engaged and the endurance
  braking system, if the vehicle is equipped with one, being used"; the service brake takes
  what the rest does not. Afterwards the hot service brake must still give a prescribed
  performance (not modelled here: we report the drum temperatures).

What this command computes, per vehicle (a preset name or a vehicle TOML) at ``--payload``
(fraction of the rated payload; R13 says *laden*, so the default is 1):

1. **II-A, closed form.** The steady retarding force at the tire contacts at 30 km/h in the
   long-downgrade gear with the endurance lever at 1 (engine motoring drag + the endurance
   brake: :meth:`~truckgym.envs.vehicle.driveline.Driveline.max_retarding_force` of the
   vehicle's own driveline) against the force needed to hold the speed,
   m g sin(theta) - f_r m g cos(theta) - F_aero(30 km/h), theta = atan(0.07). It passes when
   the first is at least the second.
2. **II-A, simulated.** The :class:`~truckgym.envs.vehicle.vehicle.Vehicle` on a 7 %
   :class:`~truckgym.envs.vehicle.ground.PlaneGround`, started at 30 km/h, the gear held
   (``hold_gear``), no throttle and no service brake: only the endurance lever, set by the
   cruise controller (:class:`~truckgym.envs.vehicle.driver.SpeedController` of the vehicle's
   driver, 30 km/h target, told it has no service brake). A proportional retarder is modulated
   to hold 30 km/h if it can; an on/off exhaust brake is on while the controller asks for more
   than half of the endurance capacity, so a brake too weak for the grade stays on (the lever at
   1) and the truck speeds up. The run ends after ``length_m`` (6 km) or when the truck reaches
   ``RUNAWAY_KMH``; reported: the speed at the end, the distance covered and the outcome
   (``holds``: within ``HOLD_TOLERANCE_KMH`` of 30 km/h over the last ``HOLD_WINDOW_M``;
   ``slower``; ``faster``; ``runaway``).
3. **Type II, simulated.** The same on 6 %, with the cruise controller driving every pedal as
   the envs do (endurance brake first, the service brake only once the endurance lever is
   saturated), gear held. Reported: the hottest drum of each axle at the end [C] (drums start
   at the brakes' ambient temperature) and the energy split of what the brakes and the
   driveline absorbed: service brake (the drums' heat input), endurance brake (the integral of
   ``VehicleState.retarder_power``: retarder oil or exhaust heat) and engine drag (the rest of
   the driveline's work at the wheels: motoring torque and the gear losses, less any throttle
   work, and the clutch's share of the shifts), each as a fraction of the *braking energy
   demand*: the potential and kinetic energy released less the aerodynamic drag, rolling
   resistance and tire slip work. The three shares sum to 1 less the energy the model loses
   elsewhere (the suspension dampers; on a plane nearly none), so their sum is a check of the
   energy books (:class:`EnergyBooks`).

Both simulated tests are descents of :func:`truckgym.eval.cruise_descent.descend` (re-exported
here with :class:`DescentCase`).

Writes ``r13.csv`` and ``r13.md`` (the table and how it was made) and ``r13_drums.csv`` (the
hottest drum per axle, one row per vehicle and axle) to ``--out``. Nothing is tuned to pass:
the table is what the model gives.
"""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import dataclass

from truckgym.envs.validation import scalar_in_range
from truckgym.eval import report as rp
from truckgym.eval.arguments import add_backend_arguments
from truckgym.eval.backend import run_tasks
from truckgym.eval.cruise_descent import HOLD_WINDOW_M, DescentCase, bullet_world, descend
from truckgym.eval.energy_books import EnergyBooks

log = logging.getLogger(__name__)

SPEED_KMH = 30.0  # [km/h] R13 Annex 4, Type II and II-A
LENGTH_M = 6000.0  # [m] R13: 6 km
GRADE_II = 0.06  # [-] Type II: 6 %
GRADE_IIA = 0.07  # [-] Type II-A: 7 %
RUNAWAY_KMH = 60.0  # [km/h] a II-A run stops here (twice the test speed: the brake cannot hold)
HOLD_TOLERANCE_KMH = 1.0  # [km/h] "holds": within this of 30 km/h over the last HOLD_WINDOW_M
LENGTH_RANGE = (50.0, 20000.0)  # [m] accepted run lengths
TESTS = ("II-A", "II")

#: columns of r13.csv
COLUMNS = (
    "vehicle",
    "payload",
    "gross_mass_kg",
    "endurance_brake",
    "endurance_brake_max_power_kw",
    "length_m",
    "iia_available_force_n",
    "iia_required_force_n",
    "iia_gear",
    "iia_passes",
    "iia_end_speed_kmh",
    "iia_max_speed_kmh",
    "iia_distance_m",
    "iia_outcome",
    "iia_mean_lever",
    "iia_energy_sum",
    "ii_mean_speed_kmh",
    "ii_drum_max_c",
    "ii_drum_by_axle_c",
    "ii_demand_mj",
    "ii_service_mj",
    "ii_endurance_mj",
    "ii_engine_mj",
    "ii_share_service",
    "ii_share_endurance",
    "ii_share_engine",
    "ii_share_sum",
    "ii_aero_mj",
    "ii_rolling_mj",
    "ii_tire_slip_mj",
    "wall_time_s",
)
DRUM_COLUMNS = ("vehicle", "payload", "axle", "drum_max_c")
HEADERS = (
    "vehicle",
    "payload",
    "II-A passes (closed form)",
    "II-A F avail / needed [kN]",
    "II-A simulated end speed [km/h]",
    "II-A outcome",
    "Type II max drum temperature [C] per axle",
    "brake energy share: service / endurance / engine",
)


# ----------------------------------------------------------------------------- closed form
def _config(vehicle, payload):
    from truckgym.envs.vehicle.config import VehicleConfig

    return VehicleConfig.coerce(vehicle, payload)


def required_force(config, grade: float = GRADE_IIA, speed_kmh: float = SPEED_KMH) -> float:
    """[N] the retarding force that holds ``config`` at ``speed_kmh`` on a descent of
    ``grade``: m g sin(theta) - f_r m g cos(theta) - F_aero, theta = atan(grade)."""
    from truckgym.envs.vehicle.resistance import (
        aero_drag_force,
        grade_force,
        rolling_resistance_force,
    )

    m, rl = config.gross_mass, config.road_loads
    f_r = config.wheel.rolling_resistance
    return float(
        -grade_force(-grade, m, rl)
        - rolling_resistance_force(-grade, m, f_r, rl)
        - aero_drag_force(speed_kmh / 3.6, rl)
    )


def type_iia_closed_form(vehicle, payload: float = 1.0) -> dict:
    """R13 Type II-A in closed form: the steady retarding force at 30 km/h in the
    long-downgrade gear, endurance lever at 1 (the vehicle's own driveline, as the simulation
    builds it), against :func:`required_force` on 7 %. Returns ``available`` [N], ``gear``,
    ``required`` [N], ``passes`` and the driveline's ``wheel_radius`` [m]."""
    from truckgym.envs.vehicle.ground import PlaneGround
    from truckgym.envs.vehicle.vehicle import Vehicle

    cfg = _config(vehicle, payload)
    with bullet_world() as cid:
        veh = Vehicle(cid, PlaneGround(GRADE_IIA), config=cfg)
        available, gear = veh.driveline.max_retarding_force(SPEED_KMH / 3.6, 1.0)
        radius = veh.driveline.wheel_radius
    need = required_force(cfg)
    return {
        "available": float(available),
        "gear": int(gear),
        "required": need,
        "passes": bool(available >= need),
        "wheel_radius": float(radius),
    }


# ----------------------------------------------------------------------------- simulation
@dataclass(frozen=True)
class R13Case:
    """One simulated R13 run (picklable: the vehicle by name or TOML path)."""

    vehicle: str
    payload: float
    test: str  # "II-A" or "II"
    length_m: float = LENGTH_M

    def descent(self) -> DescentCase:
        if self.test not in TESTS:
            raise ValueError(f"test must be one of {TESTS}, got {self.test!r}")
        iia = self.test == "II-A"
        return DescentCase(
            self.vehicle,
            self.payload,
            GRADE_IIA if iia else GRADE_II,
            SPEED_KMH,
            self.length_m,
            lever_only=iia,
            runaway_kmh=RUNAWAY_KMH if iia else None,
        )


def simulate(case: R13Case) -> dict:
    """Drive an R13 run on its plane descent (:func:`descend`); adds the II-A outcome
    (``holds``, ``slower``, ``faster``, ``runaway``) and the test's name."""
    out = descend(case.descent())
    out["test"] = case.test
    if case.test == "II-A" and out["outcome"] == "end":
        lo, hi = out["tail_speed_range_kmh"]
        if lo >= SPEED_KMH - HOLD_TOLERANCE_KMH and hi <= SPEED_KMH + HOLD_TOLERANCE_KMH:
            out["outcome"] = "holds"
        else:
            out["outcome"] = "faster" if hi > SPEED_KMH + HOLD_TOLERANCE_KMH else "slower"
    return out


# ----------------------------------------------------------------------------- the table
def _check_length(length_m) -> float:
    """[m] a run length in ``LENGTH_RANGE`` (a bool is not a length)."""
    lo, hi = LENGTH_RANGE
    try:
        if not isinstance(length_m, bool):
            return scalar_in_range("length_m", length_m, lo, hi)
    except ValueError:
        pass
    raise ValueError(f"length_m must be a distance in [{lo:g}, {hi:g}] m, got {length_m!r}")


def _vehicles(vehicles) -> tuple[str, ...]:
    from truckgym.envs.vehicle.config import VehicleConfig

    if vehicles is None or vehicles == "all" or vehicles == ["all"] or vehicles == ("all",):
        return VehicleConfig.presets()
    if isinstance(vehicles, str):
        vehicles = [vehicles]
    try:
        out = tuple(vehicles)
    except TypeError:
        raise ValueError(
            f"vehicles must be preset names or vehicle TOMLs, got {vehicles!r}"
        ) from None
    if not out or not all(isinstance(v, str) for v in out):
        raise ValueError(f"vehicles must be preset names or vehicle TOMLs, got {vehicles!r}")
    return out


def row(
    vehicle: str, payload: float, iia: dict, closed: dict, ii: dict, length_m: float = LENGTH_M
) -> dict:
    """One row of the table from the two runs and the closed form."""
    cfg = _config(vehicle, payload)
    e = ii["energy"]
    return {
        "vehicle": cfg.name,
        "payload": cfg.payload,
        "gross_mass_kg": cfg.gross_mass,
        "endurance_brake": cfg.endurance_brake_kind,
        "endurance_brake_max_power_kw": cfg.endurance_brake_max_power / 1e3,
        "length_m": length_m,
        "iia_available_force_n": closed["available"],
        "iia_required_force_n": closed["required"],
        "iia_gear": closed["gear"],
        "iia_passes": "yes" if closed["passes"] else "no",
        "iia_end_speed_kmh": iia["end_speed_kmh"],
        "iia_max_speed_kmh": iia["max_speed_kmh"],
        "iia_distance_m": iia["distance_m"],
        "iia_outcome": iia["outcome"],
        "iia_mean_lever": iia["mean_lever"],
        "iia_energy_sum": iia["energy"]["share_sum"],
        "ii_mean_speed_kmh": ii["mean_tail_speed_kmh"],
        "ii_drum_max_c": ii["drum_max_c"],
        "ii_drum_by_axle_c": "; ".join(f"{k} {v:.1f}" for k, v in ii["drum_by_axle_c"].items()),
        "ii_demand_mj": e["demand"] / 1e6,
        "ii_service_mj": e["service"] / 1e6,
        "ii_endurance_mj": e["endurance"] / 1e6,
        "ii_engine_mj": e["engine"] / 1e6,
        "ii_share_service": e["share_service"],
        "ii_share_endurance": e["share_endurance"],
        "ii_share_engine": e["share_engine"],
        "ii_share_sum": e["share_sum"],
        "ii_aero_mj": e["aero"] / 1e6,
        "ii_rolling_mj": e["rolling"] / 1e6,
        "ii_tire_slip_mj": e["tire_slip"] / 1e6,
        "wall_time_s": iia["wall_time_s"] + ii["wall_time_s"],
        "_drums": ii["drum_by_axle_c"],
    }


def markdown(rows, length_m: float) -> str:
    """The Markdown report: the table and how it was made."""
    body = []
    for r in rows:
        drums = " / ".join(f"{k} {v:.0f}" for k, v in r["_drums"].items())
        shares = " / ".join(f"{r[f'ii_share_{k}']:.3f}" for k in ("service", "endurance", "engine"))
        force = f"{r['iia_available_force_n'] / 1e3:.2f} / {r['iia_required_force_n'] / 1e3:.2f}"
        iia = f"{r['iia_end_speed_kmh']:.1f} after {r['iia_distance_m']:.0f} m"
        body.append(
            (
                r["vehicle"],
                f"{r['payload']:g}",
                r["iia_passes"],
                force,
                iia,
                r["iia_outcome"],
                drums,
                shares,
            )
        )
    km = length_m / 1000.0
    notes = [
        "# UN ECE R13 Type II and II-A"
        + ("" if length_m == LENGTH_M else f" ({km:g} km runs, not R13's 6 km)"),
        "",
        rp.md_table(HEADERS, body),
        "",
        "- **II-A passes (closed form)**: the steady retarding force of engine drag and the "
        "endurance brake (lever 1) at 30 km/h in the long-downgrade gear "
        "(`Driveline.max_retarding_force`) against m g sin(theta) - f_r m g cos(theta) - "
        "F_aero(30 km/h) on 7 %.",
        f"- **II-A simulated**: 7 % plane, start at 30 km/h, gear held, no throttle and no "
        f"service brake, the endurance lever set by the cruise controller (30 km/h target); "
        f"ends after {km:g} km or at {RUNAWAY_KMH:g} km/h (`runaway`). `holds`: within "
        f"{HOLD_TOLERANCE_KMH:g} km/h of 30 km/h over the last "
        f"{min(HOLD_WINDOW_M, length_m / 6.0):.0f} m; `slower` / `faster` otherwise.",
        f"- **Type II**: 6 % plane, {km:g} km at 30 km/h, cruise controller (endurance brake "
        "first, service brake for the rest), gear held; drums start at the brakes' ambient "
        "temperature. Shares: service brake (drum heat), endurance brake (retarder or exhaust "
        "heat) and engine drag (motoring torque, gear losses, clutch) over the braking energy "
        "demand (potential + kinetic energy released - aero - rolling - tire slip); their "
        "sum falls short of 1 by what the model loses elsewhere (dampers, integration).",
        "- What the model gives: nothing is tuned to pass.",
    ]
    return "\n".join(notes) + "\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--vehicles",
        nargs="+",
        default=None,
        help="preset names or vehicle TOMLs (default: every preset)",
    )
    for flag, default, what in (
        ("--payload", 1.0, "fraction of the rated payload, 0-1.5 (default 1: R13's laden)"),
        (
            "--length-m",
            LENGTH_M,
            "test distance [m] (default R13's 6000; shorter for a quick look)",
        ),
    ):
        parser.add_argument(flag, type=float, default=default, help=what)
    parser.add_argument("--out", default="out/r13", help="output directory (default out/r13)")
    add_backend_arguments(parser)


def run(
    vehicles=None,
    payload: float = 1.0,
    length_m: float = LENGTH_M,
    out: str = "out/r13",
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    """Run Type II-A (closed form and simulated) and Type II for every vehicle; write
    ``r13.csv``, ``r13_drums.csv`` and ``r13.md`` to ``out``. Returns the rows and paths."""
    from truckgym.envs.vehicle.config import VehicleConfig

    names = _vehicles(vehicles)
    length = _check_length(length_m)
    cfgs = [VehicleConfig.coerce(v, payload) for v in names]  # bad names and payloads first
    out_path = rp.out_dir(out)
    cases = [
        R13Case(v, c.payload, t, length) for v, c in zip(names, cfgs, strict=True) for t in TESTS
    ]
    t0 = time.perf_counter()
    sims = run_tasks(simulate, cases, backend=backend, jobs=jobs, address=address, desc="R13 runs")
    rows = []
    for k, v in enumerate(names):
        closed = type_iia_closed_form(v, cfgs[k].payload)
        rows.append(row(v, cfgs[k].payload, sims[2 * k], closed, sims[2 * k + 1], length))
    csv_path = rp.write_csv(out_path / "r13.csv", rows, COLUMNS)
    drums = [
        {"vehicle": r["vehicle"], "payload": r["payload"], "axle": a, "drum_max_c": t}
        for r in rows
        for a, t in r["_drums"].items()
    ]
    drums_path = rp.write_csv(out_path / "r13_drums.csv", drums, DRUM_COLUMNS)
    text = markdown(rows, length)
    md_path = out_path / "r13.md"
    md_path.write_text(text)
    print(text, end="")
    wall = time.perf_counter() - t0
    log.info(
        "r13: %d vehicles in %.0f s wall; wrote %s, %s and %s",
        len(rows),
        wall,
        csv_path,
        drums_path,
        md_path,
    )
    return {
        "rows": rows,
        "simulations": sims,
        "csv": csv_path,
        "drums_csv": drums_path,
        "report": md_path,
        "wall_time_s": wall,
    }


__all__ = [
    "COLUMNS",
    "HOLD_WINDOW_M",
    "DescentCase",
    "EnergyBooks",
    "R13Case",
    "add_arguments",
    "descend",
    "required_force",
    "run",
    "simulate",
    "type_iia_closed_form",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
